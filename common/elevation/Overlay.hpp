#pragma once
// The camera image with every elevation cell that projects into it drawn as a dot coloured by the
// cell's height (turbo: low blue, high red): the check that the LiDAR-to-camera extrinsics and
// intrinsics put the bird's-eye-view cells where the camera saw them (`coral elevation-image
// --overlay`, `coral-client replay --view`).
#include <opencv2/core.hpp>

#include "common/elevation/Observation.hpp"

namespace coral {

// A copy of obs.image (BGR8) with the dots and a caption; empty when obs has no image.
cv::Mat DrawProjectionOverlay(const PlaceObservation& obs);

}  // namespace coral
