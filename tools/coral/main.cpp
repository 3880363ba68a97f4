// coral: offline tools (info, sim, train, build-map, eval, ...). Each subcommand lives in its
// own Cmd*.cpp and registers itself.
#include <algorithm>
#include <exception>
#include <iostream>

#include "common/core/Blas.hpp"
#include "common/core/Version.hpp"
#include "tools/coral/Command.hpp"

int main(int argc, char** argv) {
    CLI::App app{"coral: offline tools for CORAL place recognition"};
    app.set_version_flag("--version", std::string("coral ") + CORAL_VERSION);
    app.require_subcommand(0, 1);
    int exit_code = 0;
    coral::SetUpSubcommands(app, exit_code);
    coral::WarnIfNotOpenBlas();  // silent on OpenBLAS; libtorch is far slower on anything else
    try {
        app.parse(argc, argv);  // runs the chosen subcommand's callback
    } catch (const CLI::ParseError& e) {
        return app.exit(e);
    } catch (const std::exception& e) {
        std::cerr << "coral: error: " << e.what() << "\n";
        return 1;
    }
    if (app.get_subcommands().empty()) {
        std::cout << app.help();
        return 0;
    }
    return exit_code;
}
