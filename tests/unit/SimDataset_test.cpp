// coral sim's writer read back through the one dataset reader: layout, poses agree with the
// simulator's, same place in two runs, byte-identical output for the same options.
#include <gtest/gtest.h>

#include <unistd.h>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "common/dataset/Dataset.hpp"
#include "tools/sim/SimDataset.hpp"
#include "tools/sim/World.hpp"

namespace fs = std::filesystem;

namespace coral::sim {
namespace {

fs::path TempDir(const std::string& name) {
    const fs::path p =
        fs::temp_directory_path() / ("coral_simds_" + std::to_string(::getpid()) + "_" + name);
    fs::remove_all(p);
    return p;
}

std::string ReadAll(const fs::path& p) {
    std::ifstream f(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(f), {});
}

class SimDatasetTest : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        options_ = SmallTestOptions();
        options_.conditions = {ParseCondition("overcast").value(), ParseCondition("snow").value(),
                               ParseCondition("night").value()};
        options_.reverse = true;
        dir_ = TempDir("a");
        int calls = 0;
        status_ = WriteSimDataset(options_, dir_.string(), [&](const SimProgress& p) {
            ++calls;
            EXPECT_LE(p.frames_done, p.frames_total);
        });
        progress_calls_ = calls;
    }
    static void TearDownTestSuite() { fs::remove_all(dir_); }
    static SimOptions options_;
    static fs::path dir_;
    static Status status_;
    static int progress_calls_;
};
SimOptions SimDatasetTest::options_;
fs::path SimDatasetTest::dir_;
Status SimDatasetTest::status_;
int SimDatasetTest::progress_calls_ = 0;

TEST_F(SimDatasetTest, WritesKittiLayoutAndReadsBack) {
    ASSERT_TRUE(status_.ok()) << status_.ToString();
    EXPECT_EQ(progress_calls_, 18);
    for (const char* f : {"dataset.json", "poses/00.txt", "poses/00_odom.txt", "poses/02.txt",
                          "sequences/01/calib.txt", "sequences/01/times.txt",
                          "sequences/01/velodyne/000005.bin", "sequences/01/image_2/000005.png"})
        EXPECT_TRUE(fs::exists(dir_ / f)) << f;
    auto ds = Dataset::Open(dir_.string());
    ASSERT_TRUE(ds.ok()) << ds.status().ToString();
    EXPECT_TRUE((*ds)->simulated());
    ASSERT_EQ((*ds)->runs().size(), 3u);
    EXPECT_EQ((*ds)->runs()[1].condition, "snow");
    EXPECT_EQ((*ds)->runs()[1].season, "winter");
    EXPECT_EQ((*ds)->runs()[1].direction, "reverse");
    EXPECT_EQ((*ds)->runs()[2].direction, "forward");
    EXPECT_TRUE((*ds)->runs()[0].has_odometry);
    EXPECT_EQ((*ds)->runs()[0].num_frames, 6);

    auto frame = (*ds)->Load("00", 3);
    ASSERT_TRUE(frame.ok()) << frame.status().ToString();
    EXPECT_EQ(frame->image.cols, 160);
    EXPECT_EQ(frame->image.rows, 120);
    EXPECT_EQ(frame->image.type(), CV_8UC3);
    EXPECT_GT(frame->cloud.size(), 1000u);
    ASSERT_TRUE(frame->T_world_lidar_odom.has_value());
    EXPECT_EQ(frame->stamp, (*ds)->Stamps("00")[3]);
    EXPECT_GT(frame->stamp, 0);

    // Calibration read back = the rig (inverse(T_cam2_cam0 * Tr)); intrinsics = the model.
    EXPECT_TRUE(frame->T_lidar_camera.isApprox(options_.rig.T_lidar_camera(), 1e-7));
    EXPECT_TRUE(frame->intrinsics.K.isApprox(options_.rig.camera.Intrinsics().K, 1e-7));

    // Poses read back = the simulator's ground truth (9 significant digits in the files).
    SimOptions o = options_;
    o.world.route_length_m = EffectiveRouteLength(options_);
    const auto world = World::Build(o.world);
    const RunTrajectory truth = PlanRun(world->town(), o.trajectory, 0, false);
    for (int i = 0; i < 6; ++i) {
        const auto& T = (*ds)->PosesWorldLidar("00")[i];
        EXPECT_LT((T.translation() - truth.T_world_lidar[i].translation()).norm(), 1e-5);
        EXPECT_TRUE(T.linear().isApprox(truth.T_world_lidar[i].linear(), 1e-6));
    }
    // Points sit in the LiDAR frame: mostly ground about 1.73 m below the sensor nearby.
    int near_ground = 0;
    for (const auto& p : frame->cloud)
        near_ground += std::hypot(p.x, p.y) < 8.0 && std::abs(p.z + 1.73) < 0.2;
    EXPECT_GT(near_ground, 100);
}

TEST_F(SimDatasetTest, SamePlaceInTwoRunsHasAgreeingPoses) {
    ASSERT_TRUE(status_.ok());
    auto ds = Dataset::Open(dir_.string()).value();
    const auto& a = ds->PosesWorldLidar("00");
    const auto& c = ds->PosesWorldLidar("02");  // forward as well
    for (const auto& Ta : a) {
        double best = 1e9;
        for (const auto& Tc : c)
            best = std::min(best, (Ta.translation() - Tc.translation()).norm());
        EXPECT_LT(best, 2.0);  // lane offsets differ by < 0.8 m, frames ~2 m apart
    }
    // The reverse run starts at the same place heading the other way.
    const auto& b = ds->PosesWorldLidar("01");
    EXPECT_LT((a[0].translation() - b[0].translation()).head<2>().norm(), 8.0);
    EXPECT_LT(a[0].linear().col(0).dot(b[0].linear().col(0)), 0.0);
}

TEST_F(SimDatasetTest, SameOptionsGiveByteIdenticalFiles) {
    ASSERT_TRUE(status_.ok());
    const fs::path other = TempDir("b");
    ASSERT_TRUE(WriteSimDataset(options_, other.string()).ok());
    int files = 0;
    for (const auto& e : fs::recursive_directory_iterator(dir_)) {
        if (!e.is_regular_file()) continue;
        const fs::path rel = fs::relative(e.path(), dir_);
        ASSERT_TRUE(fs::exists(other / rel)) << rel;
        EXPECT_EQ(ReadAll(e.path()), ReadAll(other / rel)) << rel;
        ++files;
    }
    EXPECT_EQ(files, 1 + 6 + 3 * (2 + 12));
    fs::remove_all(other);
}

TEST(SimDatasetOptions, InvalidOptionsAreRejected) {
    SimOptions o = SmallTestOptions();
    o.conditions.clear();
    EXPECT_FALSE(WriteSimDataset(o, TempDir("c").string()).ok());
    o = SmallTestOptions();
    o.trajectory.frame_spacing_m = 0.0;
    EXPECT_FALSE(WriteSimDataset(o, TempDir("c").string()).ok());
    o = SmallTestOptions();
    o.traffic.density = -1;
    EXPECT_FALSE(WriteSimDataset(o, TempDir("c").string()).ok());
}

}  // namespace
}  // namespace coral::sim
