// Reader round trip on a hand-made KITTI odometry fixture (real KITTI calibration numbers) and
// errors that name the file and line.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "common/dataset/Dataset.hpp"
#include "common/dataset/KittiFiles.hpp"

namespace fs = std::filesystem;

namespace {

// KITTI odometry sequence 00 calibration (calib.txt).
const char* kCalib =
    "P0: 7.188560000000e+02 0.000000000000e+00 6.071928000000e+02 0.000000000000e+00 "
    "0.000000000000e+00 7.188560000000e+02 1.852157000000e+02 0.000000000000e+00 "
    "0.000000000000e+00 "
    "0.000000000000e+00 1.000000000000e+00 0.000000000000e+00\n"
    "P1: 7.188560000000e+02 0.000000000000e+00 6.071928000000e+02 -3.861448000000e+02 "
    "0.000000000000e+00 7.188560000000e+02 1.852157000000e+02 0.000000000000e+00 "
    "0.000000000000e+00 "
    "0.000000000000e+00 1.000000000000e+00 0.000000000000e+00\n"
    "P2: 7.188560000000e+02 0.000000000000e+00 6.071928000000e+02 4.538225000000e+01 "
    "0.000000000000e+00 7.188560000000e+02 1.852157000000e+02 -1.130887000000e-01 "
    "0.000000000000e+00 "
    "0.000000000000e+00 1.000000000000e+00 3.779761000000e-03\n"
    "P3: 7.188560000000e+02 0.000000000000e+00 6.071928000000e+02 -3.372877000000e+02 "
    "0.000000000000e+00 7.188560000000e+02 1.852157000000e+02 2.369057000000e+00 "
    "0.000000000000e+00 "
    "0.000000000000e+00 1.000000000000e+00 4.915215000000e-03\n"
    "Tr: 4.276802385584e-04 -9.999672484946e-01 -8.084491683471e-03 -1.198459927713e-02 "
    "-7.210626507497e-03 8.081198471645e-03 -9.999413164504e-01 -5.403984729748e-02 "
    "9.999738645903e-01 4.859485810390e-04 -7.206933692422e-03 -2.921968648686e-01\n";

class KittiFixture : public ::testing::Test {
  protected:
    void SetUp() override {
        root_ =
            fs::temp_directory_path() /
            ("coral_kitti_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
             "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
        fs::remove_all(root_);
        const fs::path seq = root_ / "sequences" / "00";
        fs::create_directories(seq / "velodyne");
        fs::create_directories(seq / "image_2");
        fs::create_directories(root_ / "poses");
        fs::create_directories(root_ / "sequences" / "11");  // test sequence: no poses, skipped
        Write(seq / "calib.txt", kCalib);
        Write(seq / "times.txt", "0.000000e+00\n1.037359e-01\n2.073424e-01\n");
        // cam0 poses: identity, 1 m forward (cam z), then turned 90 deg about cam y.
        Write(root_ / "poses" / "00.txt",
              "1 0 0 0 0 1 0 0 0 0 1 0\n"
              "1 0 0 0 0 1 0 0 0 0 1 1\n"
              "0 0 1 0.5 0 1 0 0 -1 0 0 2\n");
        for (int i = 0; i < 3; ++i) {
            coral::LidarCloud cloud;
            for (int k = 0; k < 5 + i; ++k)
                cloud.push_back({float(k), float(-k), 0.5f * k, 0.1f * k});
            ASSERT_TRUE(
                coral::kitti::WriteVelodyne(
                    (seq / "velodyne" / (coral::kitti::FrameStem(i) + ".bin")).string(), cloud)
                    .ok());
            cv::Mat img(37, 124, CV_8UC3, cv::Scalar(10 * i, 20, 30));
            ASSERT_TRUE(cv::imwrite(
                (seq / "image_2" / (coral::kitti::FrameStem(i) + ".png")).string(), img));
        }
    }
    void TearDown() override { fs::remove_all(root_); }
    static void Write(const fs::path& p, const std::string& text) {
        std::ofstream f(p);
        f << text;
    }
    fs::path root_;
};

TEST_F(KittiFixture, ReadsRunsPosesCalibrationAndFrames) {
    auto ds = coral::Dataset::Open(root_.string());
    ASSERT_TRUE(ds.ok()) << ds.status().ToString();
    EXPECT_FALSE((*ds)->simulated());
    ASSERT_EQ((*ds)->runs().size(), 1u);
    const auto& run = (*ds)->runs()[0];
    EXPECT_EQ(run.name, "00");
    EXPECT_EQ(run.condition, "unknown");
    EXPECT_EQ(run.num_frames, 3);
    EXPECT_FALSE(run.has_odometry);

    auto calib = coral::kitti::ReadCalib((root_ / "sequences/00/calib.txt").string());
    ASSERT_TRUE(calib.ok());
    const Eigen::Isometry3d Tr = calib->T_cam0_lidar;
    // Baseline of image_2: K^-1 * P2.col(3), about 6 cm to the left of cam0.
    EXPECT_NEAR(calib->T_cam2_cam0().translation().x(), 0.0599, 2e-3);

    auto f2 = (*ds)->Load("00", 2);
    ASSERT_TRUE(f2.ok()) << f2.status().ToString();
    Eigen::Isometry3d T_world_cam0 = Eigen::Isometry3d::Identity();
    T_world_cam0.linear() << 0, 0, 1, 0, 1, 0, -1, 0, 0;
    T_world_cam0.translation() << 0.5, 0, 2;
    // KITTI's cam0 world (y down) is levelled: turned by the first LiDAR pose's rotation.
    Eigen::Isometry3d T_level_world = Eigen::Isometry3d::Identity();
    T_level_world.linear() = Tr.linear().transpose();
    EXPECT_TRUE(f2->T_world_lidar.isApprox(T_level_world * T_world_cam0 * Tr, 1e-9));
    EXPECT_TRUE(f2->T_lidar_camera.isApprox((calib->T_cam2_cam0() * Tr).inverse(), 1e-9));
    EXPECT_EQ(f2->stamp, 207342400);
    ASSERT_EQ(f2->cloud.size(), 7u);
    EXPECT_FLOAT_EQ(f2->cloud[3].y, -3.f);
    EXPECT_FLOAT_EQ(f2->cloud[3].intensity, 0.3f);
    ASSERT_EQ(f2->image.type(), CV_8UC3);
    EXPECT_EQ(f2->image.cols, 124);
    EXPECT_EQ(f2->intrinsics.width, 124);
    EXPECT_EQ(f2->intrinsics.height, 37);
    EXPECT_DOUBLE_EQ(f2->intrinsics.K(0, 0), 718.856);
    EXPECT_DOUBLE_EQ(f2->intrinsics.K(1, 2), 185.2157);

    // Poses only, without reading files.
    auto f0 = (*ds)->Load("00", 0, coral::kFramePoses);
    ASSERT_TRUE(f0.ok());
    EXPECT_TRUE(f0->cloud.empty());
    EXPECT_TRUE(f0->image.empty());
    EXPECT_EQ(f0->intrinsics.width, 124);  // from the PNG header
    EXPECT_EQ((*ds)->PosesWorldLidar("00").size(), 3u);
    EXPECT_TRUE((*ds)->PosesWorldLidar("00")[1].isApprox(
        T_level_world * (Eigen::Translation3d(0, 0, 1) * Tr), 1e-9));
    // Level: the first LiDAR frame has the world's axes, and driving 1 m along cam0's z (KITTI's
    // forward) is 1 m along the LiDAR's forward x, at the same height.
    EXPECT_TRUE(
        (*ds)->PosesWorldLidar("00")[0].linear().isApprox(Eigen::Matrix3d::Identity(), 1e-9));
    const Eigen::Vector3d step = (*ds)->PosesWorldLidar("00")[1].translation() -
                                 (*ds)->PosesWorldLidar("00")[0].translation();
    EXPECT_NEAR(step.head<2>().norm(), 1.0, 1e-2);
    EXPECT_NEAR(step.z(), 0.0, 1e-2);
    EXPECT_TRUE((*ds)->PosesWorldLidarOdom("00").empty());
    EXPECT_FALSE((*ds)->Load("00", 3).ok());
    EXPECT_FALSE((*ds)->Load("01", 0).ok());
}

TEST_F(KittiFixture, MalformedPoseLineNamesFileAndLine) {
    Write(root_ / "poses" / "00.txt", "1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 0 0 1 0 0 0 0 1\n");
    auto ds = coral::Dataset::Open(root_.string());
    ASSERT_FALSE(ds.ok());
    EXPECT_NE(ds.status().message().find("00.txt:2:"), std::string::npos) << ds.status().message();
}

TEST_F(KittiFixture, MalformedCalibNamesFileAndLine) {
    Write(root_ / "sequences" / "00" / "calib.txt", "P2: 1 2 3\nTr: 1 0 0 0 0 1 0 0 0 0 1 0\n");
    auto ds = coral::Dataset::Open(root_.string());
    ASSERT_FALSE(ds.ok());
    EXPECT_NE(ds.status().message().find("calib.txt:1:"), std::string::npos)
        << ds.status().message();
    Write(root_ / "sequences" / "00" / "calib.txt", "P2: 1 0 0 0 0 1 0 0 0 0 1 0\n");
    ds = coral::Dataset::Open(root_.string());
    ASSERT_FALSE(ds.ok());
    EXPECT_NE(ds.status().message().find("Tr:"), std::string::npos);
}

TEST_F(KittiFixture, MissingFilesAreErrors) {
    fs::remove(root_ / "sequences" / "00" / "times.txt");
    auto ds = coral::Dataset::Open(root_.string());
    ASSERT_FALSE(ds.ok());
    EXPECT_NE(ds.status().message().find("times.txt"), std::string::npos);
    Write(root_ / "sequences" / "00" / "times.txt", "0\n0.1\n");  // one short
    ds = coral::Dataset::Open(root_.string());
    ASSERT_FALSE(ds.ok());
    EXPECT_NE(ds.status().message().find("2 timestamps"), std::string::npos);
    Write(root_ / "sequences" / "00" / "times.txt", "0\nabc\n0.2\n");
    ds = coral::Dataset::Open(root_.string());
    ASSERT_FALSE(ds.ok());
    EXPECT_NE(ds.status().message().find("times.txt:2:"), std::string::npos);
}

TEST_F(KittiFixture, BrokenFrameFilesAreErrors) {
    Write(root_ / "sequences" / "00" / "velodyne" / "000001.bin", "12345");
    fs::remove(root_ / "sequences" / "00" / "image_2" / "000002.png");
    auto ds = coral::Dataset::Open(root_.string());
    ASSERT_TRUE(ds.ok());
    auto f1 = (*ds)->Load("00", 1, coral::kFrameCloud);
    ASSERT_FALSE(f1.ok());
    EXPECT_NE(f1.status().message().find("000001.bin"), std::string::npos);
    auto f2 = (*ds)->Load("00", 2, coral::kFrameImage);
    ASSERT_FALSE(f2.ok());
    EXPECT_NE(f2.status().message().find("000002.png"), std::string::npos);
    EXPECT_TRUE((*ds)->Load("00", 2, coral::kFrameCloud).ok());
}

TEST_F(KittiFixture, DatasetJsonListsRunsAndRejectsBadJson) {
    Write(
        root_ / "dataset.json",
        R"({"format": "coral-sim", "runs": [{"name": "00", "condition": "night", "direction": "reverse"}]})");
    auto ds = coral::Dataset::Open(root_.string());
    ASSERT_TRUE(ds.ok()) << ds.status().ToString();
    EXPECT_TRUE((*ds)->simulated());
    EXPECT_EQ((*ds)->runs()[0].condition, "night");
    EXPECT_EQ((*ds)->runs()[0].direction, "reverse");

    Write(root_ / "dataset.json", "{\n  \"runs\": [\n    {\"name\": \"00\",}\n  ]\n}\n");
    ds = coral::Dataset::Open(root_.string());
    ASSERT_FALSE(ds.ok());
    EXPECT_NE(ds.status().message().find("line 3"), std::string::npos) << ds.status().message();

    Write(root_ / "dataset.json", R"({"runs": [{"name": "07"}]})");
    ds = coral::Dataset::Open(root_.string());
    ASSERT_FALSE(ds.ok());
    EXPECT_NE(ds.status().message().find("calib.txt"), std::string::npos);
}

TEST(DatasetOpen, MissingDirectory) {
    auto ds = coral::Dataset::Open("/nonexistent/coral/dataset");
    ASSERT_FALSE(ds.ok());
    EXPECT_NE(ds.status().message().find("/nonexistent/coral/dataset"), std::string::npos);
}

}  // namespace
