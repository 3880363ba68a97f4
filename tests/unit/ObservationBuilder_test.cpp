// ObservationBuilder: the single path from scans + camera to a PlaceObservation.
#include "common/elevation/ObservationBuilder.hpp"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>
#include <random>

#include "tests/unit/SyntheticStreet.hpp"

namespace coral {
namespace {

CameraIntrinsics Camera() { return testing::TestCamera(400); }
using testing::ForwardCamera;

TEST(ObservationBuilder, NotReadyBeforeTheFirstScan) {
    ObservationBuilder b{ObservationConfig{}};
    auto r = b.Build();
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.status().code(), StatusCode::kNotReady);
}

TEST(ObservationBuilder, BuildsImageCameraAndGridFromTheSameState) {
    ObservationBuilder b{ObservationConfig{}};
    const testing::Scene scene = testing::MakeStreet();
    testing::LidarModel lidar;
    lidar.azimuth_steps = 600;
    std::mt19937 rng(5);
    Eigen::Isometry3d T;
    for (int k = 0; k < 3; ++k) {
        T = testing::StreetPose(scene, 1.0 * k, 0.0, 0.02 * k);
        ASSERT_TRUE(b.AddScan(testing::ScanScene(scene, T, lidar, rng).cloud, T, 100 + k).ok());
    }
    const cv::Mat image(480, 640, CV_8UC3, cv::Scalar(10, 20, 30));
    ASSERT_TRUE(b.SetCamera(image, Camera(), ForwardCamera(), 102).ok());
    auto obs = b.Build();
    ASSERT_TRUE(obs.ok()) << obs.status().ToString();
    EXPECT_EQ(obs->stamp, 102);
    EXPECT_TRUE(obs->T_world_lidar.isApprox(T));
    EXPECT_EQ(obs->elevation.grey.rows, 80);
    EXPECT_EQ(obs->elevation.grey.cols, 80);
    EXPECT_EQ(obs->image.data, image.data);  // shared, not copied
    EXPECT_EQ(obs->projection.rows, 80);
    EXPECT_GT(obs->projection.NumValid(), 300);
    // Same as building the parts by hand from the builder's map.
    const ElevationImage img = BuildElevationImage(b.map(), T, b.config().image);
    EXPECT_EQ(cv::norm(img.grey, obs->elevation.grey, cv::NORM_INF), 0.0);
    const ProjectionGrid g = ComputeProjection(img, Camera(), ForwardCamera());
    EXPECT_EQ(g.grid_xy, obs->projection.grid_xy);
    EXPECT_EQ(g.mask, obs->projection.mask);
    // Without a camera: image empty, everything masked.
    b.ClearCamera();
    auto no_cam = b.Build();
    ASSERT_TRUE(no_cam.ok());
    EXPECT_TRUE(no_cam->image.empty());
    EXPECT_EQ(no_cam->projection.NumValid(), 0);
}

TEST(ObservationBuilder, DownscalesTheCameraToTheNetworkInputOnArrival) {
    ObservationConfig config;
    config.camera_width = 64;
    config.camera_height = 48;
    ObservationBuilder b{config};
    const testing::Scene scene = testing::MakeStreet();
    testing::LidarModel lidar;
    lidar.azimuth_steps = 600;
    std::mt19937 rng(6);
    const Eigen::Isometry3d T = testing::StreetPose(scene, 0.0, 0.0, 0.0);
    ASSERT_TRUE(b.AddScan(testing::ScanScene(scene, T, lidar, rng).cloud, T, 100).ok());
    cv::Mat image(480, 640, CV_8UC3);
    cv::randu(image, 0, 255);
    ASSERT_TRUE(b.SetCamera(image, Camera(), ForwardCamera(), 100).ok());
    auto obs = b.Build();
    ASSERT_TRUE(obs.ok()) << obs.status().ToString();
    // The same pixels as the network's own INTER_AREA resize of the full frame.
    cv::Mat expected;
    cv::resize(image, expected, cv::Size(64, 48), 0, 0, cv::INTER_AREA);
    ASSERT_EQ(obs->image.size(), cv::Size(64, 48));
    EXPECT_EQ(cv::norm(obs->image, expected, cv::NORM_INF), 0.0);
    // The projection is of the full-size intrinsics (normalised coordinates: size-free).
    ObservationBuilder full{ObservationConfig{}};
    ASSERT_TRUE(full.AddScan(testing::ScanScene(scene, T, lidar, rng).cloud, T, 100).ok());
    ASSERT_TRUE(full.SetCamera(image, Camera(), ForwardCamera(), 100).ok());
    EXPECT_EQ(full.Build()->projection.grid_xy.size(), obs->projection.grid_xy.size());
    EXPECT_EQ(obs->intrinsics.width, 640);
    // PrepareCamera does the same outside the builder (the server's session runs it unlocked);
    // its result is accepted as it is.
    const cv::Mat prepared = b.PrepareCamera(image, Camera());
    EXPECT_EQ(cv::norm(prepared, expected, cv::NORM_INF), 0.0);
    ASSERT_TRUE(b.SetCamera(prepared, Camera(), ForwardCamera(), 101).ok());
    EXPECT_EQ(b.Build()->image.data, prepared.data);  // not resized again
    // A frame of neither size is still refused, naming both sizes.
    const Status wrong = b.SetCamera(cv::Mat(100, 100, CV_8UC3), Camera(), ForwardCamera(), 102);
    EXPECT_EQ(wrong.code(), StatusCode::kBadInput);
    EXPECT_NE(wrong.message().find("640x480"), std::string::npos) << wrong.message();
}

TEST(ObservationBuilder, CameraSizeIsBothOrNeither) {
    ObservationConfig config;
    config.camera_width = 64;
    EXPECT_EQ(config.Validate().code(), StatusCode::kBadInput);
    config.camera_height = -1;
    EXPECT_EQ(config.Validate().code(), StatusCode::kBadInput);
    config.camera_height = 64;
    EXPECT_TRUE(config.Validate().ok());
    config.camera_width = config.camera_height = 5000;
    EXPECT_EQ(config.Validate().code(), StatusCode::kBadInput);
}

TEST(ObservationBuilder, RejectsBadInputAndReportsResets) {
    ObservationBuilder b{ObservationConfig{}};
    const LidarCloud c = {{10.f, 0.f, -1.7f, 0.f}};
    ASSERT_TRUE(b.AddScan(c, Eigen::Isometry3d::Identity(), 5).ok());
    Status st = b.AddScan(c, Eigen::Isometry3d::Identity(), 5);
    EXPECT_EQ(st.code(), StatusCode::kBadInput);
    Eigen::Isometry3d far = Eigen::Isometry3d::Identity();
    far.translation().x() = 500;
    ASSERT_TRUE(b.AddScan(c, far, 6).ok());
    EXPECT_TRUE(b.last_report().map_reset);
    EXPECT_FALSE(b.last_report().reset_reason.empty());

    EXPECT_EQ(b.SetCamera(cv::Mat(480, 640, CV_8UC1), Camera(), ForwardCamera(), 1).code(),
              StatusCode::kBadInput);
    EXPECT_EQ(b.SetCamera(cv::Mat(240, 320, CV_8UC3), Camera(), ForwardCamera(), 1).code(),
              StatusCode::kBadInput);
    CameraIntrinsics bad = Camera();
    bad.K(0, 0) = 0;
    EXPECT_EQ(b.SetCamera(cv::Mat(480, 640, CV_8UC3), bad, ForwardCamera(), 1).code(),
              StatusCode::kBadInput);
    b.Reset();
    EXPECT_EQ(b.Build().status().code(), StatusCode::kNotReady);
}

TEST(ObservationBuilder, ConfigMustHoldTheWindow) {
    ObservationConfig cfg;
    cfg.map.size_cells = 120;  // 60 m: the 40 m x 40 m forward window reaches 44.7 m
    const Status st = cfg.Validate();
    EXPECT_EQ(st.code(), StatusCode::kBadInput);
    EXPECT_NE(st.message().find("size_cells"), std::string::npos);
    EXPECT_THROW(ObservationBuilder{cfg}, std::runtime_error);
    cfg.image.forward = false;  // centred: 28.3 m
    EXPECT_TRUE(cfg.Validate().ok());
}

TEST(ObservationBuilder, MapGrowsToAWideWindow) {
    ObservationConfig cfg;
    cfg.image.cell_size_m = 1.0;  // 80 m x 80 m centred: corners 56.6 m away, the map holds 49.5
    cfg.image.forward = false;
    EXPECT_EQ(cfg.Validate().code(), StatusCode::kBadInput);
    EXPECT_NE(cfg.Validate().message().find("at least 230"), std::string::npos);
    EXPECT_EQ(cfg.MapCellsForWindow(), 230);  // 2 (56.57 / 0.5 + 1) = 228.3 -> 229 -> even
    cfg.GrowMapToWindow();
    EXPECT_EQ(cfg.map.size_cells, 230);
    EXPECT_TRUE(cfg.Validate().ok());
    cfg.map.size_cells = 400;  // never shrinks
    cfg.GrowMapToWindow();
    EXPECT_EQ(cfg.map.size_cells, 400);
}

}  // namespace
}  // namespace coral
