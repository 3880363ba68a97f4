#pragma once
// coral-client subcommands register themselves from their own file (CmdQuery.cpp, ...) through
// the shared registry (common/core/Subcommands.hpp), and share the DDS options and JSON output
// helpers declared here.
#include <CLI/CLI.hpp>
#include <chrono>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "client/Client.hpp"
#include "common/core/Subcommands.hpp"

namespace coral::clienttool {

using Registration = coral::SubcommandRegistration;

// Options every subcommand takes: where the server is and how to talk to it.
struct DdsOptions {
    int domain = 0;
    std::string prefix = "coral";
    std::string transport = "shm+udp";
    std::vector<std::string> interfaces;
    std::vector<std::string> peers;
    std::string profiles_xml;
    std::string profile;
    std::string enclave;  // DDS Security enclave folder (scripts/make-keystore); empty = off
    // Fleets (docs/fleet.md): partitions always addressed, and a region table file by which
    // the pose of each published scan adds the partitions of the regions it is in or near.
    std::vector<std::string> partitions;
    std::string regions_file;
    int discovery_ms = 5000;  // how long to wait for the server to be discovered
    bool json = false;
};
// json_flag: add --json as a flag (bench takes --json OUT instead).
void AddDdsOptions(CLI::App* sub, DdsOptions& options, bool json_flag = true);
// Throws CLI::ValidationError for a bad transport, partition or region table.
ClientConfig MakeClientConfig(const DdsOptions& options, const std::string& client_id = "");

// Prints `j` (with --json) or `text`; returns the exit code for a status.
int Report(const DdsOptions& options, const nlohmann::json& j, const std::string& text,
           const coral::Status& status);
int ExitCodeFor(const coral::Status& status);
nlohmann::json ToJson(const RecognizeResult& r);
nlohmann::json ToJson(const MapResult& r);
nlohmann::json ToJson(const ServerStatusInfo& s);

}  // namespace coral::clienttool
