#pragma once
// The one place where TrainConfig meets YAML.
#include <string>

#include "common/core/Status.hpp"
#include "tools/train/TrainConfig.hpp"

namespace coral::train {

Result<TrainConfig> TrainConfigFromYamlText(const std::string& text);
Result<TrainConfig> LoadTrainConfig(const std::string& path);
Status Validate(const TrainConfig& config);

}  // namespace coral::train
