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

// Points read in place, not owned: a LidarCloud, or a buffer laid out as LidarPoint (a scan
// message's data, integrated without a copy). The points must outlive the view.
class PointView {
  public:
    PointView() = default;
    PointView(const LidarCloud& cloud) : data_(cloud.data()), size_(cloud.size()) {}  // NOLINT
    PointView(const LidarPoint* data, size_t size) : data_(data), size_(size) {}
    size_t size() const { return size_; }
    bool empty() const { return size_ == 0; }
    const LidarPoint& operator[](size_t i) const { return data_[i]; }
    const LidarPoint& front() const { return data_[0]; }
    const LidarPoint* begin() const { return data_; }
    const LidarPoint* end() const { return data_ + size_; }

  private:
    const LidarPoint* data_ = nullptr;
    size_t size_ = 0;
};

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
