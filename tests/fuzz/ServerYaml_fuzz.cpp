// coral-server's YAML config (every section, `ros2:` included) through LoadServerConfig and
// ValidateServerConfig.
#include "server/ServerConfig.hpp"
#include "tests/fuzz/FuzzSupport.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    static const coral::fuzz::ScratchFile file("server.yaml");
    const auto config = coral::server::LoadServerConfig(file.Write(data, size));
    if (config.ok()) (void)coral::server::ValidateServerConfig(*config);
    return 0;
}
