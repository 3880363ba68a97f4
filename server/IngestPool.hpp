#pragma once
// Threads that integrate incoming scans and camera frames off the DDS receive threads. Work for
// one robot always goes to the same thread, so its scans are integrated in arrival order. Each
// thread's queue is bounded: when a robot publishes faster than scans can be integrated, the
// oldest pending item is dropped and counted (sensor data, not a request: nobody awaits a reply).
#include <atomic>
#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace coral::server {

class IngestPool {
  public:
    IngestPool(int threads, int queue_per_thread);
    ~IngestPool();

    // Queues `run` for the robot's thread. When the lane is full the oldest task is dropped and
    // its `on_drop` runs instead (so waiters learn of it); returns false in that case.
    bool Post(const std::string& robot_id, std::function<void()> run,
              std::function<void()> on_drop);
    // Stops the threads after the queued tasks have run.
    void Stop();
    int64_t dropped() const { return dropped_.load(); }
    size_t pending() const;

  private:
    struct Task {
        std::function<void()> run;
        std::function<void()> on_drop;
    };
    struct Lane {
        std::mutex mutex;
        std::condition_variable ready;
        std::deque<Task> tasks;
        bool stop = false;
        std::thread thread;
    };
    void Run(Lane& lane);

    const size_t queue_per_thread_;
    std::vector<std::unique_ptr<Lane>> lanes_;
    std::atomic<int64_t> dropped_{0};
};

}  // namespace coral::server
