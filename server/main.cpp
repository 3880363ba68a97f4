// coral-server: the place-recognition service.
#include <CLI/CLI.hpp>
#include <iostream>

#include "common/core/Blas.hpp"
#include "common/core/Version.hpp"

int main(int argc, char** argv) {
    CLI::App app{"coral-server: CORAL-VLAD place recognition over DDS"};
    app.set_version_flag("--version", std::string("coral-server ") + CORAL_VERSION);
    CLI11_PARSE(app, argc, argv);
    coral::WarnIfNotOpenBlas();
    std::cerr << "coral-server: serving is not available in this build yet\n";
    return 2;
}
