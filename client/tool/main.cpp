// coral-client: scripts queries, map operations and latency tests against coral-server.
#include <algorithm>
#include <exception>
#include <iostream>

#include "client/tool/ToolCommand.hpp"
#include "common/core/Version.hpp"

int main(int argc, char** argv) {
    CLI::App app{"coral-client: talk to a running coral-server over DDS"};
    app.set_version_flag("--version", std::string("coral-client ") + CORAL_VERSION);
    app.require_subcommand(0, 1);
    int exit_code = 0;
    coral::SetUpSubcommands(app, exit_code);
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e);
    } catch (const std::exception& e) {
        std::cerr << "coral-client: error: " << e.what() << "\n";
        return 1;
    }
    if (app.get_subcommands().empty()) {
        std::cout << app.help();
        return 0;
    }
    return exit_code;
}
