#pragma once
// Plain data types shared by every layer. No DDS, torch, FLANN or PCL types here.
#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

namespace coral {

// One LiDAR return in the sensor frame: KITTI .bin layout (float32 x y z intensity).
struct LidarPoint {
    float x = 0.f;          // [m]
    float y = 0.f;          // [m]
    float z = 0.f;          // [m]
    float intensity = 0.f;  // 0..1 (KITTI reflectance)
};
using LidarCloud = std::vector<LidarPoint>;

// Nanoseconds since the epoch of the data's clock.
using TimestampNs = int64_t;

// Pinhole camera intrinsics with optional distortion (OpenCV / ROS plumb_bob order).
struct CameraIntrinsics {
    int width = 0;   // [px]
    int height = 0;  // [px]
    Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
    std::vector<double> distortion;  // k1 k2 p1 p2 k3 ... (empty = none)
    std::string distortion_model = "plumb_bob";
};

// 6x6 pose covariance, order x y z roll pitch yaw [m^2, rad^2].
using PoseCovariance = Eigen::Matrix<double, 6, 6>;

}  // namespace coral

namespace coral {

// A global place descriptor (256-D for CORAL-VLAD), L2-normalised.
using Descriptor = std::vector<float>;

}  // namespace coral
