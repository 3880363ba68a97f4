// The tour route mode of coral sim (tools/sim/Tour): a long open drive along the inner streets
// of the grid, never turning back on itself, that passes streets in both directions, and runs
// along it that revisit places the same way and the other way (the long self-revisiting runs of
// the KITTI protocol).
#include <gtest/gtest.h>

#include <cmath>

#include "tools/sim/SimDataset.hpp"
#include "tools/sim/Tour.hpp"
#include "tools/sim/Trajectory.hpp"

namespace coral::sim {
namespace {

Town TourTown(uint64_t seed, int frames) {
    SimOptions o = DefaultSimOptions();
    o.world.seed = seed;
    o.trajectory.frames = frames;
    o.trajectory.route_mode = RouteMode::kTour;
    o.world.route_length_m = 0.0;  // automatic, as coral sim does
    o.world.route_length_m = EffectiveRouteLength(o);
    return BuildTown(o.world);
}

bool OnGrid(const std::vector<double>& lines, double v) {
    for (double l : lines)
        if (std::abs(l - v) < 1e-9) return true;
    return false;
}

TEST(SimTour, DrivesTheInnerStreetsWithoutTurningBack) {
    const Town town = TourTown(11, 1000);
    TourStats stats;
    const auto corners = PlanTour(town, 2000.0, &stats);
    ASSERT_GE(corners.size(), 10u);
    EXPECT_GE(stats.length_m, 2000.0);
    const double lo_x = town.xs[town.inner_first],
                 hi_x = town.xs[town.inner_first + town.inner_cells];
    const double lo_y = town.ys[town.inner_first],
                 hi_y = town.ys[town.inner_first + town.inner_cells];
    for (size_t k = 0; k < corners.size(); ++k) {
        const Eigen::Vector2d c = corners[k];
        EXPECT_TRUE(OnGrid(town.xs, c.x()) && OnGrid(town.ys, c.y())) << k;
        EXPECT_TRUE(c.x() >= lo_x && c.x() <= hi_x && c.y() >= lo_y && c.y() <= hi_y) << k;
        if (k == 0) continue;
        const Eigen::Vector2d d = corners[k] - corners[k - 1];
        EXPECT_TRUE(std::abs(d.x()) < 1e-9 || std::abs(d.y()) < 1e-9) << "not along a street";
        if (k + 1 < corners.size()) {
            const Eigen::Vector2d e = corners[k + 1] - corners[k];
            EXPECT_GT(d.normalized().dot(e.normalized()), -0.5) << "U-turn at corner " << k;
        }
    }
    // Streets are passed again, and a good part of them both ways.
    EXPECT_LT(stats.distinct_street_m, 0.8 * stats.length_m);
    EXPECT_GT(stats.both_ways_m, 0.3 * stats.distinct_street_m);
    // Deterministic in the seed; another seed drives elsewhere.
    EXPECT_EQ(PlanTour(town, 2000.0), corners);
    EXPECT_NE(PlanTour(TourTown(12, 1000), 2000.0), corners);
}

TEST(SimTour, ARunRevisitsPlacesInBothDirections) {
    const Town town = TourTown(11, 1000);
    TrajectoryOptions o;
    o.route_mode = RouteMode::kTour;
    o.frames = 1000;
    const RunTrajectory run = PlanRun(town, o, 0, false);
    ASSERT_EQ(run.T_world_lidar.size(), 1000u);
    double travelled = 0.0;
    for (size_t i = 1; i < run.T_world_lidar.size(); ++i) {
        const double d =
            (run.T_world_lidar[i].translation() - run.T_world_lidar[i - 1].translation()).norm();
        EXPECT_LT(d, 3.5) << i;
        travelled += d;
    }
    EXPECT_GT(travelled, 1800.0);
    // Revisits: a frame within 5 m of one at least 60 frames (120 m of driving) earlier, heading
    // the same way (|yaw difference| < 45 deg) or the other way (> 135 deg).
    int same = 0, reverse = 0;
    for (size_t i = 60; i < run.T_world_lidar.size(); i += 5) {
        bool s = false, r = false;
        const Eigen::Vector3d fi = run.T_world_lidar[i].linear().col(0);
        for (size_t j = 0; j + 60 < i; ++j) {
            if ((run.T_world_lidar[i].translation() - run.T_world_lidar[j].translation()).norm() >
                5)
                continue;
            const double cosine = fi.dot(run.T_world_lidar[j].linear().col(0));
            s = s || cosine > std::cos(M_PI / 4);
            r = r || cosine < -std::cos(M_PI / 4);
        }
        same += s;
        reverse += r;
    }
    EXPECT_GT(same, 10);
    EXPECT_GT(reverse, 10);
    // Reverse mode drives the same tour backwards: on the same streets, the other way.
    const RunTrajectory back = PlanRun(town, o, 1, true);
    int near = 0, opposite = 0;
    for (size_t i = 0; i < back.T_world_lidar.size(); i += 10) {
        bool n = false, op = false;
        for (const auto& T : run.T_world_lidar) {
            if ((back.T_world_lidar[i].translation() - T.translation()).norm() > 5) continue;
            n = true;
            op = op || back.T_world_lidar[i].linear().col(0).dot(T.linear().col(0)) < -0.7;
        }
        near += n;
        opposite += op;
    }
    EXPECT_GT(near, 90);  // of 100
    EXPECT_GT(opposite, 60);
}

}  // namespace
}  // namespace coral::sim
