// coral sim: render a synthetic town run after run under changing conditions (docs/simulator.md).
#include <tbb/global_control.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>

#include "common/core/ProgressBar.hpp"
#include "tools/coral/Command.hpp"
#include "tools/coral/SimArgs.hpp"
#include "tools/sim/SimDataset.hpp"

namespace {

struct SimCommandArgs {
    coral::tools::SimArgs scene;
    std::string out;
    bool no_images = false;
    bool force = false;
    int threads = 0;
};

int RunSim(const SimCommandArgs& a) {
    auto fail = [](const std::string& m) {
        std::cerr << "coral sim: error: " << m << "\n";
        return 2;
    };
    auto options = coral::tools::ToSimOptions(a.scene);
    if (!options.ok()) return fail(options.status().message());
    coral::sim::SimOptions o = std::move(options).value();
    o.write_images = !a.no_images;
    if (a.threads < 0) return fail("--threads must be >= 0");

    namespace fs = std::filesystem;
    if (fs::exists(fs::path(a.out) / "dataset.json") && !a.force)
        return fail(a.out + " already holds a dataset (use --force to overwrite)");
    if (a.force) {
        // Only what coral sim writes, so that no stale runs or frames survive.
        std::error_code ec;
        for (const char* part : {"dataset.json", "sequences", "poses"})
            fs::remove_all(fs::path(a.out) / part, ec);
        if (ec) return fail(a.out + ": cannot remove the old dataset: " + ec.message());
    }

    std::unique_ptr<tbb::global_control> limit;
    if (a.threads > 0)
        limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                      a.threads);
    const auto t0 = std::chrono::steady_clock::now();
    coral::ProgressBar bar("coral sim",
                           static_cast<long>(o.conditions.size()) * o.trajectory.frames, "frames");
    auto progress = [&bar](const coral::sim::SimProgress& p) { bar.Set(p.frames_done); };
    const coral::Status s = coral::sim::WriteSimDataset(o, a.out, progress);
    bar.Finish(s.ok() ? "" : "failed", !s.ok());
    if (!s.ok()) return fail(s.ToString());
    const double secs =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::cout << "wrote " << o.conditions.size() << " runs x " << o.trajectory.frames
              << " frames to " << a.out << " in " << secs << " s\n";
    return 0;
}

coral::tools::Registration reg{
    "sim", [](CLI::App& app, int& exit_code) {
        auto args = std::make_shared<SimCommandArgs>();
        auto* sub = app.add_subcommand(
            "sim",
            "Render a synthetic town: one run per condition along the same closed route, written "
            "in "
            "the KITTI odometry layout plus dataset.json (see docs/simulator.md)");
        sub->add_option("--out", args->out, "Output directory")->required();
        coral::tools::AddSimOptions(sub, args->scene);
        sub->add_flag("--no-images", args->no_images, "Write LiDAR scans and poses only");
        sub->add_flag("--force", args->force, "Overwrite an existing dataset in --out");
        sub->add_option("--threads", args->threads, "Worker threads (0 = all cores)");
        sub->callback([args, &exit_code] { exit_code = RunSim(*args); });
    }};

}  // namespace
