#pragma once
// The server's DDS boundary: incoming sensor messages to core types (validated through
// idl/convert and the request validator), and outcomes to reply messages.
#include <opencv2/core.hpp>
#include <optional>

#include "coral.h"
#include "server/Jobs.hpp"

namespace coral::server {

struct ScanInput {
    std::string robot_id;
    // The points to integrate: in the message's own buffer when its layout allows
    // (msgconv::CloudViewOfMsg; valid while the message lives), else converted.
    std::optional<PointView> in_message;
    LidarCloud converted;
    PointView points() const { return in_message ? *in_message : PointView(converted); }
    Eigen::Isometry3d T_world_lidar = Eigen::Isometry3d::Identity();
    TimestampNs stamp = 0;
    std::optional<PoseCovariance> covariance;
};

struct CameraInput {
    std::string robot_id;
    cv::Mat image;  // BGR8
    CameraIntrinsics intrinsics;
    Eigen::Isometry3d T_lidar_camera = Eigen::Isometry3d::Identity();
    TimestampNs stamp = 0;
};

// Cheap checks of a sensor message (id, stamp, pose, covariance, the cloud's or image's layout,
// the camera info), no copy of the data: run on the DDS thread before a message is queued, so
// malformed messages never occupy an ingest queue. The *FromMsg conversions run them too.
Status CheckScanMsg(const coral::msg::ScanWithPose& msg);
Status CheckCameraMsg(const coral::msg::CameraFrame& msg);

Result<ScanInput> ScanFromMsg(const coral::msg::ScanWithPose& msg);
// Any supported encoding becomes BGR8; the camera info must describe the image's size.
Result<CameraInput> CameraFromMsg(const coral::msg::CameraFrame& msg);
// A job from a request that passed ValidateRecognizeRequest.
RecognizeJob JobFromMsg(const coral::msg::RecognizeRequest& msg, int default_deadline_ms);
void FillRecognizeReply(const RecognizeJob& job, const RecognizeOutcome& outcome,
                        coral::msg::RecognizeReply& reply);

}  // namespace coral::server
