// A session with the production observation source (ObservationBuilder) driven the way the
// server drives it: scans on one thread, camera frames on another, queries building
// observations on a third, the DDS threads' reads on a fourth, and jumps back in time that
// restart it from either stream. The session's locks let AddScan and SetCamera run at once
// (they touch disjoint state); this checks that every observation comes out whole and the
// counts add up (run it under the sanitizer build too: README, CORAL_SANITIZE).
#include <gtest/gtest.h>

#include <atomic>
#include <random>
#include <thread>

#include "server/ElevationSource.hpp"
#include "server/Session.hpp"
#include "tests/unit/SyntheticStreet.hpp"

namespace coral::server {
namespace {

TEST(SessionConcurrency, ScansFramesBuildsAndRestartsAtOnceKeepEveryObservationWhole) {
    ServerConfig config;
    ModelInfo model;  // 80 x 80 window of 0.5 m cells, 112 x 112 camera input
    auto factory = MakeElevationSourceFactory(config, model);
    ASSERT_TRUE(factory.ok()) << factory.status().ToString();
    StampRules rules;
    rules.restart_back_s = 1.0;
    Session session("r1", "p1", (*factory)(), rules);

    const testing::Scene scene = testing::MakeStreet();
    testing::LidarModel lidar;
    lidar.azimuth_steps = 300;
    std::mt19937 rng(11);
    std::vector<LidarCloud> scans;
    for (int k = 0; k < 4; ++k)
        scans.push_back(
            testing::ScanScene(scene, testing::StreetPose(scene, 0.5 * k, 0.0), lidar, rng).cloud);
    const cv::Mat frame(480, 640, CV_8UC3, cv::Scalar(40, 80, 120));
    const CameraIntrinsics camera = testing::TestCamera(400);

    constexpr int kRounds = 60;
    // Stamps in ns: each lap of 10 steps 0.1 s apart, the next lap 2 s earlier than the last
    // one's end (a restart: restart_back_s is 1 s), for scans and frames alike.
    auto stamp = [](int i) {
        const int lap = i / 10, step = i % 10;
        return TimestampNs{100000000000} + TimestampNs{1000000000} * (lap % 2 ? 0 : 3) +
               TimestampNs{100000000} * step;
    };
    std::atomic<bool> done{false};
    std::atomic<int> built{0}, whole{0};
    std::thread scans_thread([&] {
        for (int i = 0; i < kRounds; ++i) {
            const Eigen::Isometry3d T = testing::StreetPose(scene, 0.5 * (i % 4), 0.0);
            (void)session.AddScan(scans[i % 4], T, stamp(i), nullptr);
        }
    });
    std::thread frames_thread([&] {
        for (int i = 0; i < kRounds; ++i)
            (void)session.SetCamera(frame, camera, testing::ForwardCamera(), stamp(i));
    });
    std::thread queries([&] {
        while (!done) {
            Result<PlaceObservation> obs = session.Build();
            if (!obs.ok()) continue;
            ++built;
            const bool image_ok =
                obs->image.empty() ||
                (obs->image.cols == model.image_width && obs->image.rows == model.image_height &&
                 obs->image.at<cv::Vec3b>(0, 0) == cv::Vec3b(40, 80, 120));
            if (image_ok && obs->elevation.grey.rows == 80 && obs->geometry.grey.rows == 80 &&
                obs->projection.mask.size() == 80u * 80u)
                ++whole;
        }
    });
    std::thread reads([&] {
        while (!done) {
            EXPECT_EQ(session.owner(), "p1");
            (void)session.Check(stamp(5), stamp(5));
            (void)session.stats();
        }
    });
    scans_thread.join();
    frames_thread.join();
    done = true;
    queries.join();
    reads.join();

    EXPECT_GT(built.load(), 0);
    EXPECT_EQ(built.load(), whole.load()) << "an observation came out torn";
    const SessionStats stats = session.stats();
    EXPECT_GT(stats.restarts, 0);
    // Every scan was either integrated or refused (a stamp behind the other stream's restart).
    EXPECT_EQ(stats.scans + stats.scans_rejected, kRounds);
    EXPECT_GT(stats.scans, 0);
    EXPECT_GT(stats.cameras, 0);
}

}  // namespace
}  // namespace coral::server
