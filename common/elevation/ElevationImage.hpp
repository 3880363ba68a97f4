#pragma once
// The elevation image (paper Sec. III-A): a window cut from the elevation map in the robot's
// gravity-aligned heading frame, heights relative to the LiDAR scaled to grey 0..255.
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <opencv2/core.hpp>

#include "common/core/Status.hpp"

namespace coral {

class ElevationMap;

struct ElevationImageConfig {
    int rows = 80;  // cells ahead (forward) / across
    int cols = 80;
    double cell_size_m = 0.5;
    bool forward = true;          // true: window in front of the robot; false: centred
    double min_height_m = -2.0;   // grey 1 (relative to the LiDAR)
    double max_height_m = 3.1;    // grey 255
    bool fill_unobserved = true;  // 3x3 mean filter of observed neighbours

    Status Validate() const;
    // Grey 1..255 for a height relative to the LiDAR (clamped), and back (cell centre value).
    uint8_t HeightToGrey(double height_m) const;
    double GreyToHeight(uint8_t grey) const;
    // float(GreyToHeight(v)) for every grey level v, NaN for 0 (no data): one lookup per cell
    // for the registration's height fields.
    std::array<float, 256> GreyToHeightTable() const;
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

// Window-frame x, y of the centre of cell (r, c) for a configuration (same as
// ElevationImage::CellCentre).
Eigen::Vector2d WindowCellCentre(const ElevationImageConfig& config, int r, int c);

// The gravity-aligned heading frame of a LiDAR pose: origin at the LiDAR, z up, x along the
// LiDAR's x axis projected on the horizontal plane.
Eigen::Isometry3d HeadingFrame(const Eigen::Isometry3d& T_world_lidar);

// Cuts the window at T_world_lidar from the map, scales heights relative to the LiDAR to grey and
// fills unobserved cells (Sec. III-A). A window cell as fine as a map cell takes the nearest map
// cell; a coarser one (cell_size_m = k map cells, k >= 2) the highest of the k x k map cells it
// covers, so that poles and walls are not lost between sample points.
ElevationImage BuildElevationImage(const ElevationMap& map, const Eigen::Isometry3d& T_world_lidar,
                                   const ElevationImageConfig& config);

// The same window for registration (issue 14): each cell the mean height of 2 x 2 sample points
// per map cell it spans. The highest map cell makes every edge jump by whole window cells as the
// robot moves (a wall anywhere in a cell fills it), which limits a relative pose to about a
// quarter cell; the mean keeps where in the cell the edge lies.
ElevationImage BuildGeometryImage(const ElevationMap& map, const Eigen::Isometry3d& T_world_lidar,
                                  const ElevationImageConfig& config);

}  // namespace coral
