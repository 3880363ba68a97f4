// bench_elevation: time to fuse one scan into the elevation map (with and without ray tracing)
// and to build the elevation image plus projection grid, on one core.
//   bench_elevation                       synthetic HDL-64-like street scan (~120,000 points)
//   bench_elevation A.bin [B.bin]         real KITTI .bin scans (B fused after A, 0.9 m on)
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <string>
#include <vector>

#include "common/elevation/ElevationImage.hpp"
#include "common/elevation/ElevationMap.hpp"
#include "common/elevation/Projection.hpp"
#include "common/net/SgemmRate.hpp"
#include "tests/unit/SyntheticStreet.hpp"

namespace {

using Clock = std::chrono::steady_clock;

// CPU time of this thread [ms]: unlike wall time it does not count time the scheduler gave to
// other processes on this shared machine.
double ThreadCpuMs() {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

bool ReadKittiBin(const std::string& path, coral::LidarCloud& cloud) {
    std::ifstream in(path, std::ios::binary);
    if (!in) return false;
    in.seekg(0, std::ios::end);
    const size_t bytes = static_cast<size_t>(in.tellg());
    in.seekg(0);
    cloud.resize(bytes / sizeof(coral::LidarPoint));
    in.read(reinterpret_cast<char*>(cloud.data()), cloud.size() * sizeof(coral::LidarPoint));
    return static_cast<bool>(in);
}

struct Stats {
    double median_ms, min_ms, p90_ms;
};

Stats Summarise(std::vector<double> ms) {
    std::sort(ms.begin(), ms.end());
    return {ms[ms.size() / 2], ms.front(), ms[ms.size() * 9 / 10]};
}

struct Timing {
    Stats cpu, wall;
};

void Print(const char* what, const Timing& t) {
    std::printf("%-34s cpu median %.3f ms (p90 %.3f) | wall min %.3f ms, median %.3f\n", what,
                t.cpu.median_ms, t.cpu.p90_ms, t.wall.min_ms, t.wall.median_ms);
}

// Fuses `first` then times fusing `second` (a fresh map each repetition, so every timed call
// sees the same state).
Timing TimeIntegrate(const coral::ElevationMapConfig& cfg, const coral::LidarCloud& first,
                     const Eigen::Isometry3d& T_first, const coral::LidarCloud& second,
                     const Eigen::Isometry3d& T_second, int reps, coral::ScanReport* report) {
    std::vector<double> cpu, wall;
    coral::ElevationMap map(cfg);
    for (int i = 0; i < reps; ++i) {
        map.Reset();
        (void)map.Integrate(first, T_first, 1000);
        const double c0 = ThreadCpuMs();
        const auto t0 = Clock::now();
        auto r = map.Integrate(second, T_second, 2000);
        wall.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
        cpu.push_back(ThreadCpuMs() - c0);
        if (report && r.ok()) *report = *r;
    }
    return {Summarise(cpu), Summarise(wall)};
}

}  // namespace

int main(int argc, char** argv) {
    // The machine's reference rate, so that the figures below are also ratios (bench/README.md).
    std::printf("%s\n", coral::net::SgemmLine(coral::net::MeasureSgemm(1)).c_str());
    coral::LidarCloud a, b;
    Eigen::Isometry3d T_a = Eigen::Isometry3d::Identity(), T_b = Eigen::Isometry3d::Identity();
    std::string source;
    // --column-major: the synthetic scan's points in azimuth-major order (every beam of one
    // azimuth, then the next), as coral sim writes them and as many drivers do; the default is
    // ring-major (each beam's whole turn in turn), as KITTI's files hold them.
    bool column_major = false;
    if (argc >= 2 && std::string(argv[1]) == "--column-major") {
        column_major = true;
        --argc;
        ++argv;
    }
    if (argc >= 2) {
        if (!ReadKittiBin(argv[1], a) || (argc >= 3 && !ReadKittiBin(argv[2], b))) {
            std::fprintf(stderr, "bench_elevation: cannot read %s\n", argv[argc >= 3 ? 2 : 1]);
            return 1;
        }
        if (argc < 3) b = a;
        T_b.translation().x() = 0.9;  // KITTI 00 frames 0 -> 1 are ~0.9 m apart
        source = argv[1];
    } else {
        coral::testing::Scene scene = coral::testing::MakeStreet();
        scene.boxes.push_back({{12, 2.0, -3}, {16.2, 3.8, 1.5}, 100});
        scene.boxes.push_back({{25, -3.2, -3}, {29.2, -1.4, 1.5}, 101});
        coral::testing::LidarModel lidar;
        lidar.azimuth_steps = 2083;
        std::mt19937 rng(1);
        T_a = coral::testing::StreetPose(scene, 0.0, 0.0);
        T_b = coral::testing::StreetPose(scene, 0.9, 0.0);
        a = coral::testing::ScanScene(scene, T_a, lidar, rng).cloud;
        b = coral::testing::ScanScene(scene, T_b, lidar, rng).cloud;
        source = "synthetic street (64 beams x 2083 azimuths)";
        if (column_major) {
            auto by_azimuth = [](coral::LidarCloud& cloud) {
                auto step = [](const coral::LidarPoint& p) {
                    return std::lround((std::atan2(p.y, p.x) + M_PI) / (2 * M_PI) * 2083);
                };
                std::stable_sort(cloud.begin(), cloud.end(),
                                 [&](const auto& l, const auto& r) { return step(l) < step(r); });
            };
            by_azimuth(a);
            by_azimuth(b);
            source += ", azimuth-major";
        }
    }
    std::printf("scan: %s, %zu points\n", source.c_str(), b.size());

    const int reps = 50;
    coral::ElevationMapConfig with_rays;
    coral::ElevationMapConfig no_rays;
    no_rays.ray_tracing = false;
    coral::ScanReport report;
    const Timing full = TimeIntegrate(with_rays, a, T_a, b, T_b, reps, &report);
    const Timing fuse = TimeIntegrate(no_rays, a, T_a, b, T_b, reps, nullptr);
    Print("integrate (fusion + ray tracing):", full);
    Print("integrate (fusion only):", fuse);
    std::printf("ray tracing share:                 cpu median %.3f ms\n",
                full.cpu.median_ms - fuse.cpu.median_ms);
    std::printf("  report: %d used, %d fused, %d replaced, %d ignored, %d cells cleared\n",
                report.points_used, report.points_fused, report.points_replaced,
                report.points_ignored, report.cells_cleared);

    // Image + projection on the resulting map, KITTI-like camera (1241 x 376, P2 of seq 00).
    coral::ElevationMap map(with_rays);
    (void)map.Integrate(a, T_a, 1000);
    (void)map.Integrate(b, T_b, 2000);
    coral::CameraIntrinsics K;
    K.width = 1241;
    K.height = 376;
    K.K << 718.856, 0, 607.1928, 0, 718.856, 185.2157, 0, 0, 1;
    Eigen::Isometry3d T_lidar_camera = Eigen::Isometry3d::Identity();
    T_lidar_camera.linear() << 0, 0, 1, -1, 0, 0, 0, -1, 0;  // camera z forward, x right, y down
    T_lidar_camera.translation() << 0.27, 0.0, -0.08;
    const coral::ElevationImageConfig image_cfg;
    std::vector<double> img_cpu, both_cpu, both_wall;
    int valid = 0, projected = 0;
    for (int i = 0; i < 300; ++i) {
        const double c0 = ThreadCpuMs();
        const auto t0 = Clock::now();
        const coral::ElevationImage img = coral::BuildElevationImage(map, T_b, image_cfg);
        const double c1 = ThreadCpuMs();
        const coral::ProjectionGrid grid = coral::ComputeProjection(img, K, T_lidar_camera);
        both_wall.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
        both_cpu.push_back(ThreadCpuMs() - c0);
        img_cpu.push_back(c1 - c0);
        valid = cv::countNonZero(img.valid);
        projected = grid.NumValid();
    }
    std::printf("elevation image 80x80: %d valid cells, projection: %d cells in the image\n", valid,
                projected);
    Print("elevation image:", {Summarise(img_cpu), Summarise(img_cpu)});
    Print("image + projection grid:", {Summarise(both_cpu), Summarise(both_wall)});

    // What a query's elevation stage builds (ObservationBuilder::Build): the network's image
    // and the geometry image verification registers, here and in the shipped model's window
    // (80 x 80 cells of 1 m).
    coral::ElevationImageConfig model_cfg;
    model_cfg.cell_size_m = 1.0;
    for (const auto& [name, cfg] :
         {std::pair{"0.5 m", image_cfg}, std::pair{"1 m (shipped model)", model_cfg}}) {
        std::vector<double> image_ms, geometry_ms;
        for (int i = 0; i < 300; ++i) {
            const double c0 = ThreadCpuMs();
            const coral::ElevationImage img = coral::BuildElevationImage(map, T_b, cfg);
            const double c1 = ThreadCpuMs();
            const coral::ElevationImage geo = coral::BuildGeometryImage(map, T_b, cfg);
            geometry_ms.push_back(ThreadCpuMs() - c1);
            image_ms.push_back(c1 - c0);
        }
        std::printf("80x80 window of %s cells:\n", name);
        Print("  elevation image:", {Summarise(image_ms), Summarise(image_ms)});
        Print("  geometry image:", {Summarise(geometry_ms), Summarise(geometry_ms)});
    }
    return 0;
}
