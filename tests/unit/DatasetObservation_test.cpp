// ObservationFromDataset: the same observation as feeding the builder by hand, on a small
// simulated dataset; input errors; and the real-data shape on a KITTI-layout HDL-64 fixture
// made here (velodyne .bin, calib.txt, times.txt, poses in KITTI's y-down camera world).
#include "common/elevation/DatasetObservation.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <random>

#include "tests/unit/SyntheticStreet.hpp"
#include "tools/sim/SimDataset.hpp"

namespace coral {
namespace {

namespace fs = std::filesystem;

fs::path TempDir(const std::string& name) {
    const fs::path p =
        fs::temp_directory_path() / ("coral_" + name + "_" + std::to_string(::getpid()));
    fs::remove_all(p);
    fs::create_directories(p);
    return p;
}

class SimulatedDataset : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        root_ = new fs::path(TempDir("elev_sim"));
        ASSERT_TRUE(sim::WriteSimDataset(sim::SmallTestOptions(), root_->string()).ok());
        dataset_ = Dataset::Open(root_->string()).value();
    }
    static void TearDownTestSuite() {
        dataset_.reset();
        fs::remove_all(*root_);
        delete root_;
    }
    static fs::path* root_;
    static std::shared_ptr<Dataset> dataset_;
};
fs::path* SimulatedDataset::root_ = nullptr;
std::shared_ptr<Dataset> SimulatedDataset::dataset_;

TEST_F(SimulatedDataset, SameAsFeedingTheBuilderByHand) {
    const ObservationConfig config;
    auto obs = ObservationFromDataset(*dataset_, "00", 5, 3, config);
    ASSERT_TRUE(obs.ok()) << obs.status().ToString();
    EXPECT_EQ(obs->image.cols, 160);
    EXPECT_EQ(obs->image.rows, 120);
    EXPECT_GT(obs->projection.NumValid(), 100);

    ObservationBuilder b(config);
    for (int i = 3; i <= 5; ++i) {
        Frame f = dataset_->Load("00", i).value();
        ASSERT_TRUE(b.AddScan(f.cloud, f.T_world_lidar, f.stamp).ok());
        if (i == 5) {
            ASSERT_TRUE(b.SetCamera(f.image, f.intrinsics, f.T_lidar_camera, f.stamp).ok());
        }
    }
    const PlaceObservation hand = b.Build().value();
    EXPECT_EQ(cv::norm(hand.elevation.grey, obs->elevation.grey, cv::NORM_INF), 0.0);
    EXPECT_EQ(hand.projection.grid_xy, obs->projection.grid_xy);
    EXPECT_TRUE(obs->T_world_lidar.isApprox(dataset_->PosesWorldLidar("00")[5]));
    EXPECT_EQ(obs->stamp, dataset_->Load("00", 5, kFramePoses)->stamp);

    // Odometry poses: also fine; the first frame of a run has the true pose.
    DatasetObservationOptions odo;
    odo.accumulate_scans = 1;
    odo.use_odometry = true;
    auto first = ObservationFromDataset(*dataset_, "01", 0, odo, config);
    ASSERT_TRUE(first.ok()) << first.status().ToString();
    EXPECT_TRUE(first->T_world_lidar.isApprox(dataset_->PosesWorldLidar("01")[0], 1e-6));
}

TEST_F(SimulatedDataset, ErrorsSayWhat) {
    const ObservationConfig config;
    auto r = ObservationFromDataset(*dataset_, "07", 0, 1, config);
    EXPECT_EQ(r.status().code(), StatusCode::kNotFound);
    r = ObservationFromDataset(*dataset_, "00", 6, 1, config);
    EXPECT_EQ(r.status().code(), StatusCode::kBadInput);
    EXPECT_NE(r.status().message().find("6 frames"), std::string::npos) << r.status().message();
    r = ObservationFromDataset(*dataset_, "00", 2, 0, config);
    EXPECT_EQ(r.status().code(), StatusCode::kBadInput);
    // Accumulating more scans than exist before the frame starts at frame 0.
    EXPECT_TRUE(ObservationFromDataset(*dataset_, "00", 2, 50, config).ok());
    // A missing image: no camera unless required.
    fs::remove(*root_ / "sequences/00/image_2/000004.png");
    auto no_cam = ObservationFromDataset(*dataset_, "00", 4, 2, config);
    ASSERT_TRUE(no_cam.ok());
    EXPECT_TRUE(no_cam->image.empty());
    DatasetObservationOptions strict;
    strict.require_image = true;
    EXPECT_EQ(ObservationFromDataset(*dataset_, "00", 4, strict, config).status().code(),
              StatusCode::kNotFound);
}

// HDL-64E: upper block +2 .. -8.33 deg in 1/3 deg, lower block -8.83 .. -24.33 deg in 1/2 deg;
// 2083 azimuth steps; sensor 1.73 m above a flat road with two cars, a wall and a pole.
LidarCloud Hdl64Scan(const testing::Scene& scene) {
    const Eigen::Isometry3d T = testing::StreetPose(scene, 0, 0);
    std::mt19937 rng(3);
    std::normal_distribution<double> noise(0.0, 0.015);
    LidarCloud cloud;
    for (int b = 0; b < 64; ++b) {
        const double el = (b < 32 ? 2.0 - b / 3.0 : -8.83 - (b - 32) * 0.5) * M_PI / 180;
        for (int a = 0; a < 2083; ++a) {
            const double az = a * 2 * M_PI / 2083;
            const Eigen::Vector3d d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az),
                                    std::sin(el));
            int id;
            const double t = scene.Cast(T.translation(), d, id);
            if (!(t < 120.0)) continue;
            const Eigen::Vector3d p = d * (t + noise(rng));
            cloud.push_back({float(p.x()), float(p.y()), float(p.z()), id == 0 ? 0.3f : 0.6f});
        }
    }
    return cloud;
}

