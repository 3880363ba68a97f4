#pragma once
// What a robot session needs from the elevation component: integrate scans with poses, keep the
// latest camera frame, and build the observation the network embeds. The production source
// wraps common/elevation's ObservationBuilder; tests substitute doubles.
#include <functional>
#include <memory>
#include <opencv2/core.hpp>

#include "common/core/Status.hpp"
#include "common/core/Types.hpp"
#include "common/elevation/Observation.hpp"

namespace coral::server {

// AddScan and SetCamera touch disjoint state and may run at the same time (the session calls
// them from its scan and camera threads); Build and Reset run alone.
class ObservationSource {
  public:
    virtual ~ObservationSource() = default;
    // Scans must come with increasing stamps; a rejected scan leaves the state unchanged.
    virtual Status AddScan(PointView cloud, const Eigen::Isometry3d& T_world_lidar,
                           TimestampNs stamp, const PoseCovariance* covariance) = 0;
    virtual Status SetCamera(const cv::Mat& image, const CameraIntrinsics& intrinsics,
                             const Eigen::Isometry3d& T_lidar_camera, TimestampNs stamp) = 0;
    // The frame SetCamera will keep (the production source downscales it to the network's
    // input size). Stateless: the session runs it outside its lock, beside a scan's integration.
    virtual cv::Mat PrepareCamera(const cv::Mat& image,
                                  const CameraIntrinsics& /*intrinsics*/) const {
        return image;
    }
    // The frame the next Build's observation will carry (the same buffer), empty when none or
    // when the source cannot tell. Reads what SetCamera writes: not at the same time.
    virtual cv::Mat Camera() const { return {}; }
    // NOT_READY while there is nothing to describe yet.
    virtual Result<PlaceObservation> Build() const = 0;
    // Forgets every scan and the camera frame (a robot that restarted its clock).
    virtual void Reset() = 0;
};

using ObservationSourceFactory = std::function<std::unique_ptr<ObservationSource>()>;

}  // namespace coral::server
