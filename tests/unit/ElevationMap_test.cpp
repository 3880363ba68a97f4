// ElevationMap: Eq. 2 fusion against hand-computed values, the gate rules, the sensor and pose
// variance model, motion update, scrolling, input checks, and ground truth on a synthetic street
// (static heights, a car driving through is cleared, a parked car stays).
#include "common/elevation/ElevationMap.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "common/elevation/SensorModel.hpp"
#include "tests/unit/SyntheticStreet.hpp"

namespace coral {
namespace {

constexpr TimestampNs kSecond = 1000000000LL;

LidarCloud Points(std::initializer_list<Eigen::Vector3f> ps) {
    LidarCloud c;
    for (const auto& p : ps) c.push_back({p.x(), p.y(), p.z(), 0.f});
    return c;
}

ElevationMapConfig ExactConfig() {
    ElevationMapConfig c;
    c.min_variance_m2 = 1e-9;  // no floor: compare with the bare Eq. 2 values
    c.ray_tracing = false;
    c.motion_variance_per_m = 0.0;
    return c;
}

TEST(ElevationMapFusion, MatchesHandComputedEq2) {
    ElevationMap map(ExactConfig());
    const Eigen::Isometry3d I = Eigen::Isometry3d::Identity();
    // Two returns in cell (20, 0) at ~10 m; variances from the GEM model by hand:
    // var = lat + (nor - lat) cos^2, lat = (0.0015 + 0.0006 d)^2, nor = 0.018^2, cos = z / d.
    const double vA = 6.105669418676949e-05, vB = 6.182349166602595e-05;
    ASSERT_TRUE(map.Integrate(Points({{10.2f, 0.2f, -1.0f}}), I, 1 * kSecond).ok());
    const ElevationCell* c = map.CellAt(10.2, 0.2);
    ASSERT_NE(c, nullptr);
    EXPECT_NEAR(c->height_m, -1.0, 1e-6);
    EXPECT_NEAR(c->variance_m2, vA, 1e-9);
    EXPECT_EQ(c->count, 1u);

    // Inside the gate (|dh| / sqrt(vA + vB) = 1.8 < 2.5): Eq. 2.
    ASSERT_TRUE(map.Integrate(Points({{10.3f, 0.3f, -0.98f}}), I, 2 * kSecond).ok());
    c = map.CellAt(10.2, 0.2);
    EXPECT_NEAR(c->height_m, -0.9900624020442299, 1e-6);
    EXPECT_NEAR(c->variance_m2, 3.071885021994346e-05, 1e-9);
    EXPECT_NEAR(c->variance_m2, vA * vB / (vA + vB), 1e-9);
    EXPECT_EQ(c->count, 2u);
    EXPECT_EQ(c->stamp, 2 * kSecond);

    // Beyond the gate (4.1 sigma) and higher: the higher surface replaces the cell.
    auto r = map.Integrate(Points({{10.4f, 0.1f, -0.95f}}), I, 3 * kSecond);
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(r->points_replaced, 1);
    c = map.CellAt(10.2, 0.2);
    EXPECT_NEAR(c->height_m, -0.95, 1e-6);
    EXPECT_NEAR(c->variance_m2, 6.249671352905601e-05, 1e-9);
    EXPECT_EQ(c->count, 1u);

    // Beyond the gate and lower, cell fresh: ignored.
    r = map.Integrate(Points({{10.4f, 0.1f, -1.5f}}), I, 4 * kSecond);
    EXPECT_EQ(r->points_ignored, 1);
    EXPECT_NEAR(map.CellAt(10.2, 0.2)->height_m, -0.95, 1e-6);

    // Lower again once the cell is older than stale_time_s (5 s): reset to the measurement.
    r = map.Integrate(Points({{10.4f, 0.1f, -1.5f}}), I, 10 * kSecond);
    EXPECT_EQ(r->points_replaced, 1);
    EXPECT_NEAR(map.CellAt(10.2, 0.2)->height_m, -1.5, 1e-6);
}

TEST(ElevationMapFusion, VarianceFloor) {
    ElevationMapConfig cfg = ExactConfig();
    cfg.min_variance_m2 = 1e-4;
    ElevationMap map(cfg);
    ASSERT_TRUE(
        map.Integrate(Points({{10.2f, 0.2f, -1.0f}}), Eigen::Isometry3d::Identity(), 1).ok());
    EXPECT_NEAR(map.CellAt(10.2, 0.2)->variance_m2, 1e-4, 1e-9);
}

TEST(ElevationMapFusion, SensorModelHandValues) {
    const LaserNoiseModel noise;  // GEM Velodyne constants
    const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
    // Horizontal beam at 10 m: lateral only, (0.0015 + 0.006)^2.
    HeightVarianceModel model(noise, I, std::nullopt);
    const Eigen::Vector3f p(10.f, 0.f, 0.f);
    EXPECT_NEAR(model(p, p), 5.625e-5, 1e-10);
    // Vertical beam: normal variance min_radius^2.
    const Eigen::Vector3f down(0.f, 0.f, -2.f);
    EXPECT_NEAR(model(down, down), 0.018 * 0.018, 1e-10);
    // Pose covariance: z variance adds directly, roll/pitch through the lever arm:
    // J = [0 0 1 q_y -q_x 0] -> + s_zz + q_y^2 s_roll + q_x^2 s_pitch.
    PoseCovariance S = PoseCovariance::Zero();
    S(2, 2) = 0.01;
    S(3, 3) = 1e-4;
    S(4, 4) = 4e-4;
    HeightVarianceModel with_pose(noise, I, S);
    const Eigen::Vector3f q(10.f, 3.f, 0.f);
    const double base = model(q, q);
    EXPECT_NEAR(with_pose(q, q), base + 0.01 + 9.0 * 1e-4 + 100.0 * 4e-4, 1e-7);
    // Pitched sensor: beam direction tilts towards world z, so the normal variance enters.
    const Eigen::Matrix3d pitched =
        Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY()).toRotationMatrix();
    HeightVarianceModel tilted(noise, pitched, std::nullopt);
    const double lat = 5.625e-5, nor = 0.018 * 0.018, s = std::sin(0.3);
    EXPECT_NEAR(tilted(p, (pitched.cast<float>() * p)), lat + (nor - lat) * s * s, 1e-9);
}

TEST(ElevationMapFusion, PoseCovarianceWidensTheCell) {
    ElevationMap map(ExactConfig());
    PoseCovariance S = PoseCovariance::Zero();
    S(2, 2) = 0.04;
    ASSERT_TRUE(
        map.Integrate(Points({{10.2f, 0.2f, -1.0f}}), Eigen::Isometry3d::Identity(), 1, S).ok());
    EXPECT_NEAR(map.CellAt(10.2, 0.2)->variance_m2, 6.105669418676949e-05 + 0.04, 1e-7);
}

TEST(ElevationMapMotion, VarianceGrowsWithDistanceAndCellsAreForgotten) {
    ElevationMapConfig cfg = ExactConfig();
    cfg.motion_variance_per_m = 1e-3;
    cfg.max_variance_m2 = 0.004;
    ElevationMap map(cfg);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    ASSERT_TRUE(map.Integrate(Points({{10.2f, 0.2f, -1.0f}}), T, 1).ok());
    const double v0 = map.CellAt(10.2, 0.2)->variance_m2;
    T.translation().x() = 2.0;
    ASSERT_TRUE(map.Integrate({}, T, 2).ok());
    EXPECT_NEAR(map.CellAt(10.2, 0.2)->variance_m2, v0 + 2.0e-3, 1e-8);
    T.translation().x() = 4.0;
    auto r = map.Integrate({}, T, 3);
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(r->cells_forgotten, 1);
    EXPECT_EQ(map.CellAt(10.2, 0.2), nullptr);
}

TEST(ElevationMapScrolling, CellsKeepTheirWorldPositionAsTheMapMoves) {
    ElevationMapConfig cfg = ExactConfig();
    cfg.size_cells = 64;  // 32 m
    ElevationMap map(cfg);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    // A row of returns 3..12 m ahead, heights tagged by x.
    LidarCloud c;
    for (int i = 0; i < 10; ++i) c.push_back({3.25f + i, 0.25f, -1.f + 0.1f * i, 0.f});
    ASSERT_TRUE(map.Integrate(c, T, 1).ok());
    EXPECT_EQ(map.NumObservedCells(), 10);
    // Move 7.3 m forward and 2.2 m left over several scans (map scrolls in x and y).
    for (int k = 1; k <= 10; ++k) {
        T.translation() = Eigen::Vector3d(0.73 * k, 0.22 * k, 0.0);
        ASSERT_TRUE(map.Integrate({}, T, 1 + k).ok());
    }
    for (int i = 0; i < 10; ++i) {
        const ElevationCell* cell = map.CellAt(3.25 + i, 0.25);
        ASSERT_NE(cell, nullptr) << i;
        EXPECT_NEAR(cell->height_m, -1.0 + 0.1 * i, 1e-5);
    }
    // Backwards by 19.5 m in x: cells beyond 16 m ahead of the new centre fell off the grid.
    for (int k = 1; k <= 4; ++k) {
        T.translation() = Eigen::Vector3d(7.3 - 4.875 * k, 2.2, 0.0);
        ASSERT_TRUE(map.Integrate({}, T, 20 + k).ok());
    }
    // Centre now x = -12.2: grid x in [-28.5, 3.5) holds only the first cell (3.25 m).
    EXPECT_EQ(map.NumObservedCells(), 1);
    EXPECT_NE(map.CellAt(3.25, 0.25), nullptr);
    EXPECT_EQ(map.CellAt(5.25, 0.25), nullptr);
    // Returning: the lost cells are not resurrected (slots were cleared when reused).
    for (int k = 1; k <= 4; ++k) {
        T.translation() = Eigen::Vector3d(-12.2 + 4.875 * k, 2.2, 0.0);
        ASSERT_TRUE(map.Integrate({}, T, 30 + k).ok());
    }
    EXPECT_EQ(map.NumObservedCells(), 1);
}

TEST(ElevationMapInput, RejectsAndResetsWithReasons) {
    ElevationMapConfig cfg;
    ElevationMap map(cfg);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    const LidarCloud c = Points({{10.2f, 0.2f, -1.0f}});
    ASSERT_TRUE(map.Integrate(c, T, 10 * kSecond).ok());
    // Same stamp: rejected.
    auto r = map.Integrate(c, T, 10 * kSecond);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.status().code(), StatusCode::kBadInput);
    EXPECT_NE(r.status().message().find("not after"), std::string::npos);
    // Slightly older: rejected; far older (a replay restarted): reset.
    EXPECT_FALSE(map.Integrate(c, T, 9 * kSecond).ok());
    r = map.Integrate(c, T, 1 * kSecond);
    ASSERT_TRUE(r.ok());
    EXPECT_TRUE(r->map_reset);
    EXPECT_NE(r->reset_reason.find("went back"), std::string::npos) << r->reset_reason;
    EXPECT_EQ(map.scans(), 1);
    // A 25 m jump resets (default policy) and says why.
    T.translation().x() = 25.0;
    r = map.Integrate(c, T, 2 * kSecond);
    ASSERT_TRUE(r.ok());
    EXPECT_TRUE(r->map_reset);
    EXPECT_NE(r->reset_reason.find("pose jumped 25 m"), std::string::npos) << r->reset_reason;
    EXPECT_EQ(map.NumObservedCells(), 1);
    // A 90 deg turn between scans with the reject policy: rejected, the map kept.
    cfg.on_pose_jump = JumpPolicy::kReject;
    ElevationMap strict(cfg);
    ASSERT_TRUE(strict.Integrate(c, Eigen::Isometry3d::Identity(), 1).ok());
    Eigen::Isometry3d turned = Eigen::Isometry3d::Identity();
    turned.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    r = strict.Integrate(c, turned, 2);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.status().message().find("90 deg"), std::string::npos) << r.status().message();
    EXPECT_EQ(strict.scans(), 1);
    // Malformed poses and covariances.
    Eigen::Isometry3d nan_pose = Eigen::Isometry3d::Identity();
    nan_pose.translation().x() = std::nan("");
    EXPECT_FALSE(strict.Integrate(c, nan_pose, 3).ok());
    Eigen::Isometry3d scaled = Eigen::Isometry3d::Identity();
    scaled.linear() *= 2.0;
    EXPECT_FALSE(strict.Integrate(c, scaled, 3).ok());
    PoseCovariance neg = PoseCovariance::Identity();
    neg(0, 0) = -1;
    EXPECT_FALSE(strict.Integrate(c, Eigen::Isometry3d::Identity(), 3, neg).ok());
    // NaN points are skipped, not fused.
    LidarCloud bad = Points({{std::nanf(""), 0.f, 0.f}});
    auto ok = strict.Integrate(bad, Eigen::Isometry3d::Identity(), 4);
    ASSERT_TRUE(ok.ok());
    EXPECT_EQ(ok->points_used, 0);
}

