// coral-fuzz-seeds OUT_DIR CONFIGS_DIR: writes the seed corpus of every harness,
// OUT_DIR/<harness>/<seed>: small real messages (serialized as a DataWriter sends them), a map
// file, a model file of a tiny network and the shipped YAML configs. Deterministic.
#include <filesystem>
#include <fstream>
#include <iostream>

#include "common/map/PlaceMap.hpp"
#include "common/net/ModelFile.hpp"
#include "common/net/NetYaml.hpp"
#include "coralPubSubTypes.h"
#include "idl/convert/MsgConvert.hpp"
#include "tests/fuzz/FuzzSupport.hpp"
#include "tests/unit/NetTestUtil.hpp"
#include "tests/unit/SampleMessages.hpp"

namespace fs = std::filesystem;
using namespace coral;

namespace {

void Put(const fs::path& dir, const std::string& name, const std::string& bytes) {
    fs::create_directories(dir);
    std::ofstream(dir / name, std::ios::binary) << bytes;
}

std::string ReadText(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw std::runtime_error("cannot read " + path.string());
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void ScanSeeds(const fs::path& out) {
    LidarCloud cloud;
    for (int i = 0; i < 12; ++i)
        cloud.push_back({0.5f * i, 1.0f - 0.1f * i, 0.2f * (i % 3), 0.1f * i});
    msg::ScanWithPose m;
    m.robot_id("robot-1");
    m.header().stamp(msgconv::TimeToMsg(1700000000123456789));
    m.header().frame_id("lidar");
    msgconv::CloudToMsg(cloud, m.cloud());
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = Eigen::Vector3d(1, 2, 0.5);
    m.T_world_lidar(msgconv::PoseToMsg(T));
    Put(out, "scan", fuzz::SerializeCdr<msg::ScanWithPosePubSubType>(m));
    m.has_covariance(true);
    for (int i = 0; i < 6; ++i) m.pose_covariance()[i * 7] = 0.01 * (i + 1);
    Put(out, "scan-covariance", fuzz::SerializeCdr<msg::ScanWithPosePubSubType>(m));
}

void CameraSeeds(const fs::path& out) {
    msg::CameraFrame m;
    m.robot_id("robot-1");
    m.header().stamp(msgconv::TimeToMsg(1700000000123456789));
    CameraIntrinsics k;
    k.width = 8;
    k.height = 6;
    k.K << 5.0, 0.0, 4.0, 0.0, 5.0, 3.0, 0.0, 0.0, 1.0;
    msgconv::IntrinsicsToMsg(k, m.camera_info());
    m.T_lidar_camera(msgconv::PoseToMsg(Eigen::Isometry3d::Identity()));
    const std::pair<int, const char*> kinds[] = {
        {CV_8UC3, "bgr8"}, {CV_8UC3, "rgb8"}, {CV_8UC1, "mono8"}, {CV_16UC1, "mono16"}};
    for (const auto& [type, encoding] : kinds) {
        cv::Mat image(k.height, k.width, type);
        cv::randu(image, 0, 255);
        if (!msgconv::ImageToMsg(image, encoding, m.image()).ok())
            throw std::runtime_error(encoding);
        Put(out, encoding, fuzz::SerializeCdr<msg::CameraFramePubSubType>(m));
    }
}

void RequestSeeds(const fs::path& recognize, const fs::path& map) {
    msg::RecognizeRequest r;
    r.client_id("client-1");
    r.request_id(7);
    r.robot_id("robot-1");
    r.k(5);
    r.deadline_ms(500);
    r.min_scan_stamp(msgconv::TimeToMsg(1700000000123456789));
    Put(recognize, "recognize", fuzz::SerializeCdr<msg::RecognizeRequestPubSubType>(r));
    const std::pair<msg::MapOperation, const char*> ops[] = {{msg::MAP_LOAD, "load"},
                                                             {msg::MAP_SAVE, "save"},
                                                             {msg::MAP_ADD_CURRENT, "add"},
                                                             {msg::MAP_INFO, "info"}};
    for (const auto& [op, name] : ops) {
        msg::MapRequest m;
        m.client_id("admin");
        m.request_id(3);
        m.op(op);
        if (op == msg::MAP_LOAD || op == msg::MAP_SAVE) m.path("/tmp/coral-fuzz-maps/a.map");
        if (op == msg::MAP_ADD_CURRENT) m.robot_id("robot-1");
        Put(map, name, fuzz::SerializeCdr<msg::MapRequestPubSubType>(m));
    }
}

// What the client receives: a served reply with a verified match (relative pose) and a plain
// one, a refusal, map replies and a status, as a server writes them, and replies with a status
// code this client does not know.
void ReplySeeds(const fs::path& recognize, const fs::path& map, const fs::path& status) {
    msg::RecognizeReply r;
    r.client_id("client-1");
    r.request_id(5);  // the harness asks for k = request_id % 128
    r.robot_id("robot-1");
    r.status(msg::STATUS_OK);
    r.map_version(3);
    for (int i = 0; i < 2; ++i) {
        msg::PlaceMatch p;
        p.place_id(static_cast<uint32_t>(10 + i));
        p.distance(0.25f + 0.5f * i);
        p.confidence(i ? 0.2f : 0.97f);
        p.accepted(i == 0);
        Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
        T.translate(Eigen::Vector3d(10.0 * i, 2, 0))
            .rotate(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()));
        p.T_world_place(msgconv::PoseToMsg(T));
        p.source_run("run-a");
        p.source_frame(static_cast<uint32_t>(40 + i));
        Eigen::Isometry3d T_place_query = Eigen::Isometry3d::Identity();
        if (i == 0) {
            T_place_query.translate(Eigen::Vector3d(0.5, -0.2, 0))
                .rotate(Eigen::AngleAxisd(-0.1, Eigen::Vector3d::UnitZ()));
            p.verified(true);
        }
        p.T_place_query(msgconv::PoseToMsg(T_place_query));
        r.matches().push_back(p);
    }
    msg::Timing t;
    t.queue_ms(0.5f);
    t.elevation_ms(3.0f);
    t.network_ms(12.0f);
    t.search_ms(0.2f);
    t.verify_ms(4.0f);
    t.total_ms(20.0f);
    t.batch_size(2);
    r.timing(t);
    Put(recognize, "served", fuzz::SerializeCdr<msg::RecognizeReplyPubSubType>(r));
    r.matches({});
    r.status(msg::STATUS_NOT_READY);
    r.message("robot robot-1 has no scans yet");
    Put(recognize, "not-ready", fuzz::SerializeCdr<msg::RecognizeReplyPubSubType>(r));
    r.status(static_cast<msg::StatusCode>(1000));  // a newer server's code
    r.message("from a newer server");
    Put(recognize, "unknown-status", fuzz::SerializeCdr<msg::RecognizeReplyPubSubType>(r));

    msg::MapReply m;
    m.client_id("admin");
    m.request_id(3);
    m.status(msg::STATUS_OK);
    m.map_version(4);
    m.num_places(120);
    m.model_fingerprint("0123456789abcdef");
    m.map_path("/tmp/coral-fuzz-maps/a.map");
    Put(map, "loaded", fuzz::SerializeCdr<msg::MapReplyPubSubType>(m));
    m.status(msg::STATUS_DENIED);
    m.message("path /etc/a.map is outside the allowed folders");
    Put(map, "denied", fuzz::SerializeCdr<msg::MapReplyPubSubType>(m));
    m.status(static_cast<msg::StatusCode>(1000));
    Put(map, "unknown-status", fuzz::SerializeCdr<msg::MapReplyPubSubType>(m));

    msg::ServerStatus s = coral::testing::SampleServerStatusMsg();
    Put(status, "status", fuzz::SerializeCdr<msg::ServerStatusPubSubType>(s));
}

void MapSeed(const fs::path& out) {
    PlaceMap map;
    map.descriptor_dim = 4;
    map.model_fingerprint = "0123456789abcdef";
    map.created_unix_s = 1700000000;
    map.geometry_window = {8, 8, 0.5, true, -2.0, 4.0, GeometrySampling::kMean};
    for (int i = 0; i < 2; ++i) {
        Place p;
        p.descriptor = {0.5f, 0.5f, 0.5f, i ? -0.5f : 0.5f};
        p.T_world_lidar.translation() = Eigen::Vector3d(10.0 * i, 0, 0);
        p.run = "run-a";
        p.frame = i;
        p.stamp = 1700000000000000000 + i;
        p.condition = "day";
        p.geometry = {1, 2, 3, 4};
        map.places.push_back(p);
    }
    fs::create_directories(out);
    if (!SavePlaceMap(map, (out / "two-places.map").string()).ok())
        throw std::runtime_error("cannot write the map seed");
}

// A structural stream of one channel a layer, so that the file stays a few KB.
void ModelSeed(const fs::path& out) {
    NetConfig c = test::TinyNetConfig(FusionVariant::kEleOnly);
    c.elevation_rows = c.elevation_cols = 16;
    c.structural_convs = {1, 2, 2, 2, 2};
    c.structural_channels = {1, 1, 1, 1, 1};
    c.structural_fpn_channels = c.netvlad_clusters = 1;
    c.mlp_hidden = 0;
    c.descriptor_dim = 4;
    net::CoralVlad net(c);
    ModelInfo info = net::MakeModelInfo(c);
    const std::string file = net::EncodeModel(net, info);
    Put(out, "tiny", std::string(1, '\0') + file);
    // The parts form (ModelFile_fuzz.cpp): u16 config length, config, weights.
    const std::string config = NetConfigToYamlText(c);
    const auto n = static_cast<uint16_t>(config.size());
    Put(out, "tiny-parts",
        std::string(1, '\1') + std::string(reinterpret_cast<const char*>(&n), 2) + config +
            net::SerializeWeights(net));
}

// A `ros2:` section with every key set (docs/ros2.md), so mutations reach server/ros2/Ros2Yaml.
constexpr const char* kRos2Seed = R"(model: models/coral-lite.coral
ros2:
  enabled: true
  robots: [/robot1, /fleet/robot_2]
  topics: {cloud: points, pose: odom, image: camera/image_raw, camera_info: camera/camera_info}
  pose_type: pose_stamped
  sync_tolerance_s: 0.05
  query_period_s: 0.5
  k: 5
  T_lidar_camera: {translation_m: [0.1, 0, -0.2], rotation_xyzw: [-0.5, 0.5, -0.5, 0.5]}
  T_base_lidar: {translation_m: [0.5, 0, 1.2], rotation_xyzw: [0, 0, 0, 1]}
  map_frame: map
)";

}  // namespace

