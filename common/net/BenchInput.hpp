#pragma once
// Random network inputs of the configured sizes (benchmarks and tests).
#include "common/net/CoralVlad.hpp"

namespace coral::net {

NetInput RandomInput(const NetConfig& config, int64_t batch, uint64_t seed);

// RandomInput whose cells look at the image below normalised row y_top only (grid y in [y_top,
// 1]): what a camera that sees the ground ahead samples. The visual stream's last convolution
// then computes those rows alone (CoralVladImpl::sampled_rows), with primitives of its own.
NetInput CameraBandInput(const NetConfig& config, int64_t batch, uint64_t seed, float y_top);

}  // namespace coral::net
