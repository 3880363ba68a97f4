// Scan Context: a yaw-rotated copy of a scan is found as its match among other scans.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "common/eval/ScanContext.hpp"

using namespace coral;

namespace {

// A synthetic 360-degree scan of a random scene: flat ground plus boxes (buildings, cars),
// sampled like a spinning LiDAR (rays every 0.5 deg azimuth, 16 elevation angles).
LidarCloud MakeScan(unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0, 1);
    struct Box {
        double cx, cy, half, height;
    };
    std::vector<Box> boxes;
    for (int i = 0; i < 25; ++i) {
        const double r = 6 + 60 * u(rng), a = 2 * M_PI * u(rng);
        boxes.push_back({r * std::cos(a), r * std::sin(a), 1 + 4 * u(rng), 1 + 12 * u(rng)});
    }
    LidarCloud cloud;
    const double sensor_z = 1.8;
    for (int az = 0; az < 720; ++az) {
        const double a = az * M_PI / 360.0;
        const double dx = std::cos(a), dy = std::sin(a);
        for (int el = 0; el < 16; ++el) {
            const double e = (-15.0 + 2.0 * el) * M_PI / 180.0;
            const double dz = std::tan(e);
            // March the ray; first hit of a box or the ground.
            for (double t = 1.0; t < 90.0; t += 0.25) {
                const double x = t * dx, y = t * dy, z = sensor_z + t * dz;
                bool hit = z <= 0;
                for (const Box& b : boxes)
                    if (!hit && std::abs(x - b.cx) < b.half && std::abs(y - b.cy) < b.half &&
                        z < b.height)
                        hit = true;
                if (hit) {
                    cloud.push_back({float(x), float(y), float(std::max(0.0, z) - sensor_z), 0.5f});
                    break;
                }
            }
        }
    }
    return cloud;
}

LidarCloud RotateYaw(const LidarCloud& in, double yaw) {
    LidarCloud out = in;
    const double c = std::cos(yaw), s = std::sin(yaw);
    for (auto& p : out) {
        const double x = c * p.x - s * p.y, y = s * p.x + c * p.y;
        p.x = float(x);
        p.y = float(y);
    }
    return out;
}

TEST(ScanContext, GridShapeAndRingKey) {
    const ScanContextConfig config;
    const LidarCloud cloud = {{10, 0, 0, 0}, {10.5, 0.1f, 1.0f, 0}, {-50, 0, 3, 0}, {100, 0, 5, 0}};
    const ScanContext sc = MakeScanContext(cloud, config);
    ASSERT_EQ(sc.grid.rows(), 20);
    ASSERT_EQ(sc.grid.cols(), 60);
    EXPECT_FLOAT_EQ(sc.grid(2, 0), 3.0f);    // ring 10 m / 4 m = 2, sector 0, max height 1 + 2
    EXPECT_FLOAT_EQ(sc.grid(12, 30), 5.0f);  // 50 m behind: ring 12, sector 30
    EXPECT_FLOAT_EQ(sc.grid.sum(), 8.0f);    // the point at 100 m is beyond 80 m
    EXPECT_FLOAT_EQ(sc.ring_key[2], 3.0f / 60);
}

TEST(ScanContext, SectorShiftedCopyHasZeroDistance) {
    const ScanContextConfig config;
    const ScanContext a = MakeScanContext(MakeScan(1), config);
    // Rotating by exactly 10 sectors (60 deg, plus half a sector to avoid bin edges).
    const ScanContext b =
        MakeScanContext(RotateYaw(MakeScan(1), (10 + 0.0) * 2 * M_PI / 60 + 1e-4), config);
    int shift = -1;
    EXPECT_LT(ScanContextDistance(b, a, &shift), 0.05);
    EXPECT_EQ(shift, 50);  // column i of b matches column i + 50 (= i - 10) of a
    EXPECT_GT(ScanContextDistance(a, MakeScanContext(MakeScan(2), config)), 0.1);
}

class RotatedQuery : public ::testing::TestWithParam<double> {};

TEST_P(RotatedQuery, FindsTheRotatedScan) {
    const ScanContextConfig config;
    std::vector<ScanContext> db;
    for (unsigned s = 0; s < 30; ++s) db.push_back(MakeScanContext(MakeScan(100 + s), config));
    ScanContextDatabase database(config);
    database.Build(db);
    EXPECT_EQ(database.size(), 30u);
    for (int target : {3, 17, 29}) {
        const double yaw = GetParam() * M_PI / 180.0;
        const ScanContext q = MakeScanContext(RotateYaw(MakeScan(100 + target), yaw), config);
        const auto m = database.Query(q, 5);
        ASSERT_EQ(m.size(), 5u);
        EXPECT_EQ(m[0].place, target) << "yaw " << GetParam();
        EXPECT_LE(m[0].distance, m[1].distance);
    }
}

INSTANTIATE_TEST_SUITE_P(Yaw, RotatedQuery, ::testing::Values(0.0, 37.0, 90.0, 180.0, 283.0));

}  // namespace
