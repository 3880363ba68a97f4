#include "common/core/Subcommands.hpp"

#include <algorithm>

namespace coral {

std::vector<RegisteredSubcommand>& Subcommands() {
    static std::vector<RegisteredSubcommand> commands;  // built before main() by registrations
    return commands;
}

SubcommandRegistration::SubcommandRegistration(std::string name, SubcommandSetup setup) {
    Subcommands().push_back({std::move(name), std::move(setup)});
}

void SetUpSubcommands(CLI::App& app, int& exit_code) {
    auto& commands = Subcommands();
    std::sort(commands.begin(), commands.end(),
              [](const auto& a, const auto& b) { return a.name < b.name; });
    for (auto& command : commands) command.setup(app, exit_code);
}

}  // namespace coral
