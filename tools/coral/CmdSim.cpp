// coral sim: render a synthetic town run after run under changing conditions (docs/simulator.md).
#include <tbb/global_control.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>

#include "common/core/ProgressBar.hpp"
#include "tools/coral/Command.hpp"
#include "tools/sim/SimDataset.hpp"

namespace {

struct SimArgs {
    std::string out;
    uint64_t seed = 1;
    std::string conditions = "overcast,night,snow";
    int frames = 0;     // 0 = preset default (300, or 6 with --small)
    std::string lidar;  // empty = preset default (hdl64, or vlp16 with --small)
    int azimuth_steps = 0;
    std::string camera;  // empty = preset default (640x480, or 160x120 with --small)
    double hfov_deg = 80.0;
    bool reverse = false;
    double traffic = 1.0;
    double spacing_m = 2.0;
    double odom_drift = 0.01;
    double route_length_m = 0.0;
    std::string route = "loop";
    bool no_images = false;
    bool force = false;
    int threads = 0;
    bool small = false;
};

int RunSim(const SimArgs& a) {
    using coral::sim::SimOptions;
    SimOptions o = a.small ? coral::sim::SmallTestOptions() : coral::sim::DefaultSimOptions();
    o.world.seed = a.seed;
    auto fail = [](const std::string& m) {
        std::cerr << "coral sim: error: " << m << "\n";
        return 2;
    };
    o.conditions.clear();
    std::stringstream ss(a.conditions);
    for (std::string item; std::getline(ss, item, ',');) {
        if (item.empty()) continue;
        auto c = coral::sim::ParseCondition(item);
        if (!c.ok()) return fail(c.status().message());
        o.conditions.push_back(*c);
    }
    if (!a.lidar.empty()) {
        auto lidar = coral::sim::LidarPreset(a.lidar);
        if (!lidar.ok()) return fail(lidar.status().message());
        o.rig.lidar = *lidar;
    }
    if (a.azimuth_steps > 0) o.rig.lidar.azimuth_steps = a.azimuth_steps;
    if (!a.camera.empty()) {
        auto cam = coral::sim::ParseCameraSize(a.camera);
        if (!cam.ok()) return fail(cam.status().message());
        o.rig.camera.width = cam->width;
        o.rig.camera.height = cam->height;
    }
    if (!(a.hfov_deg > 10.0 && a.hfov_deg < 150.0))
        return fail("--camera-hfov must be in 10..150 deg");
    o.rig.camera.hfov_deg = a.hfov_deg;
    if (a.frames > 0) o.trajectory.frames = a.frames;
    o.trajectory.frame_spacing_m = a.spacing_m;
    o.trajectory.odom_drift = a.odom_drift;
    o.traffic.density = a.traffic;
    o.reverse = a.reverse;
    if (a.route == "tour")
        o.trajectory.route_mode = coral::sim::RouteMode::kTour;
    else if (a.route != "loop")
        return fail("--route must be loop or tour, not '" + a.route + "'");
    if (a.route_length_m < 0.0) return fail("--route-length must be >= 0 (0 = automatic)");
    if (a.route_length_m > 0.0)
        o.world.route_length_m = a.route_length_m;
    else if (!a.small)
        o.world.route_length_m = 0.0;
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
        auto args = std::make_shared<SimArgs>();
        auto* sub = app.add_subcommand(
            "sim",
            "Render a synthetic town: one run per condition along the same closed route, written "
            "in "
            "the KITTI odometry layout plus dataset.json (see docs/simulator.md)");
        sub->add_option("--out", args->out, "Output directory")->required();
        sub->add_option("--seed", args->seed, "World seed (same seed = same town and route)")
            ->capture_default_str();
        sub->add_option("--conditions", args->conditions,
                        "Comma-separated runs: sun, overcast, dawn, night, snow, optionally with a "
                        "season (overcast-winter, sun-autumn)")
            ->capture_default_str();
        sub->add_option("--frames", args->frames, "Frames per run [default: 300]")
            ->check(CLI::Range(1, 100000));
        sub->add_option("--lidar", args->lidar,
                        "LiDAR model: hdl64, vlp32 or vlp16 [default: hdl64]");
        sub->add_option("--azimuth-steps", args->azimuth_steps,
                        "LiDAR firings per revolution (0 = model default)")
            ->check(CLI::Range(0, 10000));
        sub->add_option("--camera", args->camera,
                        "Camera image size WIDTHxHEIGHT [default: 640x480]");
        sub->add_option("--camera-hfov", args->hfov_deg, "Camera horizontal field of view [deg]")
            ->capture_default_str();
        sub->add_flag("--reverse", args->reverse, "Every second run drives the route backwards");
        sub->add_option("--route", args->route,
                        "loop: laps of a closed loop round a group of blocks; tour: one long "
                        "drive through the town's inner streets that passes them several times "
                        "in both directions (like KITTI 08) [default: loop]");
        sub->add_option("--traffic", args->traffic, "Traffic density (0 = none, 1 = normal)")
            ->capture_default_str();
        sub->add_option("--spacing", args->spacing_m, "Mean distance between frames [m]")
            ->capture_default_str();
        sub->add_option("--odom-drift", args->odom_drift,
                        "Odometry drift level (0 = exact; 0.01: end-point error about 0.1-0.6 % of "
                        "the distance travelled)")
            ->capture_default_str();
        sub->add_option("--route-length", args->route_length_m,
                        "Longest loop [m] (0 = 0.8 x frames x spacing, so runs close the loop and "
                        "revisit their start; with --route tour 0.12 x, which sizes the town "
                        "the tour drives through)");
        sub->add_flag("--no-images", args->no_images, "Write LiDAR scans and poses only");
        sub->add_flag(
            "--small", args->small,
            "Tiny test preset (vlp16 with 360 steps, 160x120, 6 frames, 250 m route); explicit "
            "options still apply");
        sub->add_flag("--force", args->force, "Overwrite an existing dataset in --out");
        sub->add_option("--threads", args->threads, "Worker threads (0 = all cores)");
        sub->callback([args, &exit_code] { exit_code = RunSim(*args); });
    }};

}  // namespace