TEST(ElevationMapConfig, ValidateNamesTheProblem) {
    ElevationMapConfig c;
    c.cell_size_m = 0;
    EXPECT_NE(c.Validate().message().find("cell_size_m"), std::string::npos);
    EXPECT_THROW(ElevationMap{c}, std::runtime_error);
}

// Mean absolute error of observed cells against the highest scene surface in the cell. Wall
// returns with range noise may land just across a cell boundary, so a cell also matches the
// highest surface of its footprint grown by 5 cm, whichever is closer.
double StreetMae(const ElevationMap& map, const testing::Scene& scene, int* cells) {
    double sum = 0.0;
    int n = 0;
    const double h = map.config().cell_size_m / 2;
    map.ForEachCell([&](double x, double y, const ElevationCell& c) {
        const double exact = scene.MaxHeightIn(x - h, y - h, x + h, y + h);
        const double grown =
            scene.MaxHeightIn(x - h - 0.05, y - h - 0.05, x + h + 0.05, y + h + 0.05);
        sum += std::min(std::fabs(c.height_m - exact), std::fabs(c.height_m - grown));
        ++n;
    });
    *cells = n;
    return n ? sum / n : 1e9;
}

TEST(ElevationMapStreet, StaticStreetHeightsWithinTenCentimetres) {
    testing::Scene scene = testing::MakeStreet();
    scene.slope_x = 0.0;
    scene.slope_y = 0.01;
    scene.boxes.push_back({{12, 2.0, -3}, {16.2, 3.8, 1.5}, 100});  // parked car
    // A wide vertical field of view (Ouster-like +-22.5 deg) so that every wall is seen to its
    // top: the map cannot know heights the sensor never saw.
    testing::LidarModel lidar;
    lidar.max_elevation_deg = 22.5;
    lidar.min_elevation_deg = -22.5;
    lidar.azimuth_steps = 900;
    std::mt19937 rng(7);
    ElevationMap map(ElevationMapConfig{});
    int cells = 0;
    for (int k = 0; k < 10; ++k) {
        Eigen::Isometry3d T =
            testing::StreetPose(scene, 1.2 * k, 0.3 * std::sin(0.5 * k), 0.05 * k);
        // A little roll and pitch as on a real vehicle.
        T.linear() = T.linear() *
                     Eigen::AngleAxisd(0.01, Eigen::Vector3d::UnitX()).toRotationMatrix() *
                     Eigen::AngleAxisd(-0.015, Eigen::Vector3d::UnitY()).toRotationMatrix();
        const testing::Scan scan = testing::ScanScene(scene, T, lidar, rng);
        auto r = map.Integrate(scan.cloud, T, (k + 1) * kSecond / 10);
        ASSERT_TRUE(r.ok()) << r.status().ToString();
    }
    const double mae = StreetMae(map, scene, &cells);
    std::printf("static street: %d observed cells, height MAE %.4f m after 10 scans\n", cells, mae);
    EXPECT_GT(cells, 3000);
    EXPECT_LT(mae, 0.1);
}

