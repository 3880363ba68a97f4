#pragma once
// One robot's state on the server: its observation source (accumulated elevation map and latest
// camera frame), the participant that owns it, and what a read-your-writes request needs to know
// about the stamps it names: integrated, still on the way, or lost (dropped by a full ingest
// queue or refused, with the reason). Thread-safe.
#include <chrono>
#include <memory>
#include <mutex>
#include <string>

#include "server/ObservationSource.hpp"

namespace coral::server {

using SteadyClock = std::chrono::steady_clock;

struct SessionStats {
    int64_t scans = 0;           // integrated
    int64_t scans_rejected = 0;  // refused (conversion, stamp order, pose jump, ...)
    int64_t scans_dropped = 0;   // dropped before integration (ingest queue full)
    int64_t cameras = 0;
    int64_t queries = 0;   // recognise requests answered OK
    int64_t restarts = 0;  // jumps back in time that started the session over
    TimestampNs last_scan_stamp = 0;
    TimestampNs last_camera_stamp = 0;
    std::string last_error;  // why the last scan or frame was refused or dropped
};

// What a robot's stamps must do (issue 16 item 2): a scan or frame stamped more than
// max_future_s ahead of the server's clock is refused; one not after the stream's previous is
// refused too, unless it is more than restart_back_s earlier: the robot restarted its clock
// (a replay from the start, a reboot with sim time), so the session starts over, as ROS's tf
// clears its buffer on a jump back in time.
struct StampRules {
    double max_future_s = 86400.0;
    double restart_back_s = 10.0;
};

// Where the data a request waits for stands: pending (keep waiting), or done with the status
// to answer with (OK: integrated; otherwise why it never will be).
struct SyncCheck {
    bool done = false;
    Status status;
};

class Session {
  public:
    Session(std::string robot_id, std::string owner, std::unique_ptr<ObservationSource> source,
            StampRules rules = {});

    const std::string& robot_id() const { return robot_id_; }
    Status AddScan(PointView cloud, const Eigen::Isometry3d& T_world_lidar, TimestampNs stamp,
                   const PoseCovariance* covariance);
    Status SetCamera(const cv::Mat& image, const CameraIntrinsics& intrinsics,
                     const Eigen::Isometry3d& T_lidar_camera, TimestampNs stamp);
    // A scan (or camera frame) with this stamp will never be integrated: dropped by a full
    // ingest queue (status OVERLOADED) or refused before integration (BAD_INPUT, ...).
    void MarkLost(bool is_scan, TimestampNs stamp, const Status& why);
    // Whether a scan with stamp >= min_scan and a frame with stamp >= min_camera (0 = any)
    // were integrated, are still pending, or were lost.
    SyncCheck Check(TimestampNs min_scan, TimestampNs min_camera) const;
    // Records a completed query; a session that has answered one is never displaced by a
    // newcomer (SessionTable).
    void MarkQueried();
    Result<PlaceObservation> Build() const;
    // The camera frame the next Build will carry (ObservationSource::Camera); empty when none.
    cv::Mat Camera() const;
    SessionStats stats() const;
    SteadyClock::time_point last_seen() const;
    SteadyClock::time_point created() const { return created_; }

    // The participant (DDS GUID prefix) whose sensor data this session accepts; "" = unbound
    // (the owner left the domain; the next publisher binds it).
    std::string owner() const;
    void set_owner(std::string owner);

  private:
    struct Lost {
        TimestampNs stamp = 0;
        Status why;
    };
    SyncCheck CheckOne(const char* what, TimestampNs min, TimestampNs integrated,
                       const Lost& lost) const;
    // BAD_INPUT for a stamp the rules refuse. A jump back restarts the session: with
    // needs_restart null (all three locks held) at once; otherwise *needs_restart is set and
    // nothing changes (mutex_ held), so that the caller takes the locks and asks again.
    Status AdmitStamp(TimestampNs stamp, TimestampNs previous, const char* what,
                      bool* needs_restart);

    const std::string robot_id_;
    const SteadyClock::time_point created_;
    std::unique_ptr<ObservationSource> source_;
    const StampRules rules_;
    // Lock order: source_mutex_ (the observation source's scans: integration), camera_mutex_
    // (its camera frame), mutex_ (everything else, never held while a scan is integrated).
    // Build and a restart take all of them.
    mutable std::mutex source_mutex_;
    mutable std::mutex camera_mutex_;
    mutable std::mutex mutex_;
    std::string owner_;
    SessionStats stats_;
    Lost lost_scan_, lost_camera_;  // the newest (by stamp) lost scan / frame
    SteadyClock::time_point last_seen_;
};

}  // namespace coral::server
