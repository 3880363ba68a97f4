#include "server/Session.hpp"

#include <algorithm>

namespace coral::server {

Session::Session(std::string robot_id, std::unique_ptr<ObservationSource> source)
    : robot_id_(std::move(robot_id)), source_(std::move(source)), last_seen_(SteadyClock::now()) {}

Status Session::AddScan(const LidarCloud& cloud, const Eigen::Isometry3d& T_world_lidar,
                        TimestampNs stamp, const PoseCovariance* covariance) {
    std::lock_guard<std::mutex> lock(mutex_);
    Status status = source_->AddScan(cloud, T_world_lidar, stamp, covariance);
    if (status.ok()) {
        ++stats_.scans;
        stats_.last_scan_stamp = stamp;
    } else {
        ++stats_.scans_rejected;
        stats_.last_error = "scan at " + std::to_string(stamp) + " ns refused: " + status.message();
    }
    handled_scan_stamp_ = std::max(handled_scan_stamp_, stamp);
    last_seen_ = SteadyClock::now();
    changed_.notify_all();
    return status;
}

Status Session::SetCamera(const cv::Mat& image, const CameraIntrinsics& intrinsics,
                          const Eigen::Isometry3d& T_lidar_camera, TimestampNs stamp) {
    std::lock_guard<std::mutex> lock(mutex_);
    Status status = source_->SetCamera(image, intrinsics, T_lidar_camera, stamp);
    if (status.ok()) {
        ++stats_.cameras;
        stats_.last_camera_stamp = stamp;
    } else {
        stats_.last_error =
            "camera frame at " + std::to_string(stamp) + " ns refused: " + status.message();
    }
    handled_camera_stamp_ = std::max(handled_camera_stamp_, stamp);
    last_seen_ = SteadyClock::now();
    changed_.notify_all();
    return status;
}

void Session::MarkDropped(bool is_scan, TimestampNs stamp, const std::string& why) {
    std::lock_guard<std::mutex> lock(mutex_);
    TimestampNs& handled = is_scan ? handled_scan_stamp_ : handled_camera_stamp_;
    handled = std::max(handled, stamp);
    stats_.last_error = std::string(is_scan ? "scan" : "camera frame") + " at " +
                        std::to_string(stamp) + " ns dropped: " + why;
    changed_.notify_all();
}

bool Session::WaitFor(TimestampNs min_scan, TimestampNs min_camera,
                      SteadyClock::time_point until) const {
    std::unique_lock<std::mutex> lock(mutex_);
    return changed_.wait_until(lock, until, [&] {
        return handled_scan_stamp_ >= min_scan && handled_camera_stamp_ >= min_camera;
    });
}

Result<PlaceObservation> Session::Build() const {
    std::lock_guard<std::mutex> lock(mutex_);
    Result<PlaceObservation> obs = source_->Build();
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

}  // namespace coral::server
