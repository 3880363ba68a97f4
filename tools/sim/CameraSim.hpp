#pragma once
// Forward pinhole camera rendered by ray casting the same scene as the LiDAR, with
// per-condition appearance: sun (directional light, shadows), overcast (diffuse), dawn (low warm
// light, long shadows), night (street lights, lit windows, noise, over-exposure), snow (white
// ground and roofs, haze, low contrast); trees leafless in winter, coloured in autumn.
#include <opencv2/core.hpp>

#include "common/core/Types.hpp"
#include "tools/sim/SimTypes.hpp"
#include "tools/sim/World.hpp"

namespace coral::sim {

struct CameraImage {
    cv::Mat bgr;        // CV_8UC3
    cv::Mat object_id;  // CV_32SC1, kNoObject for sky
    cv::Mat depth_m;    // CV_32FC1, z in the camera frame; 0 for sky
};

struct CameraNoise {
    uint64_t seed = 0;    // per frame
    bool enabled = true;  // sensor noise, snowflakes
};

// Pixel (u, v) looks along K^-1 (u, v, 1) (pixel centres at integer coordinates, as OpenCV).
CameraImage RenderCamera(const World& world, const RunCondition& condition,
                         const DynamicScene* dynamics, const Eigen::Isometry3d& T_world_camera,
                         const CameraIntrinsics& intrinsics, const CameraNoise& noise);

}  // namespace coral::sim
