#pragma once
// YAML for NetConfig (the `model:` section of configs/train/*.yaml and of a model file).
#include <string>

#include "common/core/Status.hpp"
#include "common/net/NetConfig.hpp"

namespace YAML {
class Node;
}

namespace coral {

// Fills a NetConfig from a `model:` mapping: `preset` first (default paper), then any key
// overrides that preset. Unknown keys are errors so that typos are not silently ignored.
Result<NetConfig> NetConfigFromYaml(const YAML::Node& model);
Result<NetConfig> NetConfigFromYamlText(const std::string& text);  // text holds a `model:` map
std::string NetConfigToYamlText(const NetConfig& config);          // inverse of the above

}  // namespace coral
