#pragma once
// A YAML text written to a fresh file in the temp folder, for the config tests.
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

namespace coral::testing {

// `prefix` names the test ("coral_server_cfg"); every call gets its own file.
inline std::string WriteTempYaml(const std::string& prefix, const std::string& text) {
    static int n = 0;
    const auto path =
        std::filesystem::temp_directory_path() /
        (prefix + "_" + std::to_string(::getpid()) + "_" + std::to_string(n++) + ".yaml");
    std::ofstream(path) << text;
    return path.string();
}

}  // namespace coral::testing
