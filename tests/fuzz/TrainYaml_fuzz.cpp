// A training config (model, elevation and training sections) through TrainConfigFromYamlText and
// Validate.
#include <string>

#include "tests/fuzz/FuzzSupport.hpp"
#include "tools/train/TrainYaml.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string text(reinterpret_cast<const char*>(data), size);
    const auto config = coral::train::TrainConfigFromYamlText(text);
    if (config.ok()) (void)coral::train::Validate(*config);
    return 0;
}
