#pragma once
// The KITTI odometry file formats, read and written in one place so that the simulator and the
// reader cannot disagree: calib.txt (`P2:`, `Tr:` as 3x4 row-major), poses/<run>.txt (left camera
// cam0 in world, 12 numbers a line), times.txt (seconds a line), velodyne/NNNNNN.bin (float32
// x y z intensity). Errors name the file and the 1-based line.
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "common/core/Status.hpp"
#include "common/core/Types.hpp"

namespace coral::kitti {

using Matrix34d = Eigen::Matrix<double, 3, 4>;

struct Calib {
    Matrix34d P2 = Matrix34d::Zero();                                // image_2 projection
    Eigen::Isometry3d T_cam0_lidar = Eigen::Isometry3d::Identity();  // `Tr:` (p_cam0 = Tr p_velo)

    // K of image_2: left 3x3 block of P2.
    Eigen::Matrix3d K() const { return P2.leftCols<3>(); }
    // Rectified cam0 -> cam2: translation K^-1 * P2.col(3), no rotation (KITTI convention).
    Eigen::Isometry3d T_cam2_cam0() const;
    // camera = image_2: inverse(T_cam2_cam0 * Tr).
    Eigen::Isometry3d T_lidar_camera() const { return (T_cam2_cam0() * T_cam0_lidar).inverse(); }
};

// Six-digit frame file stem, "000042".
std::string FrameStem(int index);

Result<Calib> ReadCalib(const std::string& path);
// Writes P0..P3 (P0 = P1 = K|0 style rectified cameras, P2/P3 with their baselines) and Tr.
Status WriteCalib(const std::string& path, const Eigen::Matrix3d& K, double cam2_baseline_m,
                  const Eigen::Isometry3d& T_cam0_lidar);

// Poses as stored: T_world_cam0 per line (rotation re-orthonormalised on reading).
Result<std::vector<Eigen::Isometry3d>> ReadPoses(const std::string& path);
Status WritePoses(const std::string& path, const std::vector<Eigen::Isometry3d>& T_world_cam0);

Result<std::vector<double>> ReadTimes(const std::string& path);  // [s]
Status WriteTimes(const std::string& path, const std::vector<double>& times_s);

Result<LidarCloud> ReadVelodyne(const std::string& path);
Status WriteVelodyne(const std::string& path, const LidarCloud& cloud);

// Width and height from a PNG's IHDR chunk without decoding it.
Result<Eigen::Vector2i> ReadPngSize(const std::string& path);

}  // namespace coral::kitti
