// The simulator as a Dataset rendered on demand (tools/sim/LiveDataset) against the same options
// written by `coral sim` and read back by Dataset::Open: the same runs, the same scan and image
// bytes, and stamps, poses and calibration equal up to the text files' rounding.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>

#include "common/dataset/Dataset.hpp"
#include "tools/sim/LiveDataset.hpp"
#include "tools/sim/SimDataset.hpp"

namespace fs = std::filesystem;

namespace coral::sim {
namespace {

class LiveDatasetTest : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        options_ = new SimOptions(SmallTestOptions());
        options_->trajectory.frames = 5;
        options_->conditions = {ParseCondition("overcast").value(),
                                ParseCondition("snow-winter").value()};
        options_->reverse = true;
        dir_ =
            new fs::path(fs::temp_directory_path() / ("coral_live_" + std::to_string(::getpid())));
        fs::remove_all(*dir_);
        ASSERT_TRUE(WriteSimDataset(*options_, dir_->string()).ok());
        auto disk = Dataset::Open(dir_->string());
        ASSERT_TRUE(disk.ok()) << disk.status().ToString();
        disk_ = new std::shared_ptr<Dataset>(*disk);
        auto live = OpenLiveDataset(*options_);
        ASSERT_TRUE(live.ok()) << live.status().ToString();
        live_ = new std::shared_ptr<Dataset>(*live);
    }
    static void TearDownTestSuite() {
        fs::remove_all(*dir_);
        delete dir_;
        delete options_;
        delete disk_;
        delete live_;
    }
    static SimOptions* options_;
    static fs::path* dir_;
    static std::shared_ptr<Dataset>* disk_;
    static std::shared_ptr<Dataset>* live_;
};
SimOptions* LiveDatasetTest::options_ = nullptr;
fs::path* LiveDatasetTest::dir_ = nullptr;
std::shared_ptr<Dataset>* LiveDatasetTest::disk_ = nullptr;
std::shared_ptr<Dataset>* LiveDatasetTest::live_ = nullptr;

void ExpectNear(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
    EXPECT_LT((a.matrix() - b.matrix()).cwiseAbs().maxCoeff(), 1e-6) << a.matrix() << "\nagainst\n"
                                                                     << b.matrix();
}

// times.txt holds six significant digits.
void ExpectStampsNear(const std::vector<TimestampNs>& a, const std::vector<TimestampNs>& b) {
    ASSERT_EQ(a.size(), b.size());
    for (size_t i = 0; i < a.size(); ++i)
        EXPECT_NEAR(double(a[i]), double(b[i]), 1e-5 * double(a[i]) + 1e3) << "stamp " << i;
}

TEST_F(LiveDatasetTest, RunsStampsAndPosesAreThoseOfTheWrittenDataset) {
    const Dataset& disk = **disk_;
    const Dataset& live = **live_;
    EXPECT_TRUE(live.simulated());
    ASSERT_EQ(live.runs().size(), 2u);
    ASSERT_EQ(disk.runs().size(), 2u);
    for (size_t r = 0; r < 2; ++r) {
        const RunInfo& a = live.runs()[r];
        const RunInfo& b = disk.runs()[r];
        EXPECT_EQ(a.name, b.name);
        EXPECT_EQ(a.condition, b.condition);
        EXPECT_EQ(a.season, b.season);
        EXPECT_EQ(a.direction, b.direction);
        EXPECT_EQ(a.num_frames, b.num_frames);
        EXPECT_EQ(a.has_odometry, b.has_odometry);
        ExpectStampsNear(live.Stamps(a.name), disk.Stamps(b.name));
        ASSERT_EQ(live.PosesWorldLidar(a.name).size(), 5u);
        ASSERT_EQ(live.PosesWorldLidarOdom(a.name).size(), 5u);
        for (int i = 0; i < 5; ++i) {
            ExpectNear(live.PosesWorldLidar(a.name)[i], disk.PosesWorldLidar(b.name)[i]);
            ExpectNear(live.PosesWorldLidarOdom(a.name)[i], disk.PosesWorldLidarOdom(b.name)[i]);
        }
    }
    EXPECT_EQ(live.runs()[1].direction, "reverse");
    EXPECT_EQ(live.runs()[1].season, "winter");
}

TEST_F(LiveDatasetTest, FramesAreTheWrittenScansAndImages) {
    for (const char* run : {"00", "01"}) {
        for (int i : {0, 3}) {
            auto a = (*live_)->Load(run, i);
            auto b = (*disk_)->Load(run, i);
            ASSERT_TRUE(a.ok()) << a.status().ToString();
            ASSERT_TRUE(b.ok()) << b.status().ToString();
            ExpectStampsNear({a->stamp}, {b->stamp});
            ASSERT_FALSE(a->cloud.empty());
            ASSERT_EQ(a->cloud.size(), b->cloud.size());
            EXPECT_EQ(
                std::memcmp(a->cloud.data(), b->cloud.data(), a->cloud.size() * sizeof(LidarPoint)),
                0)
                << "run " << run << " frame " << i;
            ASSERT_EQ(a->image.size(), b->image.size());
            ASSERT_EQ(a->image.type(), b->image.type());
            EXPECT_EQ(cv::norm(a->image, b->image, cv::NORM_INF), 0.0);
            EXPECT_EQ(a->intrinsics.width, b->intrinsics.width);
            EXPECT_EQ(a->intrinsics.height, b->intrinsics.height);
            EXPECT_LT((a->intrinsics.K - b->intrinsics.K).cwiseAbs().maxCoeff(), 1e-6);
            ExpectNear(a->T_lidar_camera, b->T_lidar_camera);
            ExpectNear(a->T_world_lidar, b->T_world_lidar);
            ASSERT_TRUE(a->T_world_lidar_odom.has_value());
        }
    }
    // Parts not asked for are not rendered.
    auto poses_only = (*live_)->Load("00", 2, kFramePoses);
    ASSERT_TRUE(poses_only.ok());
    EXPECT_TRUE(poses_only->cloud.empty());
    EXPECT_TRUE(poses_only->image.empty());
    auto cloud_only = (*live_)->Load("00", 2, kFrameCloud);
    ASSERT_TRUE(cloud_only.ok());
    EXPECT_FALSE(cloud_only->cloud.empty());
    EXPECT_TRUE(cloud_only->image.empty());
}

TEST_F(LiveDatasetTest, UnknownRunsAndFramesAreErrors) {
    EXPECT_EQ((*live_)->Load("07", 0).status().code(), StatusCode::kNotFound);
    EXPECT_EQ((*live_)->Load("00", 5).status().code(), StatusCode::kBadInput);
    EXPECT_EQ((*live_)->Load("00", -1).status().code(), StatusCode::kBadInput);
    EXPECT_FALSE((*live_)->Run("07").ok());
    EXPECT_TRUE((*live_)->PosesWorldLidar("07").empty());
    EXPECT_TRUE((*live_)->Stamps("07").empty());
}

TEST(LiveDatasetOptions, BadOptionsAreRefusedBeforeAnyTownIsBuilt) {
    SimOptions o = SmallTestOptions();
    o.conditions.clear();
    auto none = OpenLiveDataset(o);
    ASSERT_FALSE(none.ok());
    EXPECT_NE(none.status().message().find("no conditions"), std::string::npos);
    o = SmallTestOptions();
    o.trajectory.frames = 0;
    EXPECT_EQ(OpenLiveDataset(o).status().code(), StatusCode::kBadInput);
}

}  // namespace
}  // namespace coral::sim
