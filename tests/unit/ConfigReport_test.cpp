// coral-server --check-config's YAML (server/ConfigReport): every key read back by
// LoadServerConfig to the same values, and every elevation key the parser knows is printed.
#include <gtest/gtest.h>

#include <sstream>

#include "server/ConfigReport.hpp"
#include "tests/unit/TempYaml.hpp"

namespace coral::server {
namespace {

std::string Write(const std::string& text) {
    return testing::WriteTempYaml("coral_config_report", text);
}

// A value off its default in every section.
ServerConfig Changed() {
    ServerConfig c;
    c.server_id = "s7";
    c.domain = 7;
    c.topic_prefix = "x";
    c.transport.kind = dds::TransportKind::kUdpOnly;
    c.transport.udp_buffer_bytes = 8u << 20;
    c.transport.udp_interfaces = {"127.0.0.1", "10.0.0.1"};
    c.transport.initial_peers = {"10.0.0.2"};
    c.model_path = "m.coral";
    c.model_threads = 3;
    c.map_path = "a.map";
    c.map_max_bytes = 1u << 30;
    c.allowed_map_dirs = {"maps", "/tmp"};
    c.map_operations = {"info"};
    c.index.kind = "linear";
    c.index.checks = 77;
    c.elevation.map.mahalanobis_gate = 3.25;
    c.elevation.map.on_pose_jump = JumpPolicy::kReject;
    c.elevation.map.ray_tracing = false;
    c.elevation.image.rows = 64;
    c.elevation.image.forward = false;
    c.elevation.image.min_height_m = -1.5;
    c.queue.worker_threads = 3;
    c.queue.capacity = 9;
    c.queue.admission = false;
    c.queue.camera_ahead = false;
    c.sessions.max_robots = 5;
    c.sessions.probation_s = 2.5;
    c.verification.verify_k = 2;
    c.verification.thresholds.min_overlap = 0.4;
    c.verification.min_score = 0.3;
    c.verification.thresholds.min_score = 0.3;
    c.security.admin_subjects = {"CN=admin,O=CORAL"};
    c.ros2.robots = {"/robot1"};
    c.ros2.pose_type = ros2::PoseType::kPoseStamped;
    c.ros2.T_lidar_camera.translation() << 0.1, -0.2, 0.3;
    c.ros2.T_lidar_camera.linear() =
        Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    c.status_period_s = 0.5;
    c.warm_up_threads = false;
    c.log_level = "debug";
    return c;
}

TEST(ConfigReport, EveryKeyReadsBackToTheSameValue) {
    const ServerConfig c = Changed();
    const std::string yaml = ServerConfigToYaml(c);
    auto back = LoadServerConfig(Write(yaml));
    ASSERT_TRUE(back.ok()) << back.status().ToString() << "\n" << yaml;
    EXPECT_EQ(ServerConfigToYaml(*back), yaml);
    EXPECT_EQ(back->transport.kind, dds::TransportKind::kUdpOnly);
    EXPECT_EQ(back->transport.udp_buffer_bytes, 8u << 20);
    EXPECT_EQ(back->map_max_bytes, 1u << 30);
    EXPECT_DOUBLE_EQ(back->elevation.map.mahalanobis_gate, 3.25);
    EXPECT_EQ(back->elevation.map.on_pose_jump, JumpPolicy::kReject);
    EXPECT_FALSE(back->queue.admission);
    EXPECT_FALSE(back->queue.camera_ahead);
    ASSERT_TRUE(back->verification.min_score.has_value());
    EXPECT_DOUBLE_EQ(*back->verification.min_score, 0.3);
    EXPECT_EQ(back->ros2.pose_type, ros2::PoseType::kPoseStamped);
    EXPECT_TRUE(back->ros2.T_lidar_camera.isApprox(c.ros2.T_lidar_camera, 1e-12));
    EXPECT_EQ(back->log_level, "debug");
}

TEST(ConfigReport, DefaultsAreWrittenAndAnUnsetMinScoreStaysUnset) {
    ServerConfig c;
    c.model_path = "m.coral";
    const std::string yaml = ServerConfigToYaml(c);
    for (const char* key :
         {"admission: true", "capacity: 32", "max_robots: 16", "verify_k: 5", "transport: shm+udp",
          "map_operations: [load, save, add_current, info]", "log_level: info"}) {
        EXPECT_NE(yaml.find(key), std::string::npos) << key << "\n" << yaml;
    }
    EXPECT_EQ(yaml.find("min_score"), std::string::npos) << yaml;
    auto back = LoadServerConfig(Write(yaml));
    ASSERT_TRUE(back.ok()) << back.status().ToString();
    EXPECT_FALSE(back->verification.min_score.has_value());
    EXPECT_EQ(ServerConfigToYaml(*back), yaml);
}

// The elevation parser lists the keys it knows in its unknown-key error: each must be printed.
TEST(ConfigReport, PrintsEveryElevationKeyTheParserKnows) {
    ServerConfig c;
    c.model_path = "m.coral";
    const std::string yaml = ServerConfigToYaml(c);
    for (const char* section : {"map", "image"}) {
        auto bad = LoadServerConfig(Write(std::string("elevation: {") + section + ": {zz: 1}}\n"));
        ASSERT_FALSE(bad.ok());
        const std::string message = bad.status().message();
        const size_t known = message.find("known: ");
        ASSERT_NE(known, std::string::npos) << message;
        std::stringstream keys(message.substr(known + 7, message.find(')', known) - known - 7));
        std::string key;
        int n = 0;
        while (std::getline(keys, key, ',')) {
            key.erase(0, key.find_first_not_of(' '));
            EXPECT_NE(yaml.find("    " + key + ": "), std::string::npos) << section << "." << key;
            ++n;
        }
        EXPECT_GT(n, 5) << message;
    }
}

}  // namespace
}  // namespace coral::server
