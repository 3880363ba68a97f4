// Model files through DecodeModel (the in-memory half of LoadModelFile: header, sizes, checksum,
// fingerprint, the config YAML, the network it describes and its weights section). The first
// byte picks the form of the rest: even, a model file as it is; odd, a u16 length, the config
// YAML and the weights section, assembled into a file with a valid checksum and fingerprint
// (EncodeParts) so that mutations reach the config and the weights.
#include <string>

#include "common/net/ModelFile.hpp"
#include "tests/fuzz/FuzzSupport.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    using namespace coral;
    if (size < 1) return 0;
    const char* rest = reinterpret_cast<const char*>(data + 1);
    const size_t n = size - 1;
    std::string file;
    if ((data[0] & 1) == 0) {
        file.assign(rest, n);
    } else {
        if (n < 2) return 0;
        uint16_t config_bytes = 0;
        std::memcpy(&config_bytes, rest, 2);
        const size_t config_n = std::min<size_t>(config_bytes, n - 2);
        const std::string config(rest + 2, config_n);
        const std::string weights(rest + 2 + config_n, n - 2 - config_n);
        file = net::EncodeParts(config, weights, ModelInfo{});
    }
    const Result<net::LoadedModel> model = net::DecodeModel(file, "fuzz.model");
    if (!model.ok()) return 0;
    // The bound DecodeModel refuses oversized configs with must hold for every real network.
    net::CoralVlad network = model->net;  // a holder: shares the module
    fuzz::Expect(net::MinParameterCount(network->config) <=
                     static_cast<double>(net::CountParameters(*network)),
                 "MinParameterCount exceeds the network's parameter count");
    return 0;
}
