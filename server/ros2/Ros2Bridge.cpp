#include "server/ros2/Ros2Bridge.hpp"

#include "idl/convert/MsgConvert.hpp"
#include "server/Guard.hpp"

namespace coral::server::ros2 {

Ros2Bridge::Ros2Bridge(const Ros2Config& config, dds::Participant& participant, int deadline_ms,
                       Ros2Hooks hooks)
    : config_(config), deadline_ms_(deadline_ms), hooks_(std::move(hooks)) {
    for (const auto& ns : config_.robots) progress_[RobotIdOf(ns)];
    output_ = std::make_unique<Ros2Output>(config_, participant);
    // The stamps handed on are what the next query waits for (read-your-writes).
    Ros2Sinks sinks;
    sinks.camera = [this](coral::msg::CameraFrame&& m, const std::string& owner) {
        const TimestampNs stamp = msgconv::TimeFromMsg(m.header().stamp());
        const std::string robot = m.robot_id();
        hooks_.ingest.camera(std::move(m), owner);
        std::lock_guard<std::mutex> lock(mutex_);
        progress_[robot].camera = stamp;
    };
    sinks.scan = [this](coral::msg::ScanWithPose&& m, const std::string& owner) {
        const TimestampNs stamp = msgconv::TimeFromMsg(m.header().stamp());
        const std::string robot = m.robot_id();
        hooks_.ingest.scan(std::move(m), owner);
        std::lock_guard<std::mutex> lock(mutex_);
        Progress& p = progress_[robot];
        if (stamp < p.queried) p.queried = 0;  // the robot's clock restarted
        p.scan = stamp;
    };
    input_ = std::make_unique<Ros2Input>(config_, participant, std::move(sinks));
    if (config_.query_period_s > 0) queries_ = std::thread([this] { QueryLoop(); });
    spdlog::info(
        "ros2: {} robot(s), results on rt/<ns>/coral/match_pose and rt/<ns>/coral/reply, "
        "a query every {} s",
        config_.robots.size(), config_.query_period_s);
}

Ros2Bridge::~Ros2Bridge() {
    StopInput();
    output_.reset();
}

void Ros2Bridge::StopInput() {
    {
        std::lock_guard<std::mutex> lock(mutex_);
        stopping_ = true;
    }
    stop_cv_.notify_all();
    if (queries_.joinable()) queries_.join();
    input_.reset();
}

bool Ros2Bridge::Publish(const RecognizeJob& job, const RecognizeOutcome& outcome,
                         const coral::msg::RecognizeReply& reply) {
    // Only the bridge's own queries: a coral client may name any client id, but its requests
    // carry its writer's GUID, never the unknown one of a job made here.
    if (job.client_id != kClientId ||
        job.identity.writer_guid() != eprosima::fastrtps::rtps::GUID_t::unknown())
        return false;
    {
        std::lock_guard<std::mutex> lock(mutex_);
        auto it = progress_.find(job.robot_id);
        if (it == progress_.end() || it->second.in_flight != job.request_id) return false;
        it->second.in_flight = 0;
    }
    if (!output_->Publish(job.robot_id, job.min_scan_stamp, outcome, reply))
        spdlog::error("ros2: cannot publish the result of robot {}'s query", job.robot_id);
    return true;
}

// Every query_period_s, one query per robot with a scan newer than its last query's (and none
// in flight), waiting for that scan and the newest camera frame handed on.
void Ros2Bridge::QueryLoop() {
    const auto period = std::chrono::duration<double>(config_.query_period_s);
    std::unique_lock<std::mutex> lock(mutex_);
    while (!stop_cv_.wait_for(lock, period, [&] { return stopping_; })) {
        std::vector<RecognizeJob> jobs;
        for (auto& [robot, p] : progress_) {
            if (p.in_flight != 0 || p.scan <= p.queried) continue;
            RecognizeJob job;
            job.client_id = kClientId;
            job.request_id = next_id_++;
            job.robot_id = robot;
            job.k = config_.k;
            job.min_scan_stamp = p.scan;
            job.min_camera_stamp = p.camera;
            job.received = SteadyClock::now();
            job.deadline = job.received + std::chrono::milliseconds(deadline_ms_);
            p.in_flight = job.request_id;
            p.queried = p.scan;
            jobs.push_back(std::move(job));
        }
        lock.unlock();  // Submit may answer at once (OVERLOADED), which calls Publish
        for (auto& job : jobs) {
            const std::string robot = job.robot_id;
            const uint64_t id = job.request_id;
            if (!RunGuarded("ros2 query", [&] { hooks_.submit(std::move(job)); })) {
                std::lock_guard<std::mutex> relock(mutex_);
                if (progress_[robot].in_flight == id) progress_[robot].in_flight = 0;
            }
        }
        lock.lock();
    }
}

}  // namespace coral::server::ros2
