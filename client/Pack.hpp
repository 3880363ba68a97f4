#pragma once
// Packing the types robots already have (PCL clouds, cv::Mat, intrinsics, Eigen poses) into the
// CORAL/ROS 2 message types, and back. Image, intrinsics and pose conversions are the validated
// ones of idl/convert; this file adds PCL.
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "idl/convert/MsgConvert.hpp"

namespace coral::client {

using msgconv::ImageFromMsg;
using msgconv::ImageToMsg;
using msgconv::IntrinsicsFromMsg;
using msgconv::IntrinsicsToMsg;
using msgconv::PoseFromMsg;
using msgconv::PoseToMsg;

// PCL memory layout is kept: PointXYZI packs as x y z (pad) intensity with point_step 32,
// PointXYZ as x y z with point_step 16, the padding bytes zeroed.
void PackCloud(const pcl::PointCloud<pcl::PointXYZI>& cloud, sensor_msgs::msg::PointCloud2& msg);
void PackCloud(const pcl::PointCloud<pcl::PointXYZ>& cloud, sensor_msgs::msg::PointCloud2& msg);

// Any field order, padding and x/y/z type FLOAT32/FLOAT64; missing intensity reads as 0.
Result<pcl::PointCloud<pcl::PointXYZI>> UnpackCloudXYZI(const sensor_msgs::msg::PointCloud2& msg);
Result<pcl::PointCloud<pcl::PointXYZ>> UnpackCloudXYZ(const sensor_msgs::msg::PointCloud2& msg);

}  // namespace coral::client
