// Projection: hand-computed pixels for a forward camera facing the ground plane and a box and
// for a camera looking down at a plane; nothing behind the camera or outside the image is used;
// the grid follows grid_sample's align_corners = false convention.
#include "common/elevation/Projection.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/unit/SyntheticStreet.hpp"

namespace coral {
namespace {

CameraIntrinsics Camera(double f) { return testing::TestCamera(f); }
using testing::ForwardCamera;

// A hand-made elevation image: every cell valid at `ground`, T_lidar_window = identity.
ElevationImage FlatImage(bool forward, float ground) {
    ElevationImage img;
    img.config.forward = forward;
    const int n = img.config.rows;
    img.height_m = cv::Mat(n, n, CV_32FC1, cv::Scalar(ground));
    img.valid = cv::Mat(n, n, CV_8UC1, cv::Scalar(255));
    img.grey = cv::Mat(n, n, CV_8UC1, cv::Scalar(img.config.HeightToGrey(ground)));
    return img;
}

Eigen::Vector2f GridAt(const ProjectionGrid& g, int r, int c) {
    const size_t i = static_cast<size_t>(r) * g.cols + c;
    return {g.grid_xy[2 * i], g.grid_xy[2 * i + 1]};
}

TEST(Projection, ForwardCameraOnGroundPlaneAndBox) {
    ElevationImage img = FlatImage(true, -1.73f);
    // A 1.5 m box (top at -0.23 m relative to the LiDAR) over rows 66..71, columns 42..45.
    for (int r = 66; r < 72; ++r)
        for (int c = 42; c < 46; ++c) img.height_m.at<float>(r, c) = -0.23f;
    const ProjectionGrid g = ComputeProjection(img, Camera(500), ForwardCamera());
    ASSERT_EQ(g.rows, 80);
    ASSERT_EQ(g.cols, 80);
    ASSERT_EQ(g.grid_xy.size(), 2u * 80 * 80);
    // Ground cell (59, 40): window (10.25, -0.25, -1.73) -> camera (0.25, 1.63, 9.95)
    // -> u = 500 * 0.25 / 9.95 + 319.5 = 332.0628, v = 500 * 1.63 / 9.95 + 239.5 = 321.4095
    // -> grid ((2u + 1) / 640 - 1, (2v + 1) / 480 - 1).
    ASSERT_TRUE(g.mask[59 * 80 + 40]);
    EXPECT_NEAR(GridAt(g, 59, 40).x(), 0.039258793969849215, 1e-6);
    EXPECT_NEAR(GridAt(g, 59, 40).y(), 0.3412897822445562, 1e-6);
    // Box cell (69, 44): window (5.25, -2.25, -0.23) -> camera (2.25, 0.13, 4.95)
    // -> u = 546.7727, v = 252.6313.
    ASSERT_TRUE(g.mask[69 * 80 + 44]);
    EXPECT_NEAR(GridAt(g, 69, 44).x(), 0.7102272727272727, 1e-6);
    EXPECT_NEAR(GridAt(g, 69, 44).y(), 0.054713804713804715, 1e-6);
    // The pixel itself from ProjectToPixel.
    Eigen::Vector2d uv;
    ASSERT_TRUE(ProjectToPixel({2.25, 0.13, 4.95}, Camera(500), uv));
    EXPECT_NEAR(uv.x(), 546.7727272727273, 1e-9);
    EXPECT_NEAR(uv.y(), 252.63131313131314, 1e-9);
    // Far-left cells fall outside the 640 px image: masked and parked at (-2, -2).
    EXPECT_FALSE(g.mask[79 * 80 + 0]);
    EXPECT_EQ(GridAt(g, 79, 0), Eigen::Vector2f(-2.f, -2.f));
}

TEST(Projection, DownwardCameraSeesThePlaneAsAScaledGrid) {
    // Camera 10 m above the LiDAR looking straight down, image up = forward:
    // camera x = -y_lidar, y = -x_lidar, z = -z_lidar. For a cell at (x, y, 0):
    // u = 50 * (-y) / 10 + 319.5, v = 50 * (-x) / 10 + 239.5.
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() << 0, -1, 0, -1, 0, 0, 0, 0, -1;
    T.translation() << 0, 0, 10;
    const ElevationImage img = FlatImage(false, 0.f);
    const ProjectionGrid g = ComputeProjection(img, Camera(50), T);
    EXPECT_EQ(g.NumValid(), 80 * 80);
    for (int r = 0; r < 80; r += 7) {
        for (int c = 0; c < 80; c += 5) {
            const Eigen::Vector2d xy = img.CellCentre(r, c);
            const double u = -5.0 * xy.y() + 319.5, v = -5.0 * xy.x() + 239.5;
            EXPECT_NEAR(GridAt(g, r, c).x(), (2 * u + 1) / 640 - 1, 1e-6);
            EXPECT_NEAR(GridAt(g, r, c).y(), (2 * v + 1) / 480 - 1, 1e-6);
        }
    }
}

TEST(Projection, NoCellBehindTheCameraIsUsed) {
    // Centred window: half the cells lie behind the forward camera (0.3 m ahead of the LiDAR).
    const ElevationImage img = FlatImage(false, -1.73f);
    const ProjectionGrid g = ComputeProjection(img, Camera(200), ForwardCamera());
    const Eigen::Isometry3d T_camera_lidar = ForwardCamera().inverse();
    int behind = 0, used = 0;
    for (int r = 0; r < 80; ++r) {
        for (int c = 0; c < 80; ++c) {
            const Eigen::Vector2d xy = img.CellCentre(r, c);
            const Eigen::Vector3d p_camera =
                T_camera_lidar * Eigen::Vector3d(xy.x(), xy.y(), -1.73);
            const bool m = g.mask[r * 80 + c];
            used += m;
            if (p_camera.z() <= 0) {
                ++behind;
                EXPECT_FALSE(m) << r << "," << c;
            }
            if (m) {
                EXPECT_GE(std::fabs(GridAt(g, r, c).x()), 0.f);
                EXPECT_LE(std::fabs(GridAt(g, r, c).x()), 1.f);
                EXPECT_LE(std::fabs(GridAt(g, r, c).y()), 1.f);
            }
        }
    }
    EXPECT_EQ(behind, 41 * 80);  // rows 39..79 have x <= 0.25, behind the camera at 0.3
    EXPECT_GT(used, 500);
    // A rear-facing camera sees none of the forward window.
    Eigen::Isometry3d rear = ForwardCamera();
    rear.linear() =
        Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ()).toRotationMatrix() * rear.linear();
    rear.translation() << -0.3, 0, 0;
    EXPECT_EQ(ComputeProjection(FlatImage(true, -1.73f), Camera(200), rear).NumValid(), 0);
}

TEST(Projection, InvalidCellsAndNoCameraAreMasked) {
    ElevationImage img = FlatImage(true, -1.73f);
    img.valid.at<uint8_t>(59, 40) = 0;
    img.height_m.at<float>(59, 41) = std::nanf("");
    const ProjectionGrid g = ComputeProjection(img, Camera(500), ForwardCamera());
    EXPECT_FALSE(g.mask[59 * 80 + 40]);
    EXPECT_FALSE(g.mask[59 * 80 + 41]);
    EXPECT_TRUE(g.mask[59 * 80 + 42]);
    const ProjectionGrid none = ComputeProjection(img, CameraIntrinsics{}, ForwardCamera());
    EXPECT_EQ(none.NumValid(), 0);
    EXPECT_EQ(none.grid_xy.size(), 2u * 80 * 80);
}

TEST(Projection, PixelCentresAndDistortion) {
    // A point on the optical axis lands on the principal point; pixel (0, 0)'s centre is
    // grid -1 + 1 / W (align_corners = false).
    CameraIntrinsics K = Camera(500);
    K.K(0, 2) = 0.0;
    K.K(1, 2) = 0.0;
    ElevationImage img = FlatImage(true, -1.73f);
    Eigen::Isometry3d T = ForwardCamera();
    T.translation() << 0.0, 0.0, 0.0;
    // Cell (59, 40) at (10.25, -0.25, -1.73): shift the principal point so it maps to (0, 0).
    K.K(0, 2) = -500 * 0.25 / 10.25;
    K.K(1, 2) = -500 * 1.73 / 10.25;
    const ProjectionGrid g = ComputeProjection(img, K, T);
    ASSERT_TRUE(g.mask[59 * 80 + 40]);
    EXPECT_NEAR(GridAt(g, 59, 40).x(), -1.0 + 1.0 / 640, 1e-6);
    EXPECT_NEAR(GridAt(g, 59, 40).y(), -1.0 + 1.0 / 480, 1e-6);
    // plumb_bob k1 = 0.1 at normalised (0.5, 0.25): r^2 = 0.3125, factor 1.03125.
    CameraIntrinsics D = Camera(500);
    D.distortion = {0.1, 0.0, 0.0, 0.0, 0.0};
    Eigen::Vector2d uv;
    ASSERT_TRUE(ProjectToPixel({1.0, 0.5, 2.0}, D, uv));
    EXPECT_NEAR(uv.x(), 577.3125, 1e-9);
    EXPECT_NEAR(uv.y(), 368.40625, 1e-9);
    EXPECT_FALSE(ProjectToPixel({1.0, 0.5, 0.0}, D, uv));
    EXPECT_FALSE(ProjectToPixel({1.0, 0.5, -2.0}, D, uv));
    // rational_polynomial: k4 = 0.2 divides the radial factor by 1 + 0.2 r^2 = 1.0625.
    D.distortion_model = "rational_polynomial";
    D.distortion = {0.1, 0.0, 0.0, 0.0, 0.0, 0.2, 0.0, 0.0};
    ASSERT_TRUE(ProjectToPixel({1.0, 0.5, 2.0}, D, uv));
    EXPECT_NEAR(uv.x(), 319.5 + 500.0 * 0.5 * 1.03125 / 1.0625, 1e-9);
    EXPECT_NEAR(uv.y(), 239.5 + 500.0 * 0.25 * 1.03125 / 1.0625, 1e-9);
}

}  // namespace
}  // namespace coral
