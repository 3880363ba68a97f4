// ElevationImage: window geometry, grey scaling, the gravity-aligned heading frame and the 3x3
// mean fill. (The image of a real-layout KITTI scan: DatasetObservation_test.)
#include "common/elevation/ElevationImage.hpp"

#include <gtest/gtest.h>

#include "common/elevation/ElevationMap.hpp"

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
        map.Integrate(LidarCloud{{float(p_lidar.x()), float(p_lidar.y()), float(p_lidar.z()), 0.f}},
                      T, 1)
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
        map.Integrate(LidarCloud{{10.25f, -0.25f, -1.0f, 0.f}, {9.25f, -0.25f, -0.5f, 0.f}}, I, 1)
            .ok());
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

TEST(ElevationImage, CoarseWindowCellTakesTheHighestMapCellItCovers) {
    // Window cells of 1 m over a 0.5 m map: window cell (69, 40) spans x 10..11 m, y -1..0 m,
    // i.e. 2 x 2 map cells. Two of them hold returns (-1.0 m and -0.5 m below the LiDAR).
    ElevationMap map(NoRayConfig());
    const Eigen::Isometry3d I = Eigen::Isometry3d::Identity();
    ASSERT_TRUE(
        map.Integrate(LidarCloud{{10.25f, -0.25f, -1.0f, 0.f}, {10.75f, -0.75f, -0.5f, 0.f}}, I, 1)
            .ok());
    ElevationImageConfig cfg;
    cfg.cell_size_m = 1.0;
    cfg.fill_unobserved = false;
    const ElevationImage img = BuildElevationImage(map, I, cfg);
    EXPECT_EQ(cv::countNonZero(img.valid), 1);
    EXPECT_EQ(img.valid.at<uint8_t>(69, 40), 255);
    EXPECT_NEAR(img.height_m.at<float>(69, 40), -0.5, 1e-4);
    // The same returns in a 0.5 m window stay two cells.
    cfg.cell_size_m = 0.5;
    EXPECT_EQ(cv::countNonZero(BuildElevationImage(map, I, cfg).valid), 2);
}

}  // namespace
}  // namespace coral
