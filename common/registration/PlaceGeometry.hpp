#pragma once
// The local geometry a map stores with each place for registration (issue 14): the place's
// elevation image as its grey image (0 = no data, 1..255 = the window's height range, about
// 2 cm per step), PNG-compressed, in the map's GeometryWindow. Decoding gives back an
// ElevationImage that registers exactly like the one it was made from.
#include <vector>

#include "common/core/Status.hpp"
#include "common/elevation/ElevationImage.hpp"
#include "common/elevation/Observation.hpp"
#include "common/map/PlaceMap.hpp"

namespace coral {

GeometryWindow WindowOf(const ElevationImageConfig& config,
                        GeometrySampling sampling = GeometrySampling::kMean);
ElevationImageConfig ConfigOf(const GeometryWindow& window);

// The observation's image sampled as `sampling` says (the elevation image for kHighest, the
// geometry image for kMean); null when the observation has no such image.
const ElevationImage* ImageForSampling(const PlaceObservation& observation,
                                       GeometrySampling sampling);

// PNG of image.grey (CV_8UC1 of the window's size); BAD_INPUT otherwise.
Result<std::vector<uint8_t>> EncodePlaceGeometry(const ElevationImage& image);

// The place's elevation image: grey, valid (grey > 0), heights of the grey values, and the
// window frame in the LiDAR frame from the place's pose (the gravity-aligned heading frame).
// BAD_INPUT when the bytes are no PNG of the window's size; NOT_FOUND when empty (no geometry).
Result<ElevationImage> DecodePlaceGeometry(const std::vector<uint8_t>& bytes,
                                           const GeometryWindow& window,
                                           const Eigen::Isometry3d& T_world_lidar);

}  // namespace coral
