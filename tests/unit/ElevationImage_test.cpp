// ElevationImage: window geometry, grey scaling, the gravity-aligned heading frame, the 3x3
// mean fill, and the shape of the image of a KITTI-layout HDL-64 scan made here.
#include "common/elevation/ElevationImage.hpp"

#include <gtest/gtest.h>

#include <unistd.h>
#include <filesystem>
#include <fstream>
#include <random>

#include "common/elevation/ElevationMap.hpp"
#include "tests/unit/SyntheticStreet.hpp"

namespace coral {
namespace {

ElevationMapConfig NoRayConfig() {
    ElevationMapConfig c;
    c.ray_tracing = false;
    return c;
}

TEST(ElevationImage, WindowGeometry) {
    ElevationImageConfig cfg;  // 80 x 80 at 0.5 m, forward
    EXPECT_TRUE(WindowCellCentre(cfg, 0, 0).isApprox(Eigen::Vector2d(39.75, 19.75)));
    EXPECT_TRUE(WindowCellCentre(cfg, 79, 79).isApprox(Eigen::Vector2d(0.25, -19.75)));
    cfg.forward = false;
    EXPECT_TRUE(WindowCellCentre(cfg, 0, 0).isApprox(Eigen::Vector2d(19.75, 19.75)));
    EXPECT_TRUE(WindowCellCentre(cfg, 40, 40).isApprox(Eigen::Vector2d(-0.25, -0.25)));
}

TEST(ElevationImage, GreyScaling) {
    const ElevationImageConfig cfg;  // -2 .. 3.1 m
    EXPECT_EQ(cfg.HeightToGrey(-2.0), 1);
    EXPECT_EQ(cfg.HeightToGrey(3.1), 255);
    EXPECT_EQ(cfg.HeightToGrey(-7.0), 1);
    EXPECT_EQ(cfg.HeightToGrey(9.0), 255);
    EXPECT_EQ(cfg.HeightToGrey(0.55), 128);  // 1 + 254 * 2.55 / 5.1
    EXPECT_NEAR(cfg.GreyToHeight(128), 0.55, 1e-12);
    EXPECT_NEAR(cfg.GreyToHeight(cfg.HeightToGrey(-1.73)), -1.73, 5.1 / 254 / 2 + 1e-9);
}

TEST(ElevationImage, CutInTheGravityAlignedHeadingFrame) {
    // LiDAR at (100, 50, 10), heading world +y (yaw 90 deg), pitched 5 deg and rolled 3 deg:
    // the window must follow the heading only.
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = (Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()) *
                  Eigen::AngleAxisd(0.087, Eigen::Vector3d::UnitY()) *
                  Eigen::AngleAxisd(0.052, Eigen::Vector3d::UnitX()))
                     .toRotationMatrix();
    T.translation() << 100, 50, 10;
    // A return 10.25 m ahead (world +y) and 2.25 m left (world -x), 1 m below the LiDAR.
    const Eigen::Vector3d p_world(100 - 2.25, 50 + 10.25, 9.0);
    const Eigen::Vector3d p_lidar = T.inverse() * p_world;
    ElevationMap map(NoRayConfig());
    ASSERT_TRUE(
        map.Integrate({{float(p_lidar.x()), float(p_lidar.y()), float(p_lidar.z()), 0.f}}, T, 1)
            .ok());
    ElevationImageConfig cfg;
    cfg.fill_unobserved = false;
    const ElevationImage img = BuildElevationImage(map, T, cfg);
    // x = 10.25 -> row 80 - 20.5 - 0.5 = 59; y = 2.25 -> column 40 - 4.5 - 0.5 = 35.
    EXPECT_EQ(cv::countNonZero(img.valid), 1);
    EXPECT_EQ(img.valid.at<uint8_t>(59, 35), 255);
    EXPECT_EQ(img.grey.at<uint8_t>(59, 35), cfg.HeightToGrey(-1.0));
    EXPECT_NEAR(img.height_m.at<float>(59, 35), -1.0, 1e-4);
    EXPECT_TRUE(std::isnan(img.height_m.at<float>(0, 0)));
    // T_lidar_window maps the window point back to the return in the LiDAR frame.
    const Eigen::Vector3d back = img.T_lidar_window * Eigen::Vector3d(10.25, 2.25, -1.0);
    EXPECT_NEAR((back - p_lidar).norm(), 0.0, 1e-6);
}

TEST(ElevationImage, MeanFillFromObservedNeighbours) {
    ElevationMap map(NoRayConfig());
    const Eigen::Isometry3d I = Eigen::Isometry3d::Identity();
    // Two returns: window cells (59, 40) at -1.0 m and (61, 40) at -0.5 m (x = 10.25, 9.25).
    ASSERT_TRUE(
        map.Integrate({{10.25f, -0.25f, -1.0f, 0.f}, {9.25f, -0.25f, -0.5f, 0.f}}, I, 1).ok());
    ElevationImageConfig cfg;
    const ElevationImage img = BuildElevationImage(map, I, cfg);
    EXPECT_EQ(cv::countNonZero(img.valid), 15);  // 2 observed + 13 filled (3x5 block)
    EXPECT_EQ(img.grey.at<uint8_t>(58, 39), cfg.HeightToGrey(-1.0));   // next to the first only
    EXPECT_EQ(img.grey.at<uint8_t>(60, 40), cfg.HeightToGrey(-0.75));  // between both: mean
    EXPECT_NEAR(img.height_m.at<float>(60, 41), -0.75, 1e-5);
    EXPECT_EQ(img.grey.at<uint8_t>(57, 40), 0);  // two cells away: still unobserved
    EXPECT_EQ(img.valid.at<uint8_t>(57, 40), 0);
    cfg.fill_unobserved = false;
    EXPECT_EQ(cv::countNonZero(BuildElevationImage(map, I, cfg).valid), 2);
}

// Writes a KITTI odometry velodyne file (float32 x y z reflectance) and reads it back.
void WriteBin(const std::string& path, const LidarCloud& cloud) {
    std::ofstream out(path, std::ios::binary);
    out.write(reinterpret_cast<const char*>(cloud.data()), cloud.size() * sizeof(LidarPoint));
}
LidarCloud ReadBin(const std::string& path) {
    std::ifstream in(path, std::ios::binary | std::ios::ate);
    LidarCloud cloud(static_cast<size_t>(in.tellg()) / sizeof(LidarPoint));
    in.seekg(0);
    in.read(reinterpret_cast<char*>(cloud.data()), cloud.size() * sizeof(LidarPoint));
    return cloud;
}

TEST(ElevationImage, KittiLayoutHdl64ScanHasAFlatGroundBandAndBrighterObjects) {
    // HDL-64E: upper block +2 .. -8.33 deg in 1/3 deg, lower block -8.83 .. -24.33 deg in 1/2
    // deg; 0.17 deg azimuth steps; sensor 1.73 m above a flat road; two cars, a wall, a pole.
    testing::Scene scene;
    scene.slope_x = scene.slope_y = 0.0;
    scene.boxes = {{{8, -3.0, -1}, {12.4, -1.2, 1.45}, 1},
                   {{20, 2.5, -1}, {24.2, 4.3, 1.6}, 2},
                   {{5, 7.0, -1}, {35, 8.0, 3.0}, 3},
                   {{15, -6.1, -1}, {15.3, -5.8, 4.0}, 4}};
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
    ASSERT_GT(cloud.size(), 100000u);
    const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                      ("coral_kitti_fixture_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir / "sequences/00/velodyne");
    const std::string file = (dir / "sequences/00/velodyne/000000.bin").string();
    WriteBin(file, cloud);
    const LidarCloud read = ReadBin(file);
    std::filesystem::remove_all(dir);
    ASSERT_EQ(read.size(), cloud.size());

    ElevationMap map{ElevationMapConfig{}};
    ASSERT_TRUE(map.Integrate(read, Eigen::Isometry3d::Identity(), 1).ok());
    ElevationImageConfig cfg;
    const ElevationImage img = BuildElevationImage(map, Eigen::Isometry3d::Identity(), cfg);
    const int ground_grey = cfg.HeightToGrey(-1.73);  // 14
    int ground = 0, ground_in_band = 0, object = 0, object_brighter = 0;
    for (int r = 0; r < cfg.rows; ++r) {
        for (int c = 0; c < cfg.cols; ++c) {
            if (!img.valid.at<uint8_t>(r, c)) continue;
            const Eigen::Vector2d xy = img.CellCentre(r, c);
            const double h = 0.25;
            const double top = scene.MaxHeightIn(xy.x() - h, xy.y() - h, xy.x() + h, xy.y() + h);
            const int g = img.grey.at<uint8_t>(r, c);
            // Cells well inside free road / well on an object (not straddling an edge).
            const double around =
                scene.MaxHeightIn(xy.x() - 0.8, xy.y() - 0.8, xy.x() + 0.8, xy.y() + 0.8);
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
        "%d object cells (%d at least 60 grey brighter)\n",
        read.size(), ground, ground_in_band, ground_grey, object, object_brighter);
    EXPECT_GT(ground, 1500);
    EXPECT_GE(ground_in_band, ground * 97 / 100);
    EXPECT_GT(object, 40);
    EXPECT_GE(object_brighter, object * 9 / 10);
}

}  // namespace
}  // namespace coral
