// The one place where coral-server's YAML config is read (keys: docs/service.md).
#include <yaml-cpp/yaml.h>

#include <set>

#include "common/elevation/ElevationYaml.hpp"
#include "server/MapAuthorizer.hpp"
#include "server/ServerConfig.hpp"
#include "server/ros2/Ros2Yaml.hpp"

namespace coral::server {

namespace {

// Throws YAML::Exception-free errors as std::runtime_error with the key path in the message;
// LoadServerConfig turns them into a Status.
struct KeyError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

void CheckKeys(const YAML::Node& node, const std::string& where,
               const std::set<std::string>& known) {
    if (!node) return;
    if (!node.IsMap()) throw KeyError(where + " must be a mapping");
    for (const auto& kv : node) {
        const std::string key = kv.first.as<std::string>();
        if (!known.count(key))
            throw KeyError("unknown key '" + (where.empty() ? key : where + "." + key) + "'");
    }
}

template <typename T>
void Read(const YAML::Node& node, const char* key, const std::string& where, T& out) {
    if (!node || !node[key]) return;
    try {
        out = node[key].as<T>();
    } catch (const YAML::Exception&) {
        throw KeyError("key '" + (where.empty() ? std::string(key) : where + "." + key) +
                       "' has the wrong type");
    }
}

void ReadDds(const YAML::Node& n, ServerConfig& c) {
    CheckKeys(n, "dds",
              {"domain", "topic_prefix", "transport", "shm_segment_mb", "shm_max_message_mb",
               "udp_buffer_mb", "udp_interfaces", "initial_peers", "profiles_xml",
               "participant_profile", "partitions"});
    Read(n, "domain", "dds", c.domain);
    Read(n, "topic_prefix", "dds", c.topic_prefix);
    std::string transport;
    Read(n, "transport", "dds", transport);
    if (!transport.empty() && !dds::ParseTransportKind(transport, c.transport.kind)) {
        throw KeyError("dds.transport must be shm+udp, shm or udp, not '" + transport + "'");
    }
    double shm_mb = c.transport.shm_segment_bytes / 1048576.0,
           msg_mb = c.transport.shm_max_message_bytes / 1048576.0,
           udp_mb = c.transport.udp_buffer_bytes / 1048576.0;
    Read(n, "shm_segment_mb", "dds", shm_mb);
    Read(n, "shm_max_message_mb", "dds", msg_mb);
    Read(n, "udp_buffer_mb", "dds", udp_mb);
    for (double v : {shm_mb, msg_mb, udp_mb}) {
        if (!(v > 0 && v <= 1024)) throw KeyError("dds sizes (*_mb) must lie in (0, 1024]");
    }
    c.transport.shm_segment_bytes = static_cast<uint32_t>(shm_mb * 1048576.0);
    c.transport.shm_max_message_bytes = static_cast<uint32_t>(msg_mb * 1048576.0);
    c.transport.udp_buffer_bytes = static_cast<uint32_t>(udp_mb * 1048576.0);
    Read(n, "udp_interfaces", "dds", c.transport.udp_interfaces);
    Read(n, "initial_peers", "dds", c.transport.initial_peers);
    Read(n, "profiles_xml", "dds", c.transport.profiles_xml);
    Read(n, "participant_profile", "dds", c.transport.participant_profile);
    Read(n, "partitions", "dds", c.partitions);
}

void ReadSecurity(const YAML::Node& n, SecuritySection& c) {
    CheckKeys(n, "security",
              {"enabled", "enclave", "identity_ca", "certificate", "private_key", "permissions_ca",
               "governance", "permissions", "identity_crl", "admin_subjects"});
    dds::SecurityConfig& d = c.dds;
    Read(n, "enabled", "security", d.enabled);
    Read(n, "enclave", "security", d.enclave);
    Read(n, "identity_ca", "security", d.identity_ca);
    Read(n, "certificate", "security", d.certificate);
    Read(n, "private_key", "security", d.private_key);
    Read(n, "permissions_ca", "security", d.permissions_ca);
    Read(n, "governance", "security", d.governance);
    Read(n, "permissions", "security", d.permissions);
    Read(n, "identity_crl", "security", d.identity_crl);
    Read(n, "admin_subjects", "security", c.admin_subjects);
}

void ReadIndex(const YAML::Node& n, IndexConfig& c) {
    CheckKeys(n, "index",
              {"kind", "auto_flann_min_places", "kmeans_branching", "kmeans_iterations", "checks",
               "ivf_lists", "ivf_probes", "ivf_cells"});
    Read(n, "kind", "index", c.kind);
    Read(n, "auto_flann_min_places", "index", c.auto_flann_min_places);
    Read(n, "kmeans_branching", "index", c.kmeans_branching);
    Read(n, "kmeans_iterations", "index", c.kmeans_iterations);
    Read(n, "checks", "index", c.checks);
    Read(n, "ivf_lists", "index", c.ivf_lists);
    Read(n, "ivf_probes", "index", c.ivf_probes);
    Read(n, "ivf_cells", "index", c.ivf_cells);
}

void ReadQueue(const YAML::Node& n, QueueConfig& c) {
    CheckKeys(n, "queue",
              {"worker_threads", "max_batch", "capacity", "default_deadline_ms", "max_deadline_ms",
               "sync_wait_ms", "map_op_capacity", "admission", "camera_ahead"});
    Read(n, "worker_threads", "queue", c.worker_threads);
    Read(n, "max_batch", "queue", c.max_batch);
    Read(n, "capacity", "queue", c.capacity);
    Read(n, "default_deadline_ms", "queue", c.default_deadline_ms);
    Read(n, "max_deadline_ms", "queue", c.max_deadline_ms);
    Read(n, "sync_wait_ms", "queue", c.sync_wait_ms);
    Read(n, "map_op_capacity", "queue", c.map_op_capacity);
    Read(n, "admission", "queue", c.admission);
    Read(n, "camera_ahead", "queue", c.camera_ahead);
}

void ReadSessions(const YAML::Node& n, SessionConfig& c) {
    CheckKeys(
        n, "sessions",
        {"max_robots", "max_per_participant", "probation_s", "timeout_s", "ingest_threads",
         "ingest_queue_per_robot", "ingest_queue_per_thread", "max_future_s", "restart_back_s"});
    Read(n, "max_robots", "sessions", c.max_robots);
    Read(n, "max_per_participant", "sessions", c.max_per_participant);
    Read(n, "probation_s", "sessions", c.probation_s);
    Read(n, "ingest_queue_per_robot", "sessions", c.ingest_queue_per_robot);
    Read(n, "timeout_s", "sessions", c.timeout_s);
    Read(n, "ingest_threads", "sessions", c.ingest_threads);
    Read(n, "ingest_queue_per_thread", "sessions", c.ingest_queue_per_thread);
    Read(n, "max_future_s", "sessions", c.max_future_s);
    Read(n, "restart_back_s", "sessions", c.restart_back_s);
}

void ReadVerification(const YAML::Node& n, VerificationSection& c) {
    CheckKeys(n, "verification",
              {"verify_k", "stop_after_verified", "min_overlap", "min_inlier_share",
               "min_conditioning", "max_coarse_shift_m", "max_coarse_turn_deg", "min_score"});
    Read(n, "verify_k", "verification", c.verify_k);
    Read(n, "stop_after_verified", "verification", c.stop_after_verified);
    VerificationConfig& t = c.thresholds;
    Read(n, "min_overlap", "verification", t.min_overlap);
    Read(n, "min_inlier_share", "verification", t.min_inlier_share);
    Read(n, "min_conditioning", "verification", t.min_conditioning);
    Read(n, "max_coarse_shift_m", "verification", t.max_coarse_shift_m);
    Read(n, "max_coarse_turn_deg", "verification", t.max_coarse_turn_deg);
    if (n && n["min_score"]) {
        Read(n, "min_score", "verification", t.min_score);
        c.min_score = t.min_score;
    }
}

}  // namespace

Status ValidateServerConfig(const ServerConfig& c) {
    auto bad = [](const std::string& m) { return Status::BadInput("config: " + m); };
    if (c.domain < 0 || c.domain > 232) return bad("dds.domain must lie in 0..232");
    for (const auto& partition : c.partitions) {
        // Fast DDS takes '*', '?' and '[' as wildcards; a name with them matches many partitions.
        if (partition.empty() || partition.find_first_of("*?[]") != std::string::npos)
            return bad("dds.partitions: '" + partition +
                       "' is not a partition name (empty or with a wildcard *?[])");
    }
    if (c.queue.worker_threads < 1 || c.queue.worker_threads > 64)
        return bad("queue.worker_threads must lie in 1..64");
    if (c.queue.max_batch < 1 || c.queue.max_batch > 256)
        return bad("queue.max_batch must lie in 1..256");
    if (c.queue.capacity < 1) return bad("queue.capacity must be at least 1");
    if (c.queue.default_deadline_ms < 1 || c.queue.default_deadline_ms > c.queue.max_deadline_ms) {
        return bad("queue.default_deadline_ms must lie in 1..max_deadline_ms");
    }
    if (c.queue.sync_wait_ms < 0) return bad("queue.sync_wait_ms must be >= 0");
    if (c.queue.map_op_capacity < 1) return bad("queue.map_op_capacity must be at least 1");
    if (c.sessions.max_robots < 1) return bad("sessions.max_robots must be at least 1");
    if (!(c.sessions.timeout_s > 0)) return bad("sessions.timeout_s must be positive");
    if (!(c.sessions.max_future_s > 0) || !(c.sessions.restart_back_s > 0))
        return bad("sessions.max_future_s and sessions.restart_back_s must be positive");
    if (c.sessions.ingest_threads < 1 || c.sessions.ingest_threads > 64)
        return bad("sessions.ingest_threads must lie in 1..64");
    if (c.sessions.ingest_queue_per_thread < 1)
        return bad("sessions.ingest_queue_per_thread must be at least 1");
    if (c.sessions.ingest_queue_per_robot < 1)
        return bad("sessions.ingest_queue_per_robot must be at least 1");
    if (c.sessions.max_per_participant < 1)
        return bad("sessions.max_per_participant must be at least 1");
    if (!(c.sessions.probation_s >= 0)) return bad("sessions.probation_s must be >= 0");
    if (c.map_max_bytes < 1024) return bad("map_max_bytes must be at least 1024");
    if (Status s = c.index.Validate(); !s.ok()) return bad(s.message());
    if (!(c.status_period_s > 0)) return bad("status_period_s must be positive");
    if (c.verification.verify_k < 0 || c.verification.verify_k > 64)
        return bad("verification.verify_k must lie in 0..64");
    if (c.verification.stop_after_verified < 0)
        return bad("verification.stop_after_verified must be >= 0 (0 = register all verify_k)");
    if (Status s = c.verification.thresholds.Validate(); !s.ok()) return bad(s.message());
    for (const auto& op : c.map_operations) {
        if (op != "load" && op != "save" && op != "add_current" && op != "info") {
            return bad("map_operations may hold load, save, add_current, info, not '" + op + "'");
        }
    }
    static const std::set<std::string> levels{"trace", "debug",    "info", "warn",
                                              "error", "critical", "off"};
    if (!levels.count(c.log_level))
        return bad("log_level must be one of trace, debug, info, warn, error");
    if (c.model_path.empty()) return bad("no model given (model: or --model)");
    if (Status s = ros2::ValidateRos2Config(c.ros2); !s.ok()) return bad(s.message());
    if (c.model_threads < 0 || c.model_threads > 256)
        return bad("model_threads must lie in 0..256");
    if (c.model_precision != "fp32" && c.model_precision != "bf16" && c.model_precision != "int8" &&
        c.model_precision != "auto")
        return bad("model_precision must be fp32, bf16, int8 or auto, not '" + c.model_precision +
                   "'");
    if (Status s = c.elevation.Validate(); !s.ok()) return bad("elevation: " + s.message());
    if (!c.transport.profiles_xml.empty() && c.transport.participant_profile.empty()) {
        return bad("dds.profiles_xml needs dds.participant_profile");
    }
    if (c.security.dds.enabled) {
        if (auto files = dds::ResolveSecurityFiles(c.security.dds); !files.ok())
            return bad(files.status().message());
        for (const auto& subject : c.security.admin_subjects) {
            if (auto prefix = AuthenticatedPrefixOf(subject); !prefix.ok())
                return bad("security.admin_subjects: " + prefix.status().message());
        }
    } else if (!c.security.admin_subjects.empty()) {
        // Without authentication a participant's identity is whatever it claims.
        return bad("security.admin_subjects needs security.enabled: true");
    }
    return Status::Ok();
}

Result<ServerConfig> LoadServerConfig(const std::string& path) {
    ServerConfig c;
    try {
        const YAML::Node root = YAML::LoadFile(path);
        CheckKeys(root, "",
                  {"server_id", "dds", "model", "model_threads", "model_precision", "map",
                   "map_max_bytes", "allowed_map_dirs", "map_operations", "index", "elevation",
                   "queue", "sessions", "verification", "status_period_s", "warm_up_threads",
                   "log_level", "security", "ros2"});
        Read(root, "server_id", "", c.server_id);
        ReadDds(root["dds"], c);
        Read(root, "model", "", c.model_path);
        Read(root, "model_threads", "", c.model_threads);
        Read(root, "model_precision", "", c.model_precision);
        Read(root, "map", "", c.map_path);
        Read(root, "map_max_bytes", "", c.map_max_bytes);
        Read(root, "allowed_map_dirs", "", c.allowed_map_dirs);
        Read(root, "map_operations", "", c.map_operations);
        ReadSecurity(root["security"], c.security);
        ReadIndex(root["index"], c.index);
        if (root["elevation"]) {
            auto elevation = ObservationConfigFromYaml(root["elevation"], "elevation");
            if (!elevation.ok())
                return Status::BadInput(path + ": " + elevation.status().message());
            c.elevation = std::move(elevation).value();
        }
        ReadQueue(root["queue"], c.queue);
        ReadSessions(root["sessions"], c.sessions);
        ReadVerification(root["verification"], c.verification);
        if (root["ros2"]) {
            auto ros2 = ros2::Ros2ConfigFromYaml(root["ros2"]);
            if (!ros2.ok()) return Status::BadInput(path + ": " + ros2.status().message());
            c.ros2 = std::move(ros2).value();
        }
        Read(root, "status_period_s", "", c.status_period_s);
        Read(root, "warm_up_threads", "", c.warm_up_threads);
        Read(root, "log_level", "", c.log_level);
    } catch (const YAML::BadFile&) {
        return Status::NotFound("cannot read config file " + path);
    } catch (const YAML::Exception& e) {
        return Status::BadInput(path + ": " + e.what());
    } catch (const KeyError& e) {
        return Status::BadInput(path + ": " + e.what());
    }
    return c;
}

}  // namespace coral::server
