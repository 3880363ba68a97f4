// The `ros2:` section of the server YAML (server/ros2/Ros2Yaml.cpp): defaults (off), every key,
// the names derived from namespaces, and bad values refused with the key named.
#include <gtest/gtest.h>

#include <cctype>

#include "server/ServerConfig.hpp"
#include "tests/unit/TempYaml.hpp"

namespace coral::server {
namespace {

std::string Write(const std::string& text) {
    return coral::testing::WriteTempYaml("coral_ros2_cfg", "model: m.pt\n" + text);
}

// The error of loading (then validating) a config, "" when it is accepted.
std::string ErrorOf(const std::string& text) {
    auto c = LoadServerConfig(Write(text));
    if (!c.ok()) return c.status().message();
    Status s = ValidateServerConfig(*c);
    return s.ok() ? "" : s.message();
}

TEST(Ros2Config, OffByDefault) {
    auto c = LoadServerConfig(Write(""));
    ASSERT_TRUE(c.ok()) << c.status().ToString();
    EXPECT_FALSE(c->ros2.enabled);
    EXPECT_TRUE(c->ros2.robots.empty());
    EXPECT_EQ(c->ros2.cloud_topic, "points");
    EXPECT_EQ(c->ros2.pose_topic, "odom");
    EXPECT_EQ(c->ros2.pose_type, ros2::PoseType::kOdometry);
    EXPECT_TRUE(ValidateServerConfig(*c).ok());
}

TEST(Ros2Config, ReadsEveryKey) {
    auto c = LoadServerConfig(Write(R"(
ros2:
  enabled: true
  robots: [/robot1, /fleet/robot_2]
  topics: {cloud: velodyne_points, pose: ground_truth/pose, image: camera/image_raw, camera_info: camera/camera_info}
  pose_type: pose_stamped
  sync_tolerance_s: 0.02
  query_period_s: 0.5
  k: 3
  T_lidar_camera: {translation_m: [0.1, -0.2, 0.3], rotation_xyzw: [0, 0, 0.7071067811865476, 0.7071067811865476]}
  T_base_lidar: {translation_m: [0.5, 0, 1.2]}
  map_frame: world
)"));
    ASSERT_TRUE(c.ok()) << c.status().ToString();
    ASSERT_TRUE(ValidateServerConfig(*c).ok()) << ValidateServerConfig(*c).ToString();
    const ros2::Ros2Config& r = c->ros2;
    EXPECT_TRUE(r.enabled);
    ASSERT_EQ(r.robots.size(), 2u);
    EXPECT_EQ(r.cloud_topic, "velodyne_points");
    EXPECT_EQ(r.pose_topic, "ground_truth/pose");
    EXPECT_EQ(r.image_topic, "camera/image_raw");
    EXPECT_EQ(r.camera_info_topic, "camera/camera_info");
    EXPECT_EQ(r.pose_type, ros2::PoseType::kPoseStamped);
    EXPECT_DOUBLE_EQ(r.sync_tolerance_s, 0.02);
    EXPECT_DOUBLE_EQ(r.query_period_s, 0.5);
    EXPECT_EQ(r.k, 3);
    EXPECT_TRUE(r.T_lidar_camera.translation().isApprox(Eigen::Vector3d(0.1, -0.2, 0.3)));
    // A quarter turn about z: the camera's x axis is the LiDAR's y axis.
    EXPECT_TRUE((r.T_lidar_camera.linear() * Eigen::Vector3d::UnitX())
                    .isApprox(Eigen::Vector3d::UnitY(), 1e-12));
    EXPECT_TRUE(r.T_base_lidar.translation().isApprox(Eigen::Vector3d(0.5, 0, 1.2)));
    EXPECT_TRUE(r.T_base_lidar.linear().isIdentity());
    EXPECT_EQ(r.map_frame, "world");
    EXPECT_EQ(ros2::RobotIdOf(r.robots[0]), "robot1");
    EXPECT_EQ(ros2::RobotIdOf(r.robots[1]), "fleet/robot_2");
    EXPECT_EQ(ros2::DdsTopicOf(r.robots[0], r.cloud_topic), "rt/robot1/velodyne_points");
    EXPECT_EQ(ros2::DdsTopicOf(r.robots[1], r.image_topic), "rt/fleet/robot_2/camera/image_raw");
}

struct BadCase {
    const char* yaml;
    const char* key;  // what the message must name
};

void PrintTo(const BadCase& c, std::ostream* os) { *os << c.key; }

// "3_ros2_robots": gtest names allow only [A-Za-z0-9_].
std::string CaseName(const ::testing::TestParamInfo<BadCase>& info) {
    std::string name = std::to_string(info.index) + "_" + info.param.key;
    for (char& ch : name)
        if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
    return name;
}

class Ros2ConfigBad : public ::testing::TestWithParam<BadCase> {};

TEST_P(Ros2ConfigBad, IsRefusedNamingTheKey) {
    const std::string error = ErrorOf(GetParam().yaml);
    ASSERT_FALSE(error.empty()) << GetParam().yaml;
    EXPECT_NE(error.find(GetParam().key), std::string::npos) << error;
}

INSTANTIATE_TEST_SUITE_P(
    Keys, Ros2ConfigBad,
    ::testing::Values(BadCase{"ros2: {enabled: true}\n", "ros2.robots"},
                      BadCase{"ros2: {enabled: true, robots: [robot1]}\n", "ros2.robots"},
                      BadCase{"ros2: {enabled: true, robots: [/robot1/]}\n", "ros2.robots"},
                      BadCase{"ros2: {enabled: true, robots: ['/a//b']}\n", "ros2.robots"},
                      BadCase{"ros2: {enabled: true, robots: [/1robot]}\n", "ros2.robots"},
                      BadCase{"ros2: {enabled: true, robots: [/robot-1]}\n", "ros2.robots"},
                      BadCase{"ros2: {enabled: true, robots: [/r1, /r1]}\n", "twice"},
                      BadCase{"ros2: {enabled: true, robots: /r1}\n", "ros2.robots"},
                      BadCase{"ros2: {enable: true}\n", "ros2.enable"},
                      BadCase{"ros2: {enabled: maybe}\n", "ros2.enabled"},
                      BadCase{"ros2: [1, 2]\n", "ros2"},
                      BadCase{"ros2: {topics: {cloud: /points}}\n", "ros2.topics.cloud"},
                      BadCase{"ros2: {topics: {pose: ''}}\n", "ros2.topics.pose"},
                      BadCase{"ros2: {topics: {image: 'a b'}}\n", "ros2.topics.image"},
                      BadCase{"ros2: {topics: {camera_info: points}}\n", "ros2.topics.camera_info"},
                      BadCase{"ros2: {topics: {lidar: points}}\n", "ros2.topics.lidar"},
                      BadCase{"ros2: {pose_type: tf}\n", "ros2.pose_type"},
                      BadCase{"ros2: {sync_tolerance_s: 0}\n", "ros2.sync_tolerance_s"},
                      BadCase{"ros2: {sync_tolerance_s: -1}\n", "ros2.sync_tolerance_s"},
                      BadCase{"ros2: {sync_tolerance_s: .nan}\n", "ros2.sync_tolerance_s"},
                      BadCase{"ros2: {sync_tolerance_s: fast}\n", "ros2.sync_tolerance_s"},
                      BadCase{"ros2: {query_period_s: -0.5}\n", "ros2.query_period_s"},
                      BadCase{"ros2: {query_period_s: 0.001}\n", "ros2.query_period_s"},
                      BadCase{"ros2: {k: 0}\n", "ros2.k"}, BadCase{"ros2: {k: 101}\n", "ros2.k"},
                      BadCase{"ros2: {T_lidar_camera: {rotation_xyzw: [0, 0, 0, 2]}}\n",
                              "ros2.T_lidar_camera.rotation_xyzw"},
                      BadCase{"ros2: {T_lidar_camera: {rotation_xyzw: [0, 0, 0, 0]}}\n",
                              "ros2.T_lidar_camera.rotation_xyzw"},
                      BadCase{"ros2: {T_lidar_camera: {rotation_xyzw: [0, 0, 1]}}\n",
                              "ros2.T_lidar_camera.rotation_xyzw"},
                      BadCase{"ros2: {T_base_lidar: {translation_m: [0, 0]}}\n",
                              "ros2.T_base_lidar.translation_m"},
                      BadCase{"ros2: {T_base_lidar: {translation_m: [0, .inf, 0]}}\n",
                              "ros2.T_base_lidar.translation_m"},
                      BadCase{"ros2: {T_base_lidar: {rotation: [0, 0, 0, 1]}}\n",
                              "ros2.T_base_lidar.rotation"},
                      BadCase{"ros2: {map_frame: ''}\n", "ros2.map_frame"}),
    CaseName);

TEST(Ros2Config, ValidationNamesTheKeyAfterOverrides) {
    ServerConfig c;
    c.model_path = "m.pt";
    c.ros2.enabled = true;
    c.ros2.robots = {"/r1"};
    EXPECT_TRUE(ValidateServerConfig(c).ok());
    c.ros2.k = 0;
    EXPECT_NE(ValidateServerConfig(c).message().find("ros2.k"), std::string::npos);
}

}  // namespace
}  // namespace coral::server
