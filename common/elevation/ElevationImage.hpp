#pragma once
// The elevation image (paper Sec. III-A): a window cut from the elevation map in the robot's
// gravity-aligned heading frame, heights relative to the LiDAR scaled to grey 0..255.
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

namespace coral {

struct ElevationImageConfig {
    int rows = 80;  // cells ahead (forward) / across
    int cols = 80;
    double cell_size_m = 0.5;
    bool forward = true;          // true: window in front of the robot; false: centred
    double min_height_m = -2.0;   // grey 1 (relative to the LiDAR)
    double max_height_m = 3.1;    // grey 255
    bool fill_unobserved = true;  // 3x3 mean filter of observed neighbours
};

struct ElevationImage {
    cv::Mat grey;      // CV_8UC1 rows x cols; 0 = unobserved (after filling: still-empty cells)
    cv::Mat valid;     // CV_8UC1, 255 where observed or filled
    cv::Mat height_m;  // CV_32FC1 height relative to the LiDAR [m] (NaN where not valid)
    // Pose of the window frame in the LiDAR frame at query time: the gravity-aligned heading
    // frame (x forward, y left, z up) with origin at the LiDAR. Cell (r, c) centre in window
    // coordinates is given by CellCentre().
    Eigen::Isometry3d T_lidar_window = Eigen::Isometry3d::Identity();
    ElevationImageConfig config;

    // Window-frame x, y of the centre of cell (r, c) [m]. Row 0 is farthest ahead; column 0 is
    // leftmost (largest y).
    Eigen::Vector2d CellCentre(int r, int c) const;
};

}  // namespace coral
