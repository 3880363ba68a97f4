// coral-server's YAML config: defaults, every section, unknown keys and bad values named.
#include <gtest/gtest.h>

#include "server/ServerConfig.hpp"
#include "tests/unit/TempYaml.hpp"

namespace coral::server {
namespace {

std::string Write(const std::string& text) {
    return testing::WriteTempYaml("coral_server_cfg", text);
}

TEST(ServerConfig, ReadsEverySection) {
    auto c = LoadServerConfig(Write(R"(
server_id: test
dds: {domain: 7, topic_prefix: x, transport: udp, udp_interfaces: [127.0.0.1], initial_peers: [10.0.0.2]}
model: m.pt
map: a.map
allowed_map_dirs: [maps, /tmp]
map_operations: [info]
index: {kind: linear}
elevation: {image: {rows: 64, cols: 64}}
queue: {worker_threads: 2, max_batch: 8, capacity: 5, admission: false, camera_ahead: false}
sessions: {max_robots: 3, timeout_s: 2.5, max_per_participant: 2, probation_s: 4, ingest_queue_per_robot: 3, max_future_s: 60, restart_back_s: 2}
map_max_bytes: 1048576
verification: {verify_k: 5, stop_after_verified: 2, min_overlap: 0.4, max_coarse_turn_deg: 3}
status_period_s: 0.5
warm_up_threads: false
log_level: debug
)"));
    ASSERT_TRUE(c.ok()) << c.status().ToString();
    EXPECT_EQ(c->server_id, "test");
    EXPECT_EQ(c->domain, 7);
    EXPECT_EQ(c->topic_prefix, "x");
    EXPECT_EQ(c->transport.kind, dds::TransportKind::kUdpOnly);
    EXPECT_EQ(c->transport.udp_interfaces.at(0), "127.0.0.1");
    EXPECT_EQ(c->transport.initial_peers.at(0), "10.0.0.2");
    EXPECT_EQ(c->allowed_map_dirs.size(), 2u);
    EXPECT_EQ(c->map_operations.size(), 1u);
    EXPECT_EQ(c->index.kind, "linear");
    EXPECT_EQ(c->elevation.image.rows, 64);
    EXPECT_EQ(c->queue.worker_threads, 2);
    EXPECT_EQ(c->queue.max_batch, 8);
    EXPECT_EQ(c->queue.capacity, 5);
    EXPECT_FALSE(c->queue.admission);
    EXPECT_TRUE(ServerConfig().queue.admission);  // on by default
    EXPECT_FALSE(c->queue.camera_ahead);
    EXPECT_TRUE(ServerConfig().queue.camera_ahead);
    EXPECT_EQ(c->sessions.max_robots, 3);
    EXPECT_DOUBLE_EQ(c->sessions.timeout_s, 2.5);
    EXPECT_EQ(c->sessions.max_per_participant, 2);
    EXPECT_DOUBLE_EQ(c->sessions.probation_s, 4.0);
    EXPECT_EQ(c->sessions.ingest_queue_per_robot, 3);
    EXPECT_DOUBLE_EQ(c->sessions.max_future_s, 60.0);
    EXPECT_DOUBLE_EQ(c->sessions.restart_back_s, 2.0);
    EXPECT_EQ(c->map_max_bytes, 1048576u);
    EXPECT_EQ(c->verification.verify_k, 5);
    EXPECT_EQ(c->verification.stop_after_verified, 2);
    EXPECT_DOUBLE_EQ(c->verification.thresholds.min_overlap, 0.4);
    EXPECT_DOUBLE_EQ(c->verification.thresholds.max_coarse_turn_deg, 3.0);
    EXPECT_DOUBLE_EQ(c->verification.thresholds.min_inlier_share, 0.7);  // default kept
    EXPECT_FALSE(c->verification.min_score.has_value());  // unset: the model's calibration
    EXPECT_FALSE(c->warm_up_threads);
    EXPECT_TRUE(ServerConfig().warm_up_threads);  // on by default
    EXPECT_TRUE(ValidateServerConfig(*c).ok());
}

TEST(ServerConfig, MinScoreOverridesTheModelsCalibrationOnlyWhenSet) {
    auto c = LoadServerConfig(Write("model: m.pt\nverification: {min_score: 0.3}\n"));
    ASSERT_TRUE(c.ok()) << c.status().ToString();
    ASSERT_TRUE(c->verification.min_score.has_value());
    EXPECT_DOUBLE_EQ(*c->verification.min_score, 0.3);
    EXPECT_DOUBLE_EQ(c->verification.thresholds.min_score, 0.3);
    c = LoadServerConfig(Write("model: m.pt\nverification: {min_score: 1.5}\n"));
    const Status s = c.ok() ? ValidateServerConfig(*c) : c.status();
    EXPECT_FALSE(s.ok());
    EXPECT_NE(s.message().find("min_score"), std::string::npos) << s.message();
}

TEST(ServerConfig, NamesUnknownKeysAndBadValues) {
    auto c = LoadServerConfig(Write("queue: {workers: 2}\n"));
    ASSERT_FALSE(c.ok());
    EXPECT_NE(c.status().message().find("queue.workers"), std::string::npos);
    c = LoadServerConfig(Write("dds: {transport: tcp}\n"));
    ASSERT_FALSE(c.ok());
    EXPECT_NE(c.status().message().find("dds.transport"), std::string::npos);
    c = LoadServerConfig(Write("queue: {capacity: lots}\n"));
    ASSERT_FALSE(c.ok());
    EXPECT_NE(c.status().message().find("queue.capacity"), std::string::npos);
    for (const char* bad : {"queue: {admission: sometimes}\n", "queue: {admission: [true]}\n"}) {
        c = LoadServerConfig(Write(bad));
        ASSERT_FALSE(c.ok()) << bad;
        EXPECT_NE(c.status().message().find("queue.admission"), std::string::npos)
            << c.status().message();
    }
    c = LoadServerConfig(Write("queue: {camera_ahead: 3}\n"));
    ASSERT_FALSE(c.ok());
    EXPECT_NE(c.status().message().find("queue.camera_ahead"), std::string::npos)
        << c.status().message();
    for (const char* bad : {"warm_up_threads: maybe\n", "warm_up_threads: {on: true}\n"}) {
        c = LoadServerConfig(Write(bad));
        ASSERT_FALSE(c.ok()) << bad;
        EXPECT_NE(c.status().message().find("warm_up_threads"), std::string::npos)
            << c.status().message();
    }
    EXPECT_EQ(LoadServerConfig("/nonexistent/server.yaml").status().code(), StatusCode::kNotFound);

    ServerConfig bad;
    bad.model_path = "m.pt";
    EXPECT_TRUE(ValidateServerConfig(bad).ok());
    bad.queue.max_batch = 0;
    EXPECT_FALSE(ValidateServerConfig(bad).ok());
    bad = ServerConfig();
    EXPECT_NE(ValidateServerConfig(bad).message().find("model"), std::string::npos);
    bad.model_path = "m.pt";
    bad.map_operations = {"delete"};
    EXPECT_FALSE(ValidateServerConfig(bad).ok());
    bad = ServerConfig();
    bad.model_path = "m.pt";
    bad.sessions.max_per_participant = 0;
    EXPECT_NE(ValidateServerConfig(bad).message().find("max_per_participant"), std::string::npos);
    bad = ServerConfig();
    bad.model_path = "m.pt";
    bad.sessions.ingest_queue_per_robot = 0;
    EXPECT_NE(ValidateServerConfig(bad).message().find("ingest_queue_per_robot"),
              std::string::npos);
    bad = ServerConfig();
    bad.model_path = "m.pt";
    bad.sessions.probation_s = -1;
    EXPECT_NE(ValidateServerConfig(bad).message().find("probation_s"), std::string::npos);
    bad = ServerConfig();
    bad.model_path = "m.pt";
    bad.sessions.restart_back_s = 0;
    EXPECT_NE(ValidateServerConfig(bad).message().find("restart_back_s"), std::string::npos);
    bad.sessions.restart_back_s = 10;
    bad.sessions.max_future_s = -1;
    EXPECT_NE(ValidateServerConfig(bad).message().find("max_future_s"), std::string::npos);
    bad = ServerConfig();
    bad.model_path = "m.pt";
    bad.verification.verify_k = -1;
    EXPECT_NE(ValidateServerConfig(bad).message().find("verify_k"), std::string::npos);
    bad.verification.verify_k = 3;
    bad.verification.stop_after_verified = -1;
    EXPECT_NE(ValidateServerConfig(bad).message().find("stop_after_verified"), std::string::npos);
    bad.verification.stop_after_verified = 1;
    bad.verification.thresholds.min_overlap = 1.5;
    EXPECT_NE(ValidateServerConfig(bad).message().find("min_overlap"), std::string::npos);
    c = LoadServerConfig(Write("verification: {verify: 3}\n"));
    ASSERT_FALSE(c.ok());
    EXPECT_NE(c.status().message().find("verification.verify"), std::string::npos);
    c = LoadServerConfig(Write("map_max_bytes: -5\n"));
    ASSERT_FALSE(c.ok());
    EXPECT_NE(c.status().message().find("map_max_bytes"), std::string::npos);
}

TEST(ServerConfig, IndexKeysAreReadAndBadValuesNamed) {
    auto c = LoadServerConfig(
        Write("index: {kind: ivf, ivf_lists: 500, ivf_probes: 12, ivf_cells: bf16}\n"));
    ASSERT_TRUE(c.ok()) << c.status().ToString();
    EXPECT_EQ(c->index.kind, "ivf");
    EXPECT_EQ(c->index.ivf_lists, 500);
    EXPECT_EQ(c->index.ivf_probes, 12);
    EXPECT_EQ(c->index.ivf_cells, "bf16");
    c = LoadServerConfig(Write("index: {ivf_probe: 3}\n"));
    ASSERT_FALSE(c.ok());
    EXPECT_NE(c.status().message().find("index.ivf_probe"), std::string::npos);
    const std::pair<const char*, const char*> bad_values[] = {
        {"index: {kind: hnsw}\n", "index.kind 'hnsw'"},
        {"index: {ivf_probes: 0}\n", "index.ivf_probes"},
        {"index: {ivf_lists: -1}\n", "index.ivf_lists"},
        {"index: {ivf_cells: int8}\n", "index.ivf_cells 'int8'"},
        {"index: {checks: 0}\n", "index.checks"},
        {"index: {kmeans_branching: 1}\n", "index.kmeans_branching"},
    };
    for (const auto& [yaml, key] : bad_values) {
        c = LoadServerConfig(Write(std::string("model: m.pt\n") + yaml));
        ASSERT_TRUE(c.ok()) << yaml;
        const Status s = ValidateServerConfig(*c);
        EXPECT_FALSE(s.ok()) << yaml;
        EXPECT_NE(s.message().find(key), std::string::npos) << s.message();
    }
}

}  // namespace
}  // namespace coral::server
