#include "tools/sim/Sensors.hpp"

#include <cmath>
#include <cstdio>

namespace coral::sim {
namespace {

std::vector<double> Linear(double top_deg, double bottom_deg, int beams) {
    std::vector<double> e(beams);
    for (int i = 0; i < beams; ++i) e[i] = top_deg + (bottom_deg - top_deg) * i / (beams - 1);
    return e;
}

}  // namespace

Result<LidarModel> LidarPreset(const std::string& name) {
    LidarModel m;
    m.name = name;
    if (name == "hdl64") {
        m.elevation_deg = Linear(2.0, -24.8, 64);
        m.azimuth_steps = 1024;  // KITTI's HDL-64E fires ~2000 times; --azimuth-steps 2048 for that
        m.max_range_m = 120.0;
        m.range_noise_m = 0.02;
    } else if (name == "vlp32") {
        m.elevation_deg = Linear(15.0, -25.0, 32);
        m.azimuth_steps = 1024;
        m.max_range_m = 200.0;
        m.range_noise_m = 0.03;
    } else if (name == "vlp16") {
        m.elevation_deg = Linear(15.0, -15.0, 16);
        m.azimuth_steps = 900;
        m.max_range_m = 100.0;
        m.range_noise_m = 0.03;
    } else {
        return Status::BadInput("unknown LiDAR model '" + name +
                                "' (expected hdl64, vlp32 or vlp16)");
    }
    return m;
}

CameraIntrinsics CameraModel::Intrinsics() const {
    CameraIntrinsics in;
    in.width = width;
    in.height = height;
    const double f = 0.5 * width / std::tan(0.5 * hfov_deg * M_PI / 180.0);
    in.K << f, 0.0, 0.5 * width, 0.0, f, 0.5 * height, 0.0, 0.0, 1.0;
    return in;
}

Result<CameraModel> ParseCameraSize(const std::string& text) {
    int w = 0, h = 0;
    char tail = 0;
    if (std::sscanf(text.c_str(), "%dx%d%c", &w, &h, &tail) != 2)
        return Status::BadInput("camera size '" + text + "' is not WIDTHxHEIGHT (e.g. 640x480)");
    if (w < 16 || h < 16 || w > 4096 || h > 4096)
        return Status::BadInput("camera size '" + text + "' out of range 16..4096");
    CameraModel m;
    m.width = w;
    m.height = h;
    return m;
}

Eigen::Isometry3d SensorRig::T_cam0_lidar() const {
    // Camera axes in the LiDAR frame: x_cam = -y_lidar, y_cam = -z_lidar, z_cam = x_lidar.
    Eigen::Matrix3d R_lidar_cam;
    R_lidar_cam.col(0) = Eigen::Vector3d(0, -1, 0);
    R_lidar_cam.col(1) = Eigen::Vector3d(0, 0, -1);
    R_lidar_cam.col(2) = Eigen::Vector3d(1, 0, 0);
    Eigen::Isometry3d T_lidar_cam0 = Eigen::Isometry3d::Identity();
    T_lidar_cam0.linear() = R_lidar_cam;
    T_lidar_cam0.translation() = p_lidar_cam0;
    return T_lidar_cam0.inverse();
}

Eigen::Isometry3d SensorRig::T_cam2_cam0() const {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = Eigen::Vector3d(cam2_baseline_m, 0.0, 0.0);
    return T;
}

Eigen::Isometry3d SensorRig::T_lidar_camera() const {
    return (T_cam2_cam0() * T_cam0_lidar()).inverse();
}

}  // namespace coral::sim
