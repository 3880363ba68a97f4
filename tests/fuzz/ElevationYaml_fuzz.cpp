// The elevation section of a YAML config through LoadObservationConfig (map and image sections,
// validated).
#include "common/elevation/ElevationYaml.hpp"
#include "tests/fuzz/FuzzSupport.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    static const coral::fuzz::ScratchFile file("elevation.yaml");
    const auto config = coral::LoadObservationConfig(file.Write(data, size));
    if (config.ok()) coral::fuzz::Expect(config->Validate().ok(), "a loaded config is invalid");
    return 0;
}
