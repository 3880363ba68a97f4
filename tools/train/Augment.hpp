#pragma once
// Training-time augmentation of a prepared sample: colour jitter and a small random crop of the
// camera image, with the projection grid moved so every cell still samples the same scene
// point (cells leaving the crop are masked), and a random yaw rotation of the structural input
// (a robot-centred elevation image with its projection grid) about the robot.
#include <random>

#include "common/net/Preprocess.hpp"
#include "tools/train/TrainConfig.hpp"

namespace coral::train {

PreparedSample Augment(const PreparedSample& sample, const AugmentConfig& config,
                       std::mt19937_64& rng);

// The crop part alone, exposed for tests: crop [x0, x0 + w) x [y0, y0 + h) in pixels of the
// (already resized) image, resized back to the input size.
PreparedSample CropSample(const PreparedSample& sample, double x0, double y0, double w, double h);

// The rotation part alone: cell content turned by `yaw_rad` (counter-clockwise seen from above,
// as the robot turning right by that angle) about the window centre, nearest cell; cells whose
// source lies outside the window become empty (0) and masked.
PreparedSample RotateStructure(const PreparedSample& sample, double yaw_rad);

}  // namespace coral::train
