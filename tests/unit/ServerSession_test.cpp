// Session and SessionTable with an observation source double: what a read-your-writes request
// learns about the stamps it waits for (integrated, pending, dropped, refused), admission
// (max robots, per-participant limit, binding of a robot id to its participant, displacement of
// sessions that never answered a query), remembered refusals and expiry.
#include <gtest/gtest.h>

#include <future>
#include <thread>
#include <utility>

#include "server/SessionTable.hpp"
#include "tests/unit/ServerDoubles.hpp"

namespace coral::server {
namespace {

using FakeSource = coral::testing::PoseOnlySource;

ObservationSourceFactory Fakes() {
    return [] { return std::make_unique<FakeSource>(); };
}

LidarCloud OnePoint() { return {LidarPoint{1.f, 2.f, 3.f, 0.f}}; }

SessionLimits Limits(int max_robots, int per_participant, double probation_s = 3600) {
    SessionLimits l;
    l.max_robots = max_robots;
    l.max_per_participant = per_participant;
    l.probation_s = probation_s;
    return l;
}

TEST(Session, BuildsAfterAScanAndCountsRefusals) {
    Session s("r1", "p1", std::make_unique<FakeSource>());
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

TEST(Session, CheckIsPendingUntilTheStampIsIntegrated) {
    Session s("r1", "p1", std::make_unique<FakeSource>());
    EXPECT_TRUE(s.Check(0, 0).done);  // nothing named: ready
    EXPECT_FALSE(s.Check(200, 0).done);
    ASSERT_TRUE(s.AddScan(OnePoint(), Eigen::Isometry3d::Identity(), 200, nullptr).ok());
    SyncCheck c = s.Check(200, 0);
    EXPECT_TRUE(c.done);
    EXPECT_TRUE(c.status.ok());
    EXPECT_FALSE(s.Check(300, 0).done);
    EXPECT_FALSE(s.Check(0, 300).done);  // no camera frame yet
}

// Issue 12 item 4: a dropped scan used to count as handled, so the request was answered OK
// from the map without it.
TEST(Session, ADroppedScanFailsTheRequestThatWaitsForIt) {
    Session s("r1", "p1", std::make_unique<FakeSource>());
    ASSERT_TRUE(s.AddScan(OnePoint(), Eigen::Isometry3d::Identity(), 100, nullptr).ok());
    s.MarkLost(true, 500, Status::Overloaded("the server's ingest queue for this robot was full"));
    SyncCheck c = s.Check(500, 0);
    EXPECT_TRUE(c.done);
    EXPECT_EQ(c.status.code(), StatusCode::kOverloaded);
    EXPECT_NE(c.status.message().find("dropped"), std::string::npos) << c.status.message();
    EXPECT_NE(c.status.message().find("500"), std::string::npos);
    EXPECT_EQ(s.stats().scans_dropped, 1);
    // A later scan that is integrated answers a later request normally.
    ASSERT_TRUE(s.AddScan(OnePoint(), Eigen::Isometry3d::Identity(), 600, nullptr).ok());
    EXPECT_TRUE(s.Check(600, 0).status.ok());
}

TEST(Session, ARefusedFrameFailsTheRequestWithItsReason) {
    Session s("r1", "p1", std::make_unique<FakeSource>());
    s.MarkLost(false, 700, Status::BadInput("image.step 3 is not a multiple of 2"));
    SyncCheck c = s.Check(0, 700);
    EXPECT_TRUE(c.done);
    EXPECT_EQ(c.status.code(), StatusCode::kBadInput);
    EXPECT_NE(c.status.message().find("image.step"), std::string::npos);
}

constexpr TimestampNs kSecond = 1000000000LL;

// Issue 16 item 2: stamps going backwards and far-future stamps.
TEST(Session, AStampNotAfterThePreviousIsRefusedNamingTheField) {
    Session s("r1", "p1", std::make_unique<FakeSource>());
    const Eigen::Isometry3d I = Eigen::Isometry3d::Identity();
    ASSERT_TRUE(s.AddScan(OnePoint(), I, 100 * kSecond, nullptr).ok());
    for (TimestampNs back : {100 * kSecond, 99 * kSecond, 91 * kSecond}) {
        const Status st = s.AddScan(OnePoint(), I, back, nullptr);
        EXPECT_EQ(st.code(), StatusCode::kBadInput) << back;
        EXPECT_NE(st.message().find("header.stamp of the scan goes backwards"), std::string::npos)
            << st.message();
    }
    ASSERT_TRUE(s.SetCamera(cv::Mat(), CameraIntrinsics{}, I, 100 * kSecond).ok());
    const Status cam = s.SetCamera(cv::Mat(), CameraIntrinsics{}, I, 95 * kSecond);
    EXPECT_NE(cam.message().find("header.stamp of the camera frame goes backwards"),
              std::string::npos)
        << cam.message();
    EXPECT_EQ(s.stats().scans_rejected, 3);
    EXPECT_TRUE(s.AddScan(OnePoint(), I, 101 * kSecond, nullptr).ok());
    EXPECT_EQ(s.Build()->stamp, 101 * kSecond);
}

TEST(Session, AJumpBackInTimeStartsTheSessionOver) {
    Session s("r1", "p1", std::make_unique<FakeSource>());
    const Eigen::Isometry3d I = Eigen::Isometry3d::Identity();
    ASSERT_TRUE(s.AddScan(OnePoint(), I, 500 * kSecond, nullptr).ok());
    ASSERT_TRUE(s.SetCamera(cv::Mat(), CameraIntrinsics{}, I, 500 * kSecond).ok());
    // 11 s back: the robot restarted its clock.
    ASSERT_TRUE(s.AddScan(OnePoint(), I, 489 * kSecond, nullptr).ok());
    EXPECT_EQ(s.stats().restarts, 1);
    EXPECT_EQ(s.stats().last_scan_stamp, 489 * kSecond);
    EXPECT_EQ(s.stats().last_camera_stamp, 0);  // the old timeline's frame is gone
    EXPECT_EQ(s.Build()->stamp, 489 * kSecond);
    EXPECT_TRUE(s.SetCamera(cv::Mat(), CameraIntrinsics{}, I, 489 * kSecond).ok());
}

TEST(Session, AFarFutureStampIsRefused) {
    StampRules rules;
    rules.max_future_s = 3600;
    Session s("r1", "p1", std::make_unique<FakeSource>(), rules);
    const TimestampNs now = std::chrono::duration_cast<std::chrono::nanoseconds>(
                                std::chrono::system_clock::now().time_since_epoch())
                                .count();
    const Eigen::Isometry3d I = Eigen::Isometry3d::Identity();
    const Status st = s.AddScan(OnePoint(), I, now + 7200 * kSecond, nullptr);
    EXPECT_EQ(st.code(), StatusCode::kBadInput);
    EXPECT_NE(st.message().find("header.stamp of the scan is 7200 s ahead"), std::string::npos)
        << st.message();
    EXPECT_NE(st.message().find("sessions.max_future_s"), std::string::npos);
    EXPECT_TRUE(s.AddScan(OnePoint(), I, now + 60 * kSecond, nullptr).ok());  // within skew
}

// A source whose AddScan waits until the test opens it.
class GatedSource : public FakeSource {
  public:
    GatedSource(std::shared_future<void> open, std::promise<void>* entered)
        : open_(std::move(open)), entered_(entered) {}
    Status AddScan(PointView cloud, const Eigen::Isometry3d& T, TimestampNs stamp,
                   const PoseCovariance* covariance) override {
        if (entered_) std::exchange(entered_, nullptr)->set_value();
        open_.wait();
        return FakeSource::AddScan(cloud, T, stamp, covariance);
    }

  private:
    std::shared_future<void> open_;
    std::promise<void>* entered_;
};

// The DDS threads ask every session for its owner and stamps (SessionTable::Admit, the
// requests' sync checks) for every message of every robot: a scan being integrated must not
// hold them up. They used to share the integration's lock, which stalled every robot's
// messages and requests for the length of any robot's integration.
TEST(Session, OwnerStampsStatsAndFramesDoNotWaitForAnIntegration) {
    std::promise<void> gate, entered;
    std::shared_future<void> open = gate.get_future().share();
    Session s("r1", "p1", std::make_unique<GatedSource>(open, &entered));
    std::thread integration([&] {
        EXPECT_TRUE(s.AddScan(OnePoint(), Eigen::Isometry3d::Identity(), 100, nullptr).ok());
    });
    entered.get_future().wait();
    auto reads = std::async(std::launch::async, [&] {
        EXPECT_EQ(s.owner(), "p1");
        EXPECT_EQ(s.stats().scans, 0);
        EXPECT_FALSE(s.Check(100, 0).done);  // still pending
        s.MarkQueried();
        // The robot's camera frame is set beside the integration, not after it.
        EXPECT_TRUE(s.SetCamera(cv::Mat(2, 2, CV_8UC3), CameraIntrinsics{},
                                Eigen::Isometry3d::Identity(), 100)
                        .ok());
        EXPECT_EQ(s.stats().cameras, 1);
    });
    const bool answered = reads.wait_for(std::chrono::seconds(30)) == std::future_status::ready;
    gate.set_value();
    integration.join();
    EXPECT_TRUE(answered) << "owner() / stats() / Check() / SetCamera() waited for the integration";
    EXPECT_TRUE(s.Check(100, 0).done);
    EXPECT_EQ(s.stats().scans, 1);
}

TEST(SessionTable, LimitsRobotsAndExpiresIdleOnes) {
    SessionTable table(Limits(2, 10), Fakes());
    auto a = table.Admit("a", "p1");
    auto b = table.Admit("b", "p1");
    ASSERT_TRUE(a.ok() && b.ok());
    EXPECT_EQ(table.Admit("a", "p1").value(), a.value());
    auto c = table.Admit("c", "p1");
    EXPECT_EQ(c.status().code(), StatusCode::kOverloaded);
    EXPECT_NE(c.status().message().find("max_robots"), std::string::npos);
    EXPECT_EQ(table.size(), 2u);
    auto expired = table.ExpireIdle(SteadyClock::now() + std::chrono::seconds(1));
    EXPECT_EQ(expired.size(), 2u);
    EXPECT_EQ(table.size(), 0u);
    EXPECT_TRUE(table.Admit("c", "p1").ok());
}

// Issue 12 item 3: 300 invented ids from one participant used to take every slot.
TEST(SessionTable, OneParticipantHoldsAtMostItsShare) {
    SessionTable table(Limits(16, 4), Fakes());
    int admitted = 0;
    for (int i = 0; i < 300; ++i) admitted += table.Admit("fake" + std::to_string(i), "p-bad").ok();
    EXPECT_EQ(admitted, 4);
    auto refusal = table.RefusalOf("fake100");
    ASSERT_TRUE(refusal.has_value());
    EXPECT_NE(refusal->message().find("max_per_participant"), std::string::npos);
    EXPECT_TRUE(table.Admit("real", "p-real").ok());
    EXPECT_FALSE(table.RefusalOf("real").has_value());
}

TEST(SessionTable, ARobotIdIsBoundToItsParticipantUntilItLeaves) {
    SessionTable table(Limits(16, 4), Fakes());
    auto mine = table.Admit("r1", "p1");
    ASSERT_TRUE(mine.ok());
    auto stolen = table.Admit("r1", "p2");
    EXPECT_EQ(stolen.status().code(), StatusCode::kDenied);
    EXPECT_NE(stolen.status().message().find("another participant"), std::string::npos);
    EXPECT_FALSE(table.RefusalOf("r1").has_value());  // r1 has its session
    table.ReleaseOwner("p1");  // p1 left the domain; the robot restarts as p2
    auto back = table.Admit("r1", "p2");
    ASSERT_TRUE(back.ok());
    EXPECT_EQ(back.value(), mine.value());  // the same session, its map kept
    EXPECT_EQ(table.Admit("r1", "p1").status().code(), StatusCode::kDenied);
}

TEST(SessionTable, ANewcomerDisplacesTheQuietestNeverQueriedSessionAfterProbation) {
    SessionTable table(Limits(2, 4, /*probation_s=*/0.0), Fakes());
    auto asked = table.Admit("asked", "p1");
    ASSERT_TRUE(asked.ok());
    (*asked)->MarkQueried();
    ASSERT_TRUE(table.Admit("silent", "p2").ok());
    auto newcomer = table.Admit("newcomer", "p3");
    ASSERT_TRUE(newcomer.ok()) << newcomer.status().ToString();
    EXPECT_NE(table.Find("asked"), nullptr);  // answered a query: kept
    EXPECT_EQ(table.Find("silent"), nullptr);
    auto why = table.RefusalOf("silent");
    ASSERT_TRUE(why.has_value());
    EXPECT_NE(why->message().find("lost its session"), std::string::npos);
}

TEST(SessionTable, NoDisplacementDuringProbation) {
    SessionTable table(Limits(1, 4, /*probation_s=*/3600), Fakes());
    ASSERT_TRUE(table.Admit("young", "p1").ok());
    EXPECT_EQ(table.Admit("other", "p2").status().code(), StatusCode::kOverloaded);
    EXPECT_NE(table.Find("young"), nullptr);
}

TEST(SessionTable, RemembersABoundedNumberOfRefusals) {
    SessionTable table(Limits(1, 1), Fakes());
    ASSERT_TRUE(table.Admit("keeper", "p0").ok());
    for (int i = 0; i < 5000; ++i)
        table.Admit("x" + std::to_string(i), "p" + std::to_string(i + 1));
    EXPECT_TRUE(table.RefusalOf("x4999").has_value());
    EXPECT_FALSE(table.RefusalOf("x0").has_value());  // forgotten (bounded list)
}

}  // namespace
}  // namespace coral::server
