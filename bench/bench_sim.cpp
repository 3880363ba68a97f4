// Simulator throughput: world build, LiDAR scan, camera image per condition, PNG encoding and a
// whole frame, single- and multi-threaded. Prints figures (no assertions).
//   bench_sim [--lidar hdl64] [--camera 640x480] [--frames 10]
#include <tbb/global_control.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <thread>

#include "common/net/SgemmRate.hpp"
#include "tools/sim/CameraSim.hpp"
#include "tools/sim/LidarSim.hpp"
#include "tools/sim/SimDataset.hpp"
#include "tools/sim/Traffic.hpp"
#include "tools/sim/Trajectory.hpp"
#include "tools/sim/World.hpp"

using namespace coral::sim;
using Clock = std::chrono::steady_clock;

static double Ms(Clock::time_point a) {
    return std::chrono::duration<double, std::milli>(Clock::now() - a).count();
}

int main(int argc, char** argv) {
    // The machine's reference rate, so that the figures below are also ratios (bench/README.md).
    std::printf("%s\n", coral::net::SgemmLine(coral::net::MeasureSgemm(1)).c_str());
    std::string lidar = "hdl64", camera = "640x480";
    int frames = 10;
    for (int i = 1; i + 1 < argc; i += 2) {
        if (!std::strcmp(argv[i], "--lidar")) lidar = argv[i + 1];
        if (!std::strcmp(argv[i], "--camera")) camera = argv[i + 1];
        if (!std::strcmp(argv[i], "--frames")) frames = std::atoi(argv[i + 1]);
    }
    SimOptions o = DefaultSimOptions();
    o.rig.lidar = LidarPreset(lidar).value();
    const CameraModel cam = ParseCameraSize(camera).value();
    o.rig.camera.width = cam.width;
    o.rig.camera.height = cam.height;
    o.world.route_length_m = 600.0;
    auto t = Clock::now();
    const auto world = World::Build(o.world);
    std::printf("world build (600 m route): %.0f ms, %zu objects\n", Ms(t),
                world->town().objects.size());
    TrajectoryOptions to;
    to.frames = frames;
    const RunTrajectory run = PlanRun(world->town(), to, 0, false);
    const Traffic traffic(world->town(), o.traffic, 0);
    const auto K = o.rig.camera.Intrinsics();
    const unsigned hw = std::thread::hardware_concurrency();
    for (int threads : {1, static_cast<int>(hw)}) {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
        double dyn_ms = 0, lidar_ms = 0, png_ms = 0;
        size_t points = 0;
        for (int i = 0; i < frames; ++i) {
            t = Clock::now();
            const DynamicScene dyn(
                *world, traffic.At(run.times_s[i], run.T_world_lidar[i].translation().head<2>()));
            dyn_ms += Ms(t);
            t = Clock::now();
            LidarNoise ln;
            ln.seed = i;
            points +=
                RenderLidar(*world, Season::kSummer, &dyn, run.T_world_lidar[i], o.rig.lidar, ln)
                    .points.size();
            lidar_ms += Ms(t);
        }
        std::printf("[%d thread(s)] dynamic scene %.2f ms, %s scan %.1f ms (%zu points)\n", threads,
                    dyn_ms / frames, lidar.c_str(), lidar_ms / frames, points / frames);
        for (const char* c : {"overcast", "sun", "dawn", "night", "snow"}) {
            const RunCondition rc = ParseCondition(c).value();
            double ms = 0;
            std::vector<uchar> buf;
            for (int i = 0; i < frames; ++i) {
                const DynamicScene dyn(
                    *world,
                    traffic.At(run.times_s[i], run.T_world_lidar[i].translation().head<2>()));
                t = Clock::now();
                CameraNoise cn;
                cn.seed = i;
                const CameraImage img = RenderCamera(
                    *world, rc, &dyn, run.T_world_lidar[i] * o.rig.T_lidar_camera(), K, cn);
                ms += Ms(t);
                t = Clock::now();
                cv::imencode(".png", img.bgr, buf,
                             {cv::IMWRITE_PNG_COMPRESSION, o.png_compression});
                png_ms += Ms(t);
            }
            std::printf("[%d thread(s)] camera %s %dx%d: %.1f ms, png %zu kB\n", threads, c,
                        K.width, K.height, ms / frames, buf.size() / 1024);
        }
        std::printf("[%d thread(s)] png encode %.1f ms\n", threads, png_ms / (5 * frames));
    }
    return 0;
}
