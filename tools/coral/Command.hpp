#pragma once
// Subcommands of `coral` register themselves from their own file (CmdSim.cpp, CmdTrain.cpp, ...),
// so adding one touches no other file:
//   static coral::tools::Registration reg{"sim", [](CLI::App& app) { ... return sub; }};
// The set-up function adds the subcommand and its options; its callback sets the exit code.
#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

namespace coral::tools {

using SetupFn = std::function<void(CLI::App& app, int& exit_code)>;

struct Registration {
    Registration(std::string name, SetupFn setup);
};

struct RegisteredCommand {
    std::string name;
    SetupFn setup;
};
std::vector<RegisteredCommand>& Commands();

}  // namespace coral::tools
