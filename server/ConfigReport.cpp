#include "server/ConfigReport.hpp"

#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <sstream>

#include "common/eval/RunDescriptors.hpp"
#include "common/net/DescriptorModel.hpp"
#include "server/MapManager.hpp"
#include "server/ModelLoad.hpp"

namespace coral::server {

namespace {

const char* TransportName(dds::TransportKind kind) {
    switch (kind) {
        case dds::TransportKind::kShmOnly:
            return "shm";
        case dds::TransportKind::kUdpOnly:
            return "udp";
        case dds::TransportKind::kShmAndUdp:
            break;
    }
    return "shm+udp";
}

double Mb(uint32_t bytes) { return bytes / 1048576.0; }

template <typename T>
void Key(YAML::Emitter& out, const char* key, const T& value) {
    out << YAML::Key << key << YAML::Value << value;
}

void List(YAML::Emitter& out, const char* key, const std::vector<std::string>& values) {
    out << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginSeq;
    for (const auto& v : values) out << v;
    out << YAML::EndSeq;
}

void Dds(YAML::Emitter& out, const ServerConfig& c) {
    out << YAML::Key << "dds" << YAML::Value << YAML::BeginMap;
    Key(out, "domain", c.domain);
    Key(out, "topic_prefix", c.topic_prefix);
    Key(out, "transport", TransportName(c.transport.kind));
    Key(out, "shm_segment_mb", Mb(c.transport.shm_segment_bytes));
    Key(out, "shm_max_message_mb", Mb(c.transport.shm_max_message_bytes));
    Key(out, "udp_buffer_mb", Mb(c.transport.udp_buffer_bytes));
    List(out, "udp_interfaces", c.transport.udp_interfaces);
    List(out, "initial_peers", c.transport.initial_peers);
    Key(out, "profiles_xml", c.transport.profiles_xml);
    Key(out, "participant_profile", c.transport.participant_profile);
    List(out, "partitions", c.partitions);
    out << YAML::EndMap;
}

void Security(YAML::Emitter& out, const SecuritySection& c) {
    const dds::SecurityConfig& d = c.dds;
    out << YAML::Key << "security" << YAML::Value << YAML::BeginMap;
    Key(out, "enabled", d.enabled);
    Key(out, "enclave", d.enclave);
    Key(out, "identity_ca", d.identity_ca);
    Key(out, "certificate", d.certificate);
    Key(out, "private_key", d.private_key);
    Key(out, "permissions_ca", d.permissions_ca);
    Key(out, "governance", d.governance);
    Key(out, "permissions", d.permissions);
    Key(out, "identity_crl", d.identity_crl);
    List(out, "admin_subjects", c.admin_subjects);
    out << YAML::EndMap;
}

void Index(YAML::Emitter& out, const IndexConfig& c) {
    out << YAML::Key << "index" << YAML::Value << YAML::BeginMap;
    Key(out, "kind", c.kind);
    Key(out, "auto_flann_min_places", c.auto_flann_min_places);
    Key(out, "kmeans_branching", c.kmeans_branching);
    Key(out, "kmeans_iterations", c.kmeans_iterations);
    Key(out, "checks", c.checks);
    Key(out, "ivf_lists", c.ivf_lists);
    Key(out, "ivf_probes", c.ivf_probes);
    Key(out, "ivf_cells", c.ivf_cells);
    out << YAML::EndMap;
}

void Elevation(YAML::Emitter& out, const ObservationConfig& c) {
    out << YAML::Key << "elevation" << YAML::Value << YAML::BeginMap;
    const ElevationMapConfig& m = c.map;
    out << YAML::Key << "map" << YAML::Value << YAML::BeginMap;
    Key(out, "cell_size_m", m.cell_size_m);
    Key(out, "size_cells", m.size_cells);
    Key(out, "sensor_min_radius_m", m.sensor_min_radius_m);
    Key(out, "sensor_beam_constant_m", m.sensor_beam_constant_m);
    Key(out, "sensor_beam_angle_rad", m.sensor_beam_angle_rad);
    Key(out, "min_range_m", m.min_range_m);
    Key(out, "max_range_m", m.max_range_m);
    Key(out, "min_point_height_m", m.min_point_height_m);
    Key(out, "max_point_height_m", m.max_point_height_m);
    Key(out, "min_variance_m2", m.min_variance_m2);
    Key(out, "max_variance_m2", m.max_variance_m2);
    Key(out, "mahalanobis_gate", m.mahalanobis_gate);
    Key(out, "stale_time_s", m.stale_time_s);
    Key(out, "motion_variance_per_m", m.motion_variance_per_m);
    Key(out, "ray_tracing", m.ray_tracing);
    Key(out, "ray_clear_sigmas", m.ray_clear_sigmas);
    Key(out, "ray_clear_margin_m", m.ray_clear_margin_m);
    Key(out, "ray_end_margin_m", m.ray_end_margin_m);
    Key(out, "ray_azimuth_bins", m.ray_azimuth_bins);
    Key(out, "max_pose_jump_m", m.max_pose_jump_m);
    Key(out, "max_pose_jump_deg", m.max_pose_jump_deg);
    Key(out, "on_pose_jump", m.on_pose_jump == JumpPolicy::kReject ? "reject" : "reset");
    Key(out, "reset_time_backwards_s", m.reset_time_backwards_s);
    out << YAML::EndMap;
    const ElevationImageConfig& i = c.image;
    out << YAML::Key << "image" << YAML::Value << YAML::BeginMap;
    Key(out, "rows", i.rows);
    Key(out, "cols", i.cols);
    Key(out, "cell_size_m", i.cell_size_m);
    Key(out, "forward", i.forward);
    Key(out, "min_height_m", i.min_height_m);
    Key(out, "max_height_m", i.max_height_m);
    Key(out, "fill_unobserved", i.fill_unobserved);
    out << YAML::EndMap;
    out << YAML::EndMap;
}

void Queue(YAML::Emitter& out, const QueueConfig& c) {
    out << YAML::Key << "queue" << YAML::Value << YAML::BeginMap;
    Key(out, "worker_threads", c.worker_threads);
    Key(out, "max_batch", c.max_batch);
    Key(out, "capacity", c.capacity);
    Key(out, "default_deadline_ms", c.default_deadline_ms);
    Key(out, "max_deadline_ms", c.max_deadline_ms);
    Key(out, "sync_wait_ms", c.sync_wait_ms);
    Key(out, "map_op_capacity", c.map_op_capacity);
    Key(out, "admission", c.admission);
    Key(out, "camera_ahead", c.camera_ahead);
    out << YAML::EndMap;
}

void Sessions(YAML::Emitter& out, const SessionConfig& c) {
    out << YAML::Key << "sessions" << YAML::Value << YAML::BeginMap;
    Key(out, "max_robots", c.max_robots);
    Key(out, "max_per_participant", c.max_per_participant);
    Key(out, "probation_s", c.probation_s);
    Key(out, "timeout_s", c.timeout_s);
    Key(out, "ingest_threads", c.ingest_threads);
    Key(out, "ingest_queue_per_robot", c.ingest_queue_per_robot);
    Key(out, "ingest_queue_per_thread", c.ingest_queue_per_thread);
    Key(out, "max_future_s", c.max_future_s);
    Key(out, "restart_back_s", c.restart_back_s);
    out << YAML::EndMap;
}

void Verification(YAML::Emitter& out, const VerificationSection& c, const std::string& note) {
    const VerificationConfig& t = c.thresholds;
    out << YAML::Key << "verification" << YAML::Value << YAML::BeginMap;
    Key(out, "verify_k", c.verify_k);
    Key(out, "stop_after_verified", c.stop_after_verified);
    Key(out, "min_overlap", t.min_overlap);
    Key(out, "min_inlier_share", t.min_inlier_share);
    Key(out, "min_conditioning", t.min_conditioning);
    Key(out, "max_coarse_shift_m", t.max_coarse_shift_m);
    Key(out, "max_coarse_turn_deg", t.max_coarse_turn_deg);
    // Unset means "the model's calibration": written only when the config sets it, so the
    // output read back keeps that meaning.
    if (c.min_score) Key(out, "min_score", *c.min_score);
    if (!note.empty()) out << YAML::Comment(note);
    out << YAML::EndMap;
}

void Pose(YAML::Emitter& out, const char* key, const Eigen::Isometry3d& T) {
    const Eigen::Vector3d t = T.translation();
    const Eigen::Quaterniond q(T.rotation());
    out << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginMap;
    out << YAML::Key << "translation_m" << YAML::Value << YAML::Flow << YAML::BeginSeq << t.x()
        << t.y() << t.z() << YAML::EndSeq;
    out << YAML::Key << "rotation_xyzw" << YAML::Value << YAML::Flow << YAML::BeginSeq << q.x()
        << q.y() << q.z() << q.w() << YAML::EndSeq;
    out << YAML::EndMap;
}

void Ros2(YAML::Emitter& out, const ros2::Ros2Config& c) {
    out << YAML::Key << "ros2" << YAML::Value << YAML::BeginMap;
    Key(out, "enabled", c.enabled);
    List(out, "robots", c.robots);
    out << YAML::Key << "topics" << YAML::Value << YAML::BeginMap;
    Key(out, "cloud", c.cloud_topic);
    Key(out, "pose", c.pose_topic);
    Key(out, "image", c.image_topic);
    Key(out, "camera_info", c.camera_info_topic);
    out << YAML::EndMap;
    Key(out, "pose_type",
        c.pose_type == ros2::PoseType::kPoseStamped ? "pose_stamped" : "odometry");
    Key(out, "sync_tolerance_s", c.sync_tolerance_s);
    Key(out, "query_period_s", c.query_period_s);
    Key(out, "k", c.k);
    Pose(out, "T_lidar_camera", c.T_lidar_camera);
    Pose(out, "T_base_lidar", c.T_base_lidar);
    Key(out, "map_frame", c.map_frame);
    out << YAML::EndMap;
}

std::string Yaml(const ServerConfig& c, const std::string& min_score_note) {
    YAML::Emitter out;
    out.SetDoublePrecision(15);
    out << YAML::BeginMap;
    Key(out, "server_id", c.server_id);
    Dds(out, c);
    Key(out, "model", c.model_path);
    Key(out, "model_threads", c.model_threads);
    Key(out, "model_precision", c.model_precision);
    Key(out, "map", c.map_path);
    Key(out, "map_max_bytes", c.map_max_bytes);
    List(out, "allowed_map_dirs", c.allowed_map_dirs);
    List(out, "map_operations", c.map_operations);
    Index(out, c.index);
    Elevation(out, c.elevation);
    Queue(out, c.queue);
    Sessions(out, c.sessions);
    Verification(out, c.verification, min_score_note);
    Security(out, c.security);
    Ros2(out, c.ros2);
    Key(out, "status_period_s", c.status_period_s);
    Key(out, "warm_up_threads", c.warm_up_threads);
    Key(out, "log_level", c.log_level);
    out << YAML::EndMap;
    return std::string(out.c_str()) + "\n";
}

std::string FileSize(const std::string& path) {
    std::error_code ec;
    const auto bytes = std::filesystem::file_size(path, ec);
    if (ec) return "size unknown";
    std::ostringstream s;
    s.precision(3);
    s << bytes / 1048576.0 << " MB";
    return s.str();
}

}  // namespace

std::string ServerConfigToYaml(const ServerConfig& config) { return Yaml(config, ""); }

Result<std::string> CheckServerConfig(const ServerConfig& config) {
    if (Status s = ValidateServerConfig(config); !s.ok()) return s;
    if (!config.transport.profiles_xml.empty() &&
        !std::filesystem::is_regular_file(config.transport.profiles_xml)) {
        return Status::NotFound("config: dds.profiles_xml: no file " +
                                config.transport.profiles_xml);
    }
    std::vector<std::string> notes;
    auto loaded = LoadServerModel(config);
    if (!loaded.ok()) return loaded.status();
    const ModelInfo& info = (*loaded)->info();
    {
        std::ostringstream s;
        s << "model " << config.model_path << ": " << FileSize(config.model_path) << ", "
          << info.preset << " " << info.variant << ", " << info.descriptor_dim << "-D, elevation "
          << info.elevation_rows << "x" << info.elevation_cols << " at "
          << info.elevation_cell_size_m << " m, image " << info.image_width << "x"
          << info.image_height << ", fingerprint " << info.fingerprint << ", "
          << (info.accept_distance > 0 ? "calibrated" : "uncalibrated");
        if (info.precision != "fp32")
            s << ", " << info.precision << " (cosine " << info.precision_cosine
              << " to fp32 on the check input)";
        notes.push_back(s.str());
    }
    // The elevation image geometry the server uses is the model's (MakeElevationSourceFactory).
    ServerConfig resolved = config;
    resolved.elevation = ObservationConfigForModel(config.elevation, info);
    if (Status s = resolved.elevation.Validate(); !s.ok())
        return Status::BadInput("config: elevation (with the model's image geometry): " +
                                s.message());
    if (config.map_path.empty()) {
        notes.push_back("map: none at start-up (NO_MAP until a LOAD)");
    } else {
        MapManager maps(config.index, info.fingerprint, info.descriptor_dim, config.map_max_bytes);
        if (Status s = maps.Load(config.map_path); !s.ok())
            return s.message().find(config.map_path) != std::string::npos
                       ? s
                       : Status(s.code(), "map " + config.map_path + ": " + s.message());
        const auto map = maps.Current();
        size_t with_geometry = 0;
        for (size_t i = 0; i < map->places.size(); ++i)
            with_geometry += map->places[i].geometry.empty() ? 0 : 1;
        std::ostringstream s;
        s << "map " << config.map_path << ": " << FileSize(config.map_path) << ", "
          << map->places.size() << " places (" << with_geometry << " with geometry), "
          << map->info.descriptor_dim << "-D, fingerprint " << map->info.model_fingerprint
          << " matches the model";
        notes.push_back(s.str());
    }
    std::ostringstream min_score_note;
    if (!config.verification.min_score) {
        min_score_note << "min_score unset: the model's calibration, " << info.verify_min_score
                       << (info.verify_min_score > 0 ? "" : " (uncalibrated: not used)");
    }
    std::string text = "# coral-server --check-config: valid\n";
    for (const auto& n : notes) text += "# " + n + "\n";
    text += "# the elevation image geometry is the model's\n";
    return text + Yaml(resolved, min_score_note.str());
}

}  // namespace coral::server
