#pragma once
// Conversions between the generated DDS message types and the core types (cv::Mat, LidarCloud,
// CameraIntrinsics, Eigen poses). Every *FromMsg validates and names the first problem found;
// this is the single place where untrusted message contents are checked.
#include <opencv2/core.hpp>
#include <optional>
#include <string>

#include "common/core/Status.hpp"
#include "common/core/Types.hpp"
#include "ros2.h"

namespace coral::msgconv {

// ---- time
TimestampNs TimeFromMsg(const builtin_interfaces::msg::Time& t);
builtin_interfaces::msg::Time TimeToMsg(TimestampNs stamp);

// Limits on what a message may declare (refused with BAD_INPUT above them).
constexpr uint32_t kMaxImageSide = 16384;
constexpr uint64_t kMaxCloudPoints = 8u << 20;  // 8 Mi points (an HDL-64 scan has ~120k)
constexpr size_t kMaxPointFields = 64;
constexpr size_t kMaxDistortion = 14;  // OpenCV's longest model (rational + thin prism + tilt)

// ---- images: mono8, mono16, rgb8, bgr8, rgba8, bgra8. The returned Mat owns its pixels and
// keeps the message's channel order (an rgb8 message gives an RGB Mat).
Result<cv::Mat> ImageFromMsg(const sensor_msgs::msg::Image& msg);
// The checks of ImageFromMsg without the copy: encoding, size, step (covering a row, a multiple
// of the channel size) and data length. Cheap; run before queueing.
Status CheckImageMsg(const sensor_msgs::msg::Image& msg);
// Encoding empty = derive from the Mat: CV_8UC1 mono8, CV_16UC1 mono16, CV_8UC3 bgr8, CV_8UC4
// bgra8.
Status ImageToMsg(const cv::Mat& image, const std::string& encoding, sensor_msgs::msg::Image& msg);
// Bytes per pixel of an encoding, 0 if unknown.
int BytesPerPixel(const std::string& encoding);

// ---- point clouds: x, y, z as FLOAT32 or FLOAT64 in any order and offset, point_step with
// padding, optional intensity (any numeric type; missing = 0). Non-finite points are skipped.
Result<LidarCloud> CloudFromMsg(const sensor_msgs::msg::PointCloud2& msg);
// The cloud's points in place, without a copy, when its layout is LidarPoint's (x, y, z,
// intensity FLOAT32 at offsets 0, 4, 8, 12, point_step 16, rows back to back, little-endian
// host): a 120,000-point scan then costs no 1.9 MB copy. nullopt for any other layout
// (CloudFromMsg converts those); BAD_INPUT as CloudFromMsg for a malformed one. Unlike
// CloudFromMsg the view keeps non-finite points (the elevation map skips them). Valid while
// `msg` lives and is not changed.
Result<std::optional<PointView>> CloudViewOfMsg(const sensor_msgs::msg::PointCloud2& msg);
// The layout checks of CloudFromMsg without reading points (fields, steps, data length, point
// count). Cheap; run before queueing.
Status CheckCloudMsg(const sensor_msgs::msg::PointCloud2& msg);
// Writes x y z intensity as FLOAT32, point_step 16, one row.
void CloudToMsg(const LidarCloud& cloud, sensor_msgs::msg::PointCloud2& msg);
// Size of one element of a PointField datatype (1..8), 0 if unknown.
int PointFieldSize(uint8_t datatype);

// ---- camera intrinsics
Result<CameraIntrinsics> IntrinsicsFromMsg(const sensor_msgs::msg::CameraInfo& msg);
void IntrinsicsToMsg(const CameraIntrinsics& intrinsics, sensor_msgs::msg::CameraInfo& msg);

// ---- poses (quaternions are normalised; a zero or non-finite one is an error)
Result<Eigen::Isometry3d> PoseFromMsg(const geometry_msgs::msg::Pose& msg);
geometry_msgs::msg::Pose PoseToMsg(const Eigen::Isometry3d& T);

}  // namespace coral::msgconv
