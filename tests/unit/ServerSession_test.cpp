// Session and SessionTable with an observation source double: stamps a read-your-writes request
// waits for, refused scans, max robots and expiry.
#include <gtest/gtest.h>

#include <thread>

#include "server/SessionTable.hpp"
#include "tests/unit/ServerDoubles.hpp"

namespace coral::server {
namespace {

using FakeSource = coral::testing::PoseOnlySource;

ObservationSourceFactory Fakes() {
    return [] { return std::make_unique<FakeSource>(); };
}

LidarCloud OnePoint() { return {LidarPoint{1.f, 2.f, 3.f, 0.f}}; }

TEST(Session, BuildsAfterAScanAndCountsRefusals) {
    Session s("r1", std::make_unique<FakeSource>());
    EXPECT_EQ(s.Build().status().code(), StatusCode::kNotReady);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() << 5, 6, 0;
    ASSERT_TRUE(s.AddScan(OnePoint(), T, 100, nullptr).ok());
    EXPECT_FALSE(s.AddScan(OnePoint(), T, 50, nullptr).ok());
    auto obs = s.Build();
    ASSERT_TRUE(obs.ok());
    EXPECT_EQ(obs->stamp, 100);
    EXPECT_DOUBLE_EQ(obs->T_world_lidar.translation().x(), 5);
    EXPECT_EQ(s.stats().scans, 1);
    EXPECT_EQ(s.stats().scans_rejected, 1);
    EXPECT_NE(s.stats().last_error.find("refused"), std::string::npos);
}

TEST(Session, WaitForReturnsOnceTheStampArrives) {
    Session s("r1", std::make_unique<FakeSource>());
    std::thread producer(
        [&] { s.AddScan(OnePoint(), Eigen::Isometry3d::Identity(), 200, nullptr); });
    EXPECT_TRUE(s.WaitFor(200, 0, SteadyClock::now() + std::chrono::seconds(10)));
    producer.join();
    // A stamp that never comes: false at the deadline.
    EXPECT_FALSE(s.WaitFor(300, 0, SteadyClock::now() + std::chrono::milliseconds(20)));
}

TEST(Session, DroppedStampReleasesWaiters) {
    Session s("r1", std::make_unique<FakeSource>());
    std::thread dropper([&] { s.MarkDropped(true, 500, "queue full"); });
    EXPECT_TRUE(s.WaitFor(500, 0, SteadyClock::now() + std::chrono::seconds(10)));
    dropper.join();
    EXPECT_NE(s.stats().last_error.find("dropped"), std::string::npos);
}

TEST(SessionTable, LimitsRobotsAndExpiresIdleOnes) {
    SessionTable table(2, Fakes());
    auto a = table.GetOrCreate("a");
    auto b = table.GetOrCreate("b");
    ASSERT_TRUE(a && b);
    EXPECT_EQ(table.GetOrCreate("a"), a);
    EXPECT_EQ(table.GetOrCreate("c"), nullptr);
    EXPECT_EQ(table.size(), 2u);
    auto expired = table.ExpireIdle(SteadyClock::now() + std::chrono::seconds(1));
    EXPECT_EQ(expired.size(), 2u);
    EXPECT_EQ(table.size(), 0u);
    EXPECT_NE(table.GetOrCreate("c"), nullptr);
}

}  // namespace
}  // namespace coral::server
