#pragma once
// ROS 2 input mode of coral-server (docs/ros2.md) in one object: the ROS 2 readers and stamp
// pairing (Ros2Input), the ROS 2-typed results (Ros2Output), and the periodic queries that
// stand in for the RecognizeRequests a ROS 2 robot never sends. Server.cpp owns one when
// `ros2.enabled` and hands it the ingest and submit paths it already has.
#include <condition_variable>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <thread>

#include "server/Jobs.hpp"
#include "server/ros2/Ros2Input.hpp"
#include "server/ros2/Ros2Output.hpp"

namespace coral::server::ros2 {

struct Ros2Hooks {
    Ros2Sinks ingest;                          // the server's ingest path (Server::Impl::Ingest)
    std::function<void(RecognizeJob)> submit;  // the recognition queue (Recognizer::Submit)
};

class Ros2Bridge {
  public:
    // Throws std::runtime_error when a DDS reader or writer cannot be created (start-up path).
    Ros2Bridge(const Ros2Config& config, dds::Participant& participant, int deadline_ms,
               Ros2Hooks hooks);
    ~Ros2Bridge();
    Ros2Bridge(const Ros2Bridge&) = delete;
    Ros2Bridge& operator=(const Ros2Bridge&) = delete;

    // When the job is one of the bridge's queries: publishes its outcome ROS 2-typed and
    // returns true (whether or not the write succeeded is logged). False for anyone else's job.
    bool Publish(const RecognizeJob& job, const RecognizeOutcome& outcome,
                 const coral::msg::RecognizeReply& reply);
    // Readers and queries stop; Publish keeps answering the queries still queued.
    void StopInput();

    static constexpr const char* kClientId = "coral-server/ros2";

  private:
    struct Progress {
        TimestampNs scan = 0, camera = 0;  // newest stamps handed to ingest
        TimestampNs queried = 0;           // the scan stamp the last query waited for
        uint64_t in_flight = 0;            // request id of the query being served, 0 = none
    };
    void QueryLoop();

    const Ros2Config config_;
    const int deadline_ms_;
    Ros2Hooks hooks_;
    std::mutex mutex_;  // progress_, next_id_, stopping_
    std::condition_variable stop_cv_;
    std::map<std::string, Progress> progress_;  // by robot id
    uint64_t next_id_ = 1;
    bool stopping_ = false;
    std::unique_ptr<Ros2Output> output_;
    std::unique_ptr<Ros2Input> input_;
    std::thread queries_;
};

}  // namespace coral::server::ros2
