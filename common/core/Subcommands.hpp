#pragma once
// Subcommands of a CLI11 program (coral, coral-client) register themselves from their own file,
// so adding one touches no other file:
//   static coral::SubcommandRegistration reg{"sim", [](CLI::App& app, int& exit_code) { ... }};
// The set-up function adds the subcommand and its options; its callback sets the exit code.
// Each program's main() walks Subcommands() (one list per executable).
#include <functional>
#include <string>
#include <vector>

namespace CLI {
class App;
}

namespace coral {

using SubcommandSetup = std::function<void(CLI::App& app, int& exit_code)>;

struct RegisteredSubcommand {
    std::string name;
    SubcommandSetup setup;
};

struct SubcommandRegistration {
    SubcommandRegistration(std::string name, SubcommandSetup setup);
};

std::vector<RegisteredSubcommand>& Subcommands();

// Adds every registered subcommand to `app`, in name order (what --help lists).
void SetUpSubcommands(CLI::App& app, int& exit_code);

}  // namespace coral
