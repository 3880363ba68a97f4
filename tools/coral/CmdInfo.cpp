// coral info: what this build runs on (version, BLAS, libtorch, threads).
#include <torch/torch.h>

#include <iostream>
#include <thread>

#include "common/core/Blas.hpp"
#include "common/core/Version.hpp"
#include "tools/coral/Command.hpp"

namespace {

coral::tools::Registration reg{
    "info", [](CLI::App& app, int& exit_code) {
        auto* sub =
            app.add_subcommand("info", "Print version, BLAS library, libtorch and thread count");
        sub->callback([&exit_code] {
            const bool openblas = coral::WarnIfNotOpenBlas();
            std::cout << "coral " << CORAL_VERSION << "\n"
                      << "blas: " << coral::LoadedBlasLibrary() << (openblas ? " (OpenBLAS)" : "")
                      << "\n"
                      << "libtorch: " << TORCH_VERSION << ", intra-op threads "
                      << at::get_num_threads() << "\n"
                      << "hardware threads: " << std::thread::hardware_concurrency() << "\n";
            exit_code = openblas ? 0 : 3;
        });
    }};

}  // namespace
