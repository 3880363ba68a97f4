#pragma once
// `coral-server --check-config` (docs/service.md): the config with every key resolved (defaults
// filled in) as YAML that LoadServerConfig reads back, and the files it names (model, start-up
// map) loaded as the server's start-up would, without starting DDS.
#include <string>

#include "common/core/Status.hpp"
#include "server/ServerConfig.hpp"

namespace coral::server {

// Every key of the config, in the sections and names of configs/server.yaml.
std::string ServerConfigToYaml(const ServerConfig& config);

// Loads the model and the start-up map as the server would (the map's dimension, model
// fingerprint and index checked) and returns ServerConfigToYaml of the config as the server
// would run it (the elevation image geometry taken from the model), with a comment block saying
// what was checked: the model's size and geometry, the map's places and fingerprint match.
// The first error otherwise, naming the file or key.
Result<std::string> CheckServerConfig(const ServerConfig& config);

}  // namespace coral::server
