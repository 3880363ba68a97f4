#pragma once
// Network-ready form of one PlaceObservation, shared by Embed (server, build-map, eval) and
// training (which caches it per dataset): the camera image resized to the net input and turned
// to RGB, the elevation grey image, and the projection grid + mask. No torch types here.
#include <opencv2/core.hpp>
#include <vector>

#include "common/core/Status.hpp"
#include "common/elevation/Observation.hpp"
#include "common/net/NetConfig.hpp"

namespace coral {

struct PreparedSample {
    cv::Mat image_rgb;           // CV_8UC3, image_height x image_width (zeros without a camera)
    cv::Mat elevation;           // CV_8UC1, elevation_rows x elevation_cols
    std::vector<float> grid_xy;  // rows * cols * 2, grid_sample coordinates
    std::vector<uint8_t> mask;   // rows * cols, 1 = projects into the image
};

// A BGR8 camera frame as the network takes it: resized to the config's input size (INTER_AREA,
// unless it already has that size) and turned to RGB (CV_8UC3). The caller checks the type.
cv::Mat PrepareImage(const cv::Mat& image_bgr, const NetConfig& config);

// Checks sizes against the config (elevation and projection grid must match it) and resizes.
Result<PreparedSample> Prepare(const PlaceObservation& observation, const NetConfig& config);

}  // namespace coral
