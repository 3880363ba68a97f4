#pragma once
// One robot's state on the server: its observation source (accumulated elevation map and latest
// camera frame) and the stamps a read-your-writes request may wait for. Thread-safe.
#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>

#include "server/ObservationSource.hpp"

namespace coral::server {

using SteadyClock = std::chrono::steady_clock;

struct SessionStats {
    int64_t scans = 0;           // integrated
    int64_t scans_rejected = 0;  // refused by the source (stamp order, pose jump, ...)
    int64_t cameras = 0;
    TimestampNs last_scan_stamp = 0;
    TimestampNs last_camera_stamp = 0;
    std::string last_error;  // why the last scan or frame was refused
};

class Session {
  public:
    Session(std::string robot_id, std::unique_ptr<ObservationSource> source);

    const std::string& robot_id() const { return robot_id_; }
    Status AddScan(const LidarCloud& cloud, const Eigen::Isometry3d& T_world_lidar,
                   TimestampNs stamp, const PoseCovariance* covariance);
    Status SetCamera(const cv::Mat& image, const CameraIntrinsics& intrinsics,
                     const Eigen::Isometry3d& T_lidar_camera, TimestampNs stamp);
    // Records that a scan (or camera frame) with this stamp was dropped before integration.
    void MarkDropped(bool is_scan, TimestampNs stamp, const std::string& why);
    // Waits until a scan with stamp >= min_scan and a frame with stamp >= min_camera (0 = any)
    // were handled (integrated or refused), or until `until`. True when both were reached.
    bool WaitFor(TimestampNs min_scan, TimestampNs min_camera, SteadyClock::time_point until) const;
    Result<PlaceObservation> Build() const;
    SessionStats stats() const;
    SteadyClock::time_point last_seen() const;

  private:
    const std::string robot_id_;
    std::unique_ptr<ObservationSource> source_;
    mutable std::mutex mutex_;
    mutable std::condition_variable changed_;
    SessionStats stats_;
    TimestampNs handled_scan_stamp_ = 0;  // newest stamp seen, even when refused
    TimestampNs handled_camera_stamp_ = 0;
    SteadyClock::time_point last_seen_;
};

}  // namespace coral::server
