// coral-client: scripts queries, map operations and latency tests against coral-server.
#include <CLI/CLI.hpp>
#include <iostream>

#include "common/core/Version.hpp"

int main(int argc, char** argv) {
    CLI::App app{"coral-client: talk to a running coral-server over DDS"};
    app.set_version_flag("--version", std::string("coral-client ") + CORAL_VERSION);
    CLI11_PARSE(app, argc, argv);
    if (argc == 1) std::cout << app.help();
    return 0;
}
