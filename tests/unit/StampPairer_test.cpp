// server/ros2/StampPairer: clouds paired with the pose and image nearest their stamps, whatever
// order the three streams arrive in; unpaired clouds reported, images used at most once,
// bounded waiting, and stamps that go back in time.
#include "server/ros2/StampPairer.hpp"

#include <gtest/gtest.h>

namespace coral::server::ros2 {
namespace {

using Pairer = StampPairer<int, int, int>;  // payloads: cloud, pose, image ids
constexpr TimestampNs kMs = 1000000;

PairerLimits Limits(TimestampNs tolerance_ms = 20) {
    PairerLimits l;
    l.tolerance_ns = tolerance_ms * kMs;
    return l;
}

// Collects everything paired and dropped.
struct Sink {
    std::vector<Pairer::Paired> paired;
    std::vector<Pairer::Dropped> dropped;
    void operator()(Pairer::Output&& out) {
        for (auto& p : out.paired) paired.push_back(std::move(p));
        for (auto& d : out.dropped) dropped.push_back(std::move(d));
    }
};

TEST(StampPairer, PairsNearestPoseAndImage) {
    Pairer pairer(Limits());
    Sink sink;
    // Odometry at 100 Hz, camera at 30 Hz, LiDAR at 10 Hz; the cloud arrives first.
    sink(pairer.AddCloud(1000 * kMs, 1));
    for (int i = 0; i <= 10; ++i) sink(pairer.AddPose((950 + 10 * i) * kMs + 3 * kMs, 100 + i));
    EXPECT_TRUE(sink.paired.empty());  // no image at or after the cloud yet
    sink(pairer.AddImage(967 * kMs, 200));
    sink(pairer.AddImage(1001 * kMs, 201));
    ASSERT_EQ(sink.paired.size(), 1u);
    const auto& p = sink.paired[0];
    EXPECT_EQ(p.cloud, 1);
    EXPECT_EQ(p.pose, 105);  // 1003 ms is nearest to 1000 ms
    EXPECT_EQ(p.pose_stamp, 1003 * kMs);
    ASSERT_TRUE(p.image.has_value());
    EXPECT_EQ(*p.image, 201);
    EXPECT_EQ(p.image_stamp, 1001 * kMs);
    EXPECT_TRUE(sink.dropped.empty());
}

TEST(StampPairer, WaitsUntilTheNearestIsDecided) {
    Pairer pairer(Limits());
    Sink sink;
    sink(pairer.AddImage(999 * kMs, 200));
    sink(pairer.AddPose(990 * kMs, 100));
    sink(pairer.AddCloud(1000 * kMs, 1));
    // A pose stamped before the cloud may still be beaten by a later one.
    EXPECT_TRUE(sink.paired.empty());
    sink(pairer.AddImage(1002 * kMs, 201));
    EXPECT_TRUE(sink.paired.empty());
    sink(pairer.AddPose(1004 * kMs, 101));
    ASSERT_EQ(sink.paired.size(), 1u);
    EXPECT_EQ(sink.paired[0].pose, 101);
    EXPECT_EQ(*sink.paired[0].image, 200);  // 1 ms off beats 2 ms off
}

TEST(StampPairer, DropsACloudWithNoPoseWithinTheTolerance) {
    Pairer pairer(Limits(20));
    Sink sink;
    sink(pairer.AddPose(900 * kMs, 100));
    sink(pairer.AddImage(1000 * kMs, 200));
    sink(pairer.AddCloud(1000 * kMs, 1));
    sink(pairer.AddPose(1100 * kMs, 101));  // decided: 100 ms either side
    EXPECT_TRUE(sink.paired.empty());
    ASSERT_EQ(sink.dropped.size(), 1u);
    EXPECT_STREQ(sink.dropped[0].what, "cloud");
    EXPECT_EQ(sink.dropped[0].stamp, 1000 * kMs);
    EXPECT_NE(sink.dropped[0].why.find("tolerance"), std::string::npos);
    // The next cloud still pairs.
    sink(pairer.AddCloud(1100 * kMs, 2));
    sink(pairer.AddImage(1101 * kMs, 201));
    ASSERT_EQ(sink.paired.size(), 1u);
    EXPECT_EQ(sink.paired[0].cloud, 2);
    EXPECT_EQ(sink.paired[0].pose, 101);
}

TEST(StampPairer, CloudWithoutANearImageGoesOnWithoutOne) {
    Pairer pairer(Limits(20));
    Sink sink;
    sink(pairer.AddPose(1000 * kMs, 100));
    sink(pairer.AddCloud(1000 * kMs, 1));
    sink(pairer.AddImage(1100 * kMs, 200));  // the camera runs slower
    ASSERT_EQ(sink.paired.size(), 1u);
    EXPECT_FALSE(sink.paired[0].image.has_value());
    EXPECT_EQ(sink.paired[0].image_stamp, 0);
}

TEST(StampPairer, UsesEachImageOnce) {
    Pairer pairer(Limits(60));
    Sink sink;
    sink(pairer.AddImage(1000 * kMs, 200));
    sink(pairer.AddPose(1000 * kMs, 100));
    sink(pairer.AddPose(1050 * kMs, 101));
    sink(pairer.AddCloud(1000 * kMs, 1));
    sink(pairer.AddCloud(1040 * kMs, 2));  // 40 ms from the same image: it is used already
    sink(pairer.AddImage(1200 * kMs, 201));
    ASSERT_EQ(sink.paired.size(), 2u);
    ASSERT_TRUE(sink.paired[0].image.has_value());
    EXPECT_EQ(*sink.paired[0].image, 200);
    EXPECT_FALSE(sink.paired[1].image.has_value());
}

TEST(StampPairer, AStoppedStreamBoundsTheWait) {
    PairerLimits limits = Limits(20);
    limits.max_clouds = 2;
    Pairer pairer(limits);
    Sink sink;
    // No camera at all: clouds wait until more than max_clouds are held, then go on.
    for (int i = 0; i < 5; ++i) {
        sink(pairer.AddPose((1000 + 100 * i) * kMs, 100 + i));
        sink(pairer.AddCloud((1000 + 100 * i) * kMs, i));
    }
    ASSERT_EQ(sink.paired.size(), 3u);
    for (int i = 0; i < 3; ++i) {
        EXPECT_EQ(sink.paired[i].cloud, i);
        EXPECT_EQ(sink.paired[i].pose, 100 + i);
        EXPECT_FALSE(sink.paired[i].image.has_value());
    }
    EXPECT_EQ(pairer.waiting_clouds(), 2u);
}

TEST(StampPairer, RepeatedStampIsDroppedAndABackwardOneStartsOver) {
    Pairer pairer(Limits());
    Sink sink;
    sink(pairer.AddPose(1000 * kMs, 100));
    sink(pairer.AddPose(1000 * kMs, 101));
    ASSERT_EQ(sink.dropped.size(), 1u);
    EXPECT_STREQ(sink.dropped[0].what, "pose");
    sink(pairer.AddCloud(5000 * kMs, 1));  // waits: nothing at or after it
    EXPECT_EQ(pairer.waiting_clouds(), 1u);
    // The robot's clock restarted: every buffer starts over, the waiting cloud is reported.
    sink(pairer.AddCloud(10 * kMs, 2));
    ASSERT_EQ(sink.dropped.size(), 2u);
    EXPECT_EQ(sink.dropped[1].stamp, 5000 * kMs);
    sink(pairer.AddPose(10 * kMs, 102));
    sink(pairer.AddImage(10 * kMs, 200));
    ASSERT_EQ(sink.paired.size(), 1u);
    EXPECT_EQ(sink.paired[0].cloud, 2);
    EXPECT_EQ(sink.paired[0].pose, 102);  // not the pose of the old timeline
}

}  // namespace
}  // namespace coral::server::ros2