int main(int argc, char** argv) {
    if (argc != 3) {
        std::cerr << "usage: coral-fuzz-seeds OUT_DIR CONFIGS_DIR\n";
        return 2;
    }
    try {
        const fs::path out = argv[1], configs = argv[2];
        ScanSeeds(out / "ScanWithPose");
        CameraSeeds(out / "CameraFrame");
        RequestSeeds(out / "RecognizeRequest", out / "MapRequest");
        ReplySeeds(out / "RecognizeReply", out / "MapReply", out / "ServerStatus");
        MapSeed(out / "PlaceMap");
        ModelSeed(out / "ModelFile");
        Put(out / "ServerYaml", "server.yaml", ReadText(configs / "server.yaml"));
        Put(out / "ServerYaml", "ros2.yaml", kRos2Seed);
        Put(out / "ElevationYaml", "server.yaml", ReadText(configs / "server.yaml"));
        for (const char* name : {"lite.yaml", "paper.yaml"}) {
            Put(out / "TrainYaml", name, ReadText(configs / "train" / name));
            Put(out / "ElevationYaml", name, ReadText(configs / "train" / name));
        }
    } catch (const std::exception& e) {
        std::cerr << "coral-fuzz-seeds: " << e.what() << "\n";
        return 1;
    }
    return 0;
}
