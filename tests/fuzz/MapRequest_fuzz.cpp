// MapRequest as the server receives it: CDR bytes -> message -> ValidateMapRequest -> the path
// policy that LOAD and SAVE paths must pass (resolved against one allowed folder).
#include <filesystem>
#include <fstream>

#include "coralPubSubTypes.h"
#include "server/MapPathPolicy.hpp"
#include "server/RequestValidator.hpp"
#include "tests/fuzz/FuzzSupport.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    using namespace coral;
    // An allowed folder with one map file in it, so that resolution can also succeed.
    static const server::MapPathPolicy policy = [] {
        const std::filesystem::path dir = "/tmp/coral-fuzz-maps";
        std::filesystem::create_directories(dir);
        std::ofstream(dir / "a.map") << "map";
        return server::MapPathPolicy({dir.string()});
    }();
    msg::MapRequest m;
    if (!fuzz::DeserializeCdr<msg::MapRequestPubSubType>(data, size, m)) return 0;
    if (!server::ValidateMapRequest(m).ok()) return 0;
    if (m.op() != msg::MAP_LOAD && m.op() != msg::MAP_SAVE) return 0;
    const Result<std::string> resolved = policy.Resolve(m.path(), m.op() == msg::MAP_LOAD);
    if (resolved.ok())
        fuzz::Expect(resolved->rfind(policy.allowed().front() + "/", 0) == 0,
                     "a resolved map path lies outside the allowed folder");
    return 0;
}