TEST(KittiLayout, Hdl64ScanHasAFlatGroundBandAndBrighterObjects) {
    testing::Scene scene;
    scene.slope_x = scene.slope_y = 0.0;
    scene.boxes = {{{8, -3.0, -1}, {12.4, -1.2, 1.45}, 1},
                   {{20, 2.5, -1}, {24.2, 4.3, 1.6}, 2},
                   {{5, 7.0, -1}, {35, 8.0, 3.0}, 3},
                   {{15, -6.1, -1}, {15.3, -5.8, 4.0}, 4}};
    const LidarCloud cloud = Hdl64Scan(scene);
    ASSERT_GT(cloud.size(), 100000u);
    // KITTI layout: velo_to_cam Tr (LiDAR x forward -> camera z), P2 of a 1241 x 376 camera,
    // cam0 pose identity (KITTI's world is cam0 at frame 0: y down, z forward).
    const fs::path root = TempDir("elev_kitti");
    const fs::path seq = root / "sequences" / "00";
    fs::create_directories(seq / "velodyne");
    fs::create_directories(seq / "image_2");
    fs::create_directories(root / "poses");
    std::ofstream(seq / "calib.txt")
        << "P0: 718.856 0 607.1928 0 0 718.856 185.2157 0 0 0 1 0\n"
           "P1: 718.856 0 607.1928 -386.1448 0 718.856 185.2157 0 0 0 1 0\n"
           "P2: 718.856 0 607.1928 45.38225 0 718.856 185.2157 -0.1130887 0 0 1 0.003779761\n"
           "P3: 718.856 0 607.1928 -337.2877 0 718.856 185.2157 2.369057 0 0 1 0.004915215\n"
           "Tr: 0 -1 0 -0.012 0 0 -1 -0.054 1 0 0 -0.292\n";
    std::ofstream(seq / "times.txt") << "0.000000e+00\n";
    std::ofstream(root / "poses" / "00.txt") << "1 0 0 0 0 1 0 0 0 0 1 0\n";
    {
        std::ofstream bin(seq / "velodyne" / "000000.bin", std::ios::binary);
        bin.write(reinterpret_cast<const char*>(cloud.data()), cloud.size() * sizeof(LidarPoint));
    }
    cv::imwrite((seq / "image_2" / "000000.png").string(),
                cv::Mat(376, 1241, CV_8UC3, cv::Scalar(90, 90, 90)));

    auto ds = Dataset::Open(root.string());
    ASSERT_TRUE(ds.ok()) << ds.status().ToString();
    auto obs = ObservationFromDataset(**ds, "00", 0, 1, ObservationConfig{});
    fs::remove_all(root);
    ASSERT_TRUE(obs.ok()) << obs.status().ToString();
    const ElevationImage& img = obs->elevation;
    const ElevationImageConfig& cfg = img.config;
    const int ground_grey = cfg.HeightToGrey(-1.73);  // 14
    int ground = 0, ground_in_band = 0, object = 0, object_brighter = 0;
    for (int r = 0; r < cfg.rows; ++r) {
        for (int c = 0; c < cfg.cols; ++c) {
            if (!img.valid.at<uint8_t>(r, c)) continue;
            const Eigen::Vector2d xy = img.CellCentre(r, c);
            const int g = img.grey.at<uint8_t>(r, c);
            // Cells well inside free road, and cells on an object.
            const double around =
                scene.MaxHeightIn(xy.x() - 0.8, xy.y() - 0.8, xy.x() + 0.8, xy.y() + 0.8);
            const double top =
                scene.MaxHeightIn(xy.x() - 0.25, xy.y() - 0.25, xy.x() + 0.25, xy.y() + 0.25);
            if (around <= 0.0) {
                ++ground;
                ground_in_band += std::abs(g - ground_grey) <= 2;
            } else if (top >= 1.4) {
                ++object;
                object_brighter += g >= ground_grey + 60;
            }
        }
    }
    std::printf(
        "KITTI-layout scan: %zu points; %d ground cells (%d within +-2 grey of %d), "
        "%d object cells (%d at least 60 grey brighter); %d cells in the camera\n",
        cloud.size(), ground, ground_in_band, ground_grey, object, object_brighter,
        obs->projection.NumValid());
    EXPECT_GT(ground, 1500);
    EXPECT_GE(ground_in_band, ground * 97 / 100);
    EXPECT_GT(object, 40);
    EXPECT_GE(object_brighter, object * 9 / 10);
    // The forward window lies in front of the camera: most cells project into the image, the
    // road ahead into its lower half.
    const auto& g = obs->projection;
    const int mid = (59 * 80 + 40) * 2;  // 10.25 m ahead on the road
    ASSERT_TRUE(g.mask[59 * 80 + 40]);
    EXPECT_GT(g.grid_xy[mid + 1], 0.0f);
    EXPECT_NEAR(g.grid_xy[mid], 0.0f, 0.1f);
}

}  // namespace
}  // namespace coral
