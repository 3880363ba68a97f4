// Prints one hash of everything the elevation map and its window images compute for 20 scans
// of the test street (every cell's height, variance and count, the ray tracing's and the
// fusion's counts, both images' heights). Built twice (tests/clones/CMakeLists.txt): linked
// with coral_elevation, whose hot loops the loader picks for this CPU (CORAL_CPU_CLONES:
// x86-64-v4, v3 or baseline), and from the same sources with the baseline copy only; the test
// compares the two hashes, so that a clone computing other numbers fails it.
#include <cstdint>
#include <cstdio>
#include <random>

#include "common/elevation/ElevationImage.hpp"
#include "common/elevation/ElevationMap.hpp"
#include "tests/unit/SyntheticStreet.hpp"

namespace {

uint64_t Mix(uint64_t h, const void* data, size_t n) {  // FNV-1a
    const auto* c = static_cast<const unsigned char*>(data);
    for (size_t i = 0; i < n; ++i) h = (h ^ c[i]) * 1099511628211ULL;
    return h;
}

}  // namespace

int main() {
    using namespace coral;
    testing::Scene scene = testing::MakeStreet();
    testing::LidarModel lidar;
    lidar.azimuth_steps = 2083;
    std::mt19937 rng(5);
    ElevationMap map(ElevationMapConfig{});
    uint64_t h = 1469598103934665603ULL;
    for (int k = 0; k < 20; ++k) {
        const Eigen::Isometry3d T =
            testing::StreetPose(scene, 1.3 * k, 0.2 * std::sin(0.7 * k), 0.03 * k);
        const testing::Scan scan = testing::ScanScene(scene, T, lidar, rng);
        const Result<ScanReport> r = map.Integrate(scan.cloud, T, (k + 1) * 100'000'000LL);
        if (!r.ok()) {
            std::fprintf(stderr, "%s\n", r.status().ToString().c_str());
            return 1;
        }
        h = Mix(h, &r->cells_cleared, sizeof(r->cells_cleared));
        h = Mix(h, &r->points_fused, sizeof(r->points_fused));
        h = Mix(h, &r->points_replaced, sizeof(r->points_replaced));
        map.ForEachCell([&](double x, double y, const ElevationCell& c) {
            h = Mix(h, &x, sizeof(x));
            h = Mix(h, &y, sizeof(y));
            h = Mix(h, &c.height_m, sizeof(c.height_m));
            h = Mix(h, &c.variance_m2, sizeof(c.variance_m2));
            h = Mix(h, &c.count, sizeof(c.count));
        });
        ElevationImageConfig window;
        window.cell_size_m = 1.0;
        const ElevationImage image = BuildElevationImage(map, T, window);
        const ElevationImage geometry = BuildGeometryImage(map, T, window);
        h = Mix(h, image.height_m.data, image.height_m.total() * sizeof(float));
        h = Mix(h, geometry.height_m.data, geometry.height_m.total() * sizeof(float));
    }
    std::printf("%016llx\n", static_cast<unsigned long long>(h));
    return 0;
}
