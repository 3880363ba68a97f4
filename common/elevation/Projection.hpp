#pragma once
// BEV-to-camera projection (paper Sec. III-B, projection layer), done correctly: each cell with
// its elevation -> 3D point in the LiDAR frame -> camera frame (T_camera_lidar) -> pixel (K).
// Cells behind the camera (depth <= 0) or outside the image are masked (FACTS.md section 2).
#include <vector>

#include "common/core/Types.hpp"
#include "common/elevation/ElevationImage.hpp"

namespace coral {

struct ProjectionGrid {
    int rows = 0;
    int cols = 0;
    // Per cell (row-major), x then y in normalised image coordinates for bilinear sampling
    // (torch grid_sample, align_corners = false): -1 = left/top edge, +1 = right/bottom edge.
    // Independent of the network's input size because the image is resized, not cropped.
    std::vector<float> grid_xy;
    // Masked cells hold (-2, -2): outside, so grid_sample with zeros padding gives 0 there.
    std::vector<uint8_t> mask;  // 1 = valid cell that projects into the image with depth > 0
    int NumValid() const;
};

// Pixel (u, v) in the original image for a point in the camera frame (pixel centres at integer
// coordinates, OpenCV convention; plumb_bob distortion when given); false if depth <= 0.
bool ProjectToPixel(const Eigen::Vector3d& p_camera, const CameraIntrinsics& K,
                    Eigen::Vector2d& uv);

// Cells without elevation (not valid in the image) are masked.
ProjectionGrid ComputeProjection(const ElevationImage& image, const CameraIntrinsics& intrinsics,
                                 const Eigen::Isometry3d& T_lidar_camera);

}  // namespace coral