struct DynamicOutcome {
    int car_cells_when_passing = 0;
    int lane_high_after = 0;  // car-high cells left in the moving car's lane
    int parked_cells = 0;
    int parked_high = 0;  // of those, at the parked car's 1.5 m
};

// The robot creeps forward 0.5 m per scan; a car in the other lane passes it at 6 m per scan,
// from 10 m behind to ~100 m ahead (off the map); a car is parked on the right.
DynamicOutcome RunPassingCar(bool ray_tracing) {
    testing::Scene scene = testing::MakeStreet();
    scene.slope_x = 0.0;
    const testing::Box parked{{14, 2.0, -3}, {18.2, 3.8, 1.5}, 100};
    scene.boxes.push_back(parked);
    testing::LidarModel lidar;
    lidar.azimuth_steps = 900;
    std::mt19937 rng(11);
    ElevationMapConfig cfg;
    cfg.ray_tracing = ray_tracing;
    ElevationMap map(cfg);
    DynamicOutcome out;
    for (int k = 0; k < 20; ++k) {
        testing::Scene now = scene;
        const double x = -10.0 + 6.0 * k;
        now.boxes.push_back({{x, -3.2, -3}, {x + 4.2, -1.4, 1.5}, 200});
        const Eigen::Isometry3d T = testing::StreetPose(scene, 0.5 * k, 0.0);
        const testing::Scan scan = testing::ScanScene(now, T, lidar, rng);
        EXPECT_TRUE(map.Integrate(scan.cloud, T, (k + 1) * kSecond / 10).ok());
        if (k >= 2 && k <= 8) {  // the car is beside or ahead of the robot
            int on_car = 0;
            map.ForEachCell([&](double, double y, const ElevationCell& c) {
                if (y > -3.2 && y < -1.4 && c.height_m > 1.0) ++on_car;
            });
            out.car_cells_when_passing = std::max(out.car_cells_when_passing, on_car);
        }
    }
    map.ForEachCell([&](double x, double y, const ElevationCell& c) {
        if (y > -3.2 && y < -1.4 && c.height_m > 0.5) ++out.lane_high_after;
        if (x > parked.min.x() + 0.3 && x < parked.max.x() - 0.3 && y > parked.min.y() + 0.3 &&
            y < parked.max.y() - 0.3) {
            ++out.parked_cells;
            out.parked_high += std::fabs(c.height_m - 1.5) < 0.1;
        }
    });
    std::printf(
        "passing car (ray tracing %s): %d car cells while passing, %d left in its lane; "
        "parked car %d/%d cells at 1.5 m\n",
        ray_tracing ? "on" : "off", out.car_cells_when_passing, out.lane_high_after,
        out.parked_high, out.parked_cells);
    return out;
}

TEST(ElevationMapStreet, CarDrivingThroughIsClearedParkedCarStays) {
    const DynamicOutcome on = RunPassingCar(true);
    EXPECT_GT(on.car_cells_when_passing, 10);
    EXPECT_EQ(on.lane_high_after, 0);
    EXPECT_GT(on.parked_cells, 10);
    EXPECT_GE(on.parked_high, on.parked_cells * 9 / 10);
    // Without ray tracing the trail of the car stays in the map (the test can tell).
    const DynamicOutcome off = RunPassingCar(false);
    EXPECT_GT(off.lane_high_after, 10);
}

}  // namespace
}  // namespace coral
