#include "server/Session.hpp"

#include <algorithm>
#include <cstdio>

namespace coral::server {

Session::Session(std::string robot_id, std::string owner, std::unique_ptr<ObservationSource> source,
                 StampRules rules)
    : robot_id_(std::move(robot_id)),
      created_(SteadyClock::now()),
      source_(std::move(source)),
      rules_(rules),
      owner_(std::move(owner)),
      last_seen_(created_) {}

Status Session::AddScan(PointView cloud, const Eigen::Isometry3d& T_world_lidar, TimestampNs stamp,
                        const PoseCovariance* covariance) {
    // The integration holds only the source's lock: the DDS threads read owner() and the
    // stamps (mutex_) for every message of every robot, and must not wait for it.
    std::lock_guard<std::mutex> source_lock(source_mutex_);
    Status status;
    bool restart = false;
    {
        std::lock_guard<std::mutex> lock(mutex_);
        status = AdmitStamp(stamp, stats_.last_scan_stamp, "scan", &restart);
    }
    if (restart) {  // the session starts over: the camera too (lock order: source, camera)
        std::lock_guard<std::mutex> camera_lock(camera_mutex_);
        std::lock_guard<std::mutex> lock(mutex_);
        status = AdmitStamp(stamp, stats_.last_scan_stamp, "scan", nullptr);
    }
    if (status.ok()) status = source_->AddScan(cloud, T_world_lidar, stamp, covariance);
    std::lock_guard<std::mutex> lock(mutex_);
    if (status.ok()) {
        ++stats_.scans;
        stats_.last_scan_stamp = std::max(stats_.last_scan_stamp, stamp);
    } else {
        ++stats_.scans_rejected;
        stats_.last_error = "scan at " + std::to_string(stamp) + " ns refused: " + status.message();
        if (stamp >= lost_scan_.stamp) lost_scan_ = {stamp, status};
    }
    last_seen_ = SteadyClock::now();
    return status;
}

Status Session::SetCamera(const cv::Mat& image, const CameraIntrinsics& intrinsics,
                          const Eigen::Isometry3d& T_lidar_camera, TimestampNs stamp) {
    // The downscale to the network's input outside the locks, and the frame set under the
    // camera's lock alone: a scan being integrated beside it (the source's lock) does not hold
    // it up (ObservationSource: AddScan and SetCamera touch disjoint state).
    const cv::Mat prepared = source_->PrepareCamera(image, intrinsics);
    std::unique_lock<std::mutex> source_lock(source_mutex_, std::defer_lock);
    std::unique_lock<std::mutex> camera_lock(camera_mutex_);
    Status status;
    bool restart = false;
    {
        std::lock_guard<std::mutex> lock(mutex_);
        status = AdmitStamp(stamp, stats_.last_camera_stamp, "camera frame", &restart);
    }
    if (restart) {  // the session starts over: both locks, in their order, and judged again
        camera_lock.unlock();
        source_lock.lock();
        camera_lock.lock();
        std::lock_guard<std::mutex> lock(mutex_);
        status = AdmitStamp(stamp, stats_.last_camera_stamp, "camera frame", nullptr);
    }
    if (status.ok()) status = source_->SetCamera(prepared, intrinsics, T_lidar_camera, stamp);
    std::lock_guard<std::mutex> lock(mutex_);
    if (status.ok()) {
        ++stats_.cameras;
        stats_.last_camera_stamp = std::max(stats_.last_camera_stamp, stamp);
    } else {
        stats_.last_error =
            "camera frame at " + std::to_string(stamp) + " ns refused: " + status.message();
        if (stamp >= lost_camera_.stamp) lost_camera_ = {stamp, status};
    }
    last_seen_ = SteadyClock::now();
    return status;
}

Status Session::AdmitStamp(TimestampNs stamp, TimestampNs previous, const char* what,
                           bool* needs_restart) {
    const double now_s =
        std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
    const double ahead_s = static_cast<double>(stamp) * 1e-9 - now_s;
    char text[160];
    if (ahead_s > rules_.max_future_s) {
        std::snprintf(text, sizeof text,
                      "header.stamp of the %s is %.0f s ahead of the server's clock (more than "
                      "sessions.max_future_s = %.0f)",
                      what, ahead_s, rules_.max_future_s);
        return Status::BadInput(text);
    }
    if (previous == 0 || stamp > previous) return Status::Ok();
    const double back_s = static_cast<double>(previous - stamp) * 1e-9;
    if (back_s > rules_.restart_back_s) {
        if (needs_restart) {  // the caller takes the locks a restart needs and asks again
            *needs_restart = true;
            return Status::Ok();
        }
        // The robot restarted its clock: what was integrated belongs to another timeline.
        source_->Reset();
        stats_.last_scan_stamp = stats_.last_camera_stamp = 0;
        lost_scan_ = lost_camera_ = Lost{};
        ++stats_.restarts;
        return Status::Ok();
    }
    std::snprintf(text, sizeof text,
                  "header.stamp of the %s goes backwards: %lld ns is not after the robot's "
                  "previous one at %lld ns",
                  what, static_cast<long long>(stamp), static_cast<long long>(previous));
    return Status::BadInput(text);
}

void Session::MarkLost(bool is_scan, TimestampNs stamp, const Status& why) {
    std::lock_guard<std::mutex> lock(mutex_);
    Lost& lost = is_scan ? lost_scan_ : lost_camera_;
    if (stamp >= lost.stamp) lost = {stamp, why};
    if (is_scan) {
        if (why.code() == StatusCode::kOverloaded)
            ++stats_.scans_dropped;
        else
            ++stats_.scans_rejected;
    }
    stats_.last_error =
        std::string(is_scan ? "scan" : "camera frame") + " at " + std::to_string(stamp) + " ns " +
        (why.code() == StatusCode::kOverloaded ? "dropped: " : "refused: ") + why.message();
    last_seen_ = SteadyClock::now();
}

SyncCheck Session::CheckOne(const char* what, TimestampNs min, TimestampNs integrated,
                            const Lost& lost) const {
    if (min <= 0 || integrated >= min) return {true, Status::Ok()};
    if (lost.stamp >= min) {
        // The newest data at or after the wanted stamp never made it: say why, with its code
        // (OVERLOADED for a full ingest queue, BAD_INPUT for a refused message, ...).
        return {true, Status(lost.why.code(), "robot '" + robot_id_ + "': " + what + " at " +
                                                  std::to_string(lost.stamp) + " ns was " +
                                                  (lost.why.code() == StatusCode::kOverloaded
                                                       ? "dropped, not integrated: "
                                                       : "refused: ") +
                                                  lost.why.message())};
    }
    return {false, Status::Ok()};
}

SyncCheck Session::Check(TimestampNs min_scan, TimestampNs min_camera) const {
    std::lock_guard<std::mutex> lock(mutex_);
    SyncCheck scan = CheckOne("scan", min_scan, stats_.last_scan_stamp, lost_scan_);
    if (scan.done && !scan.status.ok()) return scan;
    SyncCheck camera = CheckOne("camera frame", min_camera, stats_.last_camera_stamp, lost_camera_);
    if (camera.done && !camera.status.ok()) return camera;
    return {scan.done && camera.done, Status::Ok()};
}

void Session::MarkQueried() {
    std::lock_guard<std::mutex> lock(mutex_);
    ++stats_.queries;
}

cv::Mat Session::Camera() const {
    std::lock_guard<std::mutex> camera_lock(camera_mutex_);
    return source_->Camera();
}

Result<PlaceObservation> Session::Build() const {
    Result<PlaceObservation> obs = [&] {
        std::scoped_lock<std::mutex, std::mutex> source_lock(source_mutex_, camera_mutex_);
        return source_->Build();
    }();
    std::lock_guard<std::mutex> lock(mutex_);
    if (!obs.ok() && !stats_.last_error.empty()) {
        return Status(obs.status().code(), obs.status().message() + " (" + stats_.last_error + ")");
    }
    return obs;
}

SessionStats Session::stats() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return stats_;
}

SteadyClock::time_point Session::last_seen() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return last_seen_;
}

std::string Session::owner() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return owner_;
}

void Session::set_owner(std::string owner) {
    std::lock_guard<std::mutex> lock(mutex_);
    owner_ = std::move(owner);
}

}  // namespace coral::server
