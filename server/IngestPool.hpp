#pragma once
// Threads that integrate incoming scans and camera frames off the DDS receive threads. Work for
// one robot always goes to the same thread, so its scans are integrated in arrival order. Each
// robot has its own bounded queue inside its thread's lane and the lane serves its robots in
// turn, so a robot that publishes faster than it can be integrated only ever drops its own
// oldest items (counted, and reported to waiters through on_drop); a lane-wide bound drops from
// the robot with the longest queue. A task that throws is logged and counted; the thread goes on.
#include <atomic>
#include <condition_variable>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace coral::server {

class IngestPool {
  public:
    // `warm_up`, when given, runs once on each thread before it takes work
    // (server/ThreadWarmUp.hpp); what is posted meanwhile waits in the queues.
    IngestPool(int threads, int queue_per_robot, int queue_per_thread,
               std::function<void()> warm_up = {});
    ~IngestPool();

    // Queues `run` for the robot's thread. When the robot's queue (or the lane) is full, the
    // oldest task of that robot (or of the lane's longest queue) is dropped and its `on_drop`
    // runs instead, on the calling thread; returns false in that case.
    // `stream`: a robot's streams (0 scans, 1 camera frames) each keep their order and their
    // own queue; with two or more threads, streams 0 and 1 of a robot run on different
    // threads, so that a frame is made ready while the scan beside it is integrated.
    bool Post(const std::string& robot_id, std::function<void()> run, std::function<void()> on_drop,
              int stream = 0);
    // Stops the threads after the queued tasks have run.
    void Stop();
    int64_t dropped() const { return dropped_.load(); }
    int64_t failed() const { return failed_.load(); }  // tasks that threw
    size_t pending() const;

  private:
    struct Task {
        std::function<void()> run;
        std::function<void()> on_drop;
    };
    struct Lane {
        std::mutex mutex;
        std::condition_variable ready;
        // Keyed by robot id and stream (QueueKey); non-empty queues only.
        std::map<std::string, std::deque<Task>> robots;
        std::deque<std::string> turn;  // queues with work, in serving order
        size_t total = 0;
        bool stop = false;
        std::thread thread;
    };
    void Run(Lane& lane);
    static Task PopOldest(Lane& lane, const std::string& robot);

    const size_t queue_per_robot_;
    const size_t queue_per_thread_;
    std::vector<std::unique_ptr<Lane>> lanes_;
    std::atomic<int64_t> dropped_{0};
    std::atomic<int64_t> failed_{0};
};

}  // namespace coral::server
