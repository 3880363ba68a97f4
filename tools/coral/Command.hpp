#pragma once
// Subcommands of `coral` register themselves from their own file (CmdSim.cpp, CmdTrain.cpp, ...)
// through the shared registry in common/core/Subcommands.hpp:
//   static coral::tools::Registration reg{"sim", [](CLI::App& app, int& exit_code) { ... }};
#include <CLI/CLI.hpp>

#include "common/core/Subcommands.hpp"

namespace coral::tools {

using Registration = coral::SubcommandRegistration;

}  // namespace coral::tools
