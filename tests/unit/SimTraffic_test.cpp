// Per-run dynamic objects: deterministic for a run, different between runs, moving over time,
// kept out of the ego vehicle's space.
#include <gtest/gtest.h>

#include "tools/sim/Traffic.hpp"

namespace coral::sim {
namespace {

const Town& SmallTown() {
    static const Town town = [] {
        WorldOptions o;
        o.seed = 11;
        o.route_length_m = 300.0;
        o.margin_blocks = 1;
        return BuildTown(o);
    }();
    return town;
}

std::vector<DynamicObject> Everything(const Traffic& t, double time_s) {
    return t.At(time_s, Eigen::Vector2d(1e6, 1e6), 0.0, 1e9);
}

TEST(SimTraffic, SameRunIsDeterministicAndRunsDiffer) {
    const Town& town = SmallTown();
    ASSERT_FALSE(town.parking.empty());
    const TrafficOptions o;
    const auto a = Everything(Traffic(town, o, 0), 3.0), b = Everything(Traffic(town, o, 0), 3.0);
    const auto c = Everything(Traffic(town, o, 1), 3.0);
    ASSERT_EQ(a.size(), b.size());
    for (size_t k = 0; k < a.size(); ++k) {
        EXPECT_EQ(a[k].id, b[k].id);
        EXPECT_TRUE(a[k].T_world_object.isApprox(b[k].T_world_object));
    }
    // Moving agents are placed per run: positions differ between runs 0 and 1.
    int moving_a = 0, same_place = 0;
    for (const auto& x : a) {
        if (x.cls == ObjectClass::kParkedCar) continue;
        ++moving_a;
        for (const auto& y : c)
            same_place +=
                y.cls == x.cls &&
                (y.T_world_object.translation() - x.T_world_object.translation()).norm() < 0.5;
    }
    EXPECT_GT(moving_a, 10);
    EXPECT_LT(same_place, moving_a / 5);
    // Some parked cars are residents (in both runs), not all.
    int parked_a = 0, parked_both = 0;
    for (const auto& x : a) {
        if (x.cls != ObjectClass::kParkedCar) continue;
        ++parked_a;
        for (const auto& y : c) parked_both += y.id == x.id;
    }
    EXPECT_GT(parked_both, 0);
    EXPECT_LE(parked_both, parked_a);
    for (const auto& x : a) EXPECT_GE(x.id, kFirstDynamicId);
}

TEST(SimTraffic, AgentsMoveAndAvoidTheEgo) {
    const Town& town = SmallTown();
    const Traffic traffic(town, TrafficOptions{}, 0);
    const auto t0 = Everything(traffic, 0.0), t1 = Everything(traffic, 1.0);
    ASSERT_EQ(t0.size(), t1.size());
    int moved = 0;
    for (size_t k = 0; k < t0.size(); ++k) {
        const double d =
            (t1[k].T_world_object.translation() - t0[k].T_world_object.translation()).norm();
        if (t0[k].cls == ObjectClass::kParkedCar) EXPECT_EQ(d, 0.0);
        if (t0[k].cls == ObjectClass::kCar) {
            EXPECT_LT(d, 13.0);  // at most 12 m/s
            moved += d > 4.0;
        }
    }
    EXPECT_GT(moved, 0);
    const Eigen::Vector2d ego = t0.front().T_world_object.translation().head<2>();
    for (const auto& x : traffic.At(0.0, ego, 7.0, 150.0)) {
        const double d = (x.T_world_object.translation().head<2>() - ego).norm();
        EXPECT_GE(d, 7.0);
        EXPECT_LE(d, 150.0);
    }
    EXPECT_TRUE(Everything(Traffic(town, TrafficOptions{0.0, 0.0}, 0), 0.0).size() < t0.size());
}

}  // namespace
}  // namespace coral::sim
