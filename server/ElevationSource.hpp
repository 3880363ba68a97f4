#pragma once
// The production observation source: common/elevation's ObservationBuilder per robot, set up
// from the config's `observation:` section and the model's input sizes.
#include "common/net/DescriptorModel.hpp"
#include "server/ObservationSource.hpp"
#include "server/ServerConfig.hpp"

namespace coral::server {

// The image size comes from the model; BAD_INPUT when the resulting config is invalid.
Result<ObservationSourceFactory> MakeElevationSourceFactory(const ServerConfig& config,
                                                            const ModelInfo& model);

}  // namespace coral::server
