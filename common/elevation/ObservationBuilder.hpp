#pragma once
// The one code path from scans, poses and a camera frame to a PlaceObservation: used by the
// server (one per robot session), `coral build-map`, `coral eval`, training and the
// `coral elevation-image` tool. Not thread-safe: one owner at a time.
#include <opencv2/core.hpp>
#include <optional>

#include "common/core/Status.hpp"
#include "common/core/Types.hpp"
#include "common/elevation/ElevationImage.hpp"
#include "common/elevation/ElevationMap.hpp"
#include "common/elevation/Observation.hpp"

namespace coral {

struct ObservationConfig {
    ElevationMapConfig map;
    ElevationImageConfig image;
    bool geometry = true;  // also build PlaceObservation::geometry (for registration)
    // The network's camera input size: a frame is downscaled to it (INTER_AREA, as the network's
    // preprocessing does) when it is set, so that a query does not pay for it. 0 = kept as sent.
    int camera_width = 0;
    int camera_height = 0;

    // Also checks that the map holds the image window at any heading.
    Status Validate() const;
    // Smallest even map side [cells] that holds the image window at any heading.
    int MapCellsForWindow() const;
    // Grows map.size_cells to MapCellsForWindow() when smaller (never shrinks): used where the
    // window is not the user's choice (a model file records it) or the map size was left unset.
    void GrowMapToWindow();
};

// AddScan and SetCamera touch disjoint members (the map / the camera frame), so a caller may
// run them at the same time on two threads (the server's session does); Build, Reset and
// ClearCamera need both quiet.
class ObservationBuilder {
  public:
    explicit ObservationBuilder(const ObservationConfig& config);  // throws on an invalid config

    // Fuses a scan (LiDAR frame) at T_world_lidar. BAD_INPUT for malformed input or a stamp not
    // after the last; a pose jump resets the map (see last_report().reset_reason).
    Status AddScan(PointView cloud, const Eigen::Isometry3d& T_world_lidar, TimestampNs stamp,
                   const std::optional<PoseCovariance>& covariance = std::nullopt);
    // Latest camera frame (BGR8, size must match the intrinsics, or be the config's camera size
    // when it came from PrepareCamera). Kept as it is (shared, not copied) unless the config
    // asks for a camera size, which it is then downscaled to.
    Status SetCamera(const cv::Mat& image_bgr, const CameraIntrinsics& intrinsics,
                     const Eigen::Isometry3d& T_lidar_camera, TimestampNs stamp);
    // The frame SetCamera would keep: downscaled to the config's camera size when it has the
    // intrinsics' size and is BGR8, else returned as it is (SetCamera then judges it). Touches
    // no state, so a caller may run it outside the lock that guards the builder.
    cv::Mat PrepareCamera(const cv::Mat& image_bgr, const CameraIntrinsics& intrinsics) const;
    void ClearCamera();
    // Elevation image at the last scan's pose, the latest camera frame and the projection grid
    // (all masked without a camera). NOT_READY before the first scan.
    Result<PlaceObservation> Build() const;
    // Forgets scans and camera (e.g. a robot session restarted).
    void Reset();

    const ScanReport& last_report() const { return last_report_; }
    const ElevationMap& map() const { return map_; }
    const ObservationConfig& config() const { return config_; }
    TimestampNs camera_stamp() const { return camera_stamp_; }
    // The frame Build's observation carries (shared, not copied; empty without a camera).
    const cv::Mat& camera_image() const { return image_; }

  private:
    bool DownscalesCamera() const;

    ObservationConfig config_;
    ElevationMap map_;
    ScanReport last_report_;
    cv::Mat image_;
    CameraIntrinsics intrinsics_;
    Eigen::Isometry3d T_lidar_camera_ = Eigen::Isometry3d::Identity();
    TimestampNs camera_stamp_ = 0;
};

}  // namespace coral
