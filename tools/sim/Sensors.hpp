#pragma once
// Sensor models of the simulated vehicle: a spinning multi-beam LiDAR and a forward pinhole
// camera (image_2), mounted like KITTI's: LiDAR 1.73 m above the ground, the camera slightly
// forward of and below it. Frames: vehicle/LiDAR x forward, y left, z up; camera x right,
// y down, z forward.
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "common/core/Status.hpp"
#include "common/core/Types.hpp"

namespace coral::sim {

struct LidarModel {
    std::string name = "hdl64";
    std::vector<double> elevation_deg;  // one per beam, top to bottom
    int azimuth_steps = 1800;           // firings per revolution
    double min_range_m = 0.9;
    double max_range_m = 120.0;
    double range_noise_m = 0.02;   // 1 sigma
    double dropout = 0.005;        // random miss probability per ray
    double mount_height_m = 1.73;  // above the ground under the vehicle origin

    int beams() const { return static_cast<int>(elevation_deg.size()); }
};

// hdl64 (KITTI HDL-64E: +2 .. -24.8 deg), vlp32 (+15 .. -25), vlp16 (+-15).
Result<LidarModel> LidarPreset(const std::string& name);

struct CameraModel {
    int width = 640;
    int height = 480;
    double hfov_deg = 80.0;
    // image_2 relative to the LiDAR, from the rig below.
    CameraIntrinsics Intrinsics() const;  // fx = fy from hfov, principal point at the centre
};

// "640x480" -> width, height (16..4096 each).
Result<CameraModel> ParseCameraSize(const std::string& text);

// Rig geometry, KITTI-like: cam0 (the rectified left grey camera that poses refer to) sits
// 0.27 m ahead of and 0.08 m below the LiDAR; image_2 is 0.06 m left of cam0.
struct SensorRig {
    LidarModel lidar;
    CameraModel camera;
    Eigen::Vector3d p_lidar_cam0 = Eigen::Vector3d(0.27, 0.0, -0.08);  // [m] in the LiDAR frame
    double cam2_baseline_m = 0.06;  // P2(0,3) / fx: T_cam2_cam0 translation x

    Eigen::Isometry3d T_cam0_lidar() const;  // calib.txt `Tr:`
    Eigen::Isometry3d T_cam2_cam0() const;
    Eigen::Isometry3d T_lidar_camera() const;  // camera = image_2
};

}  // namespace coral::sim
