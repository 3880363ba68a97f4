#include "client/tool/ToolCommand.hpp"

#include <cmath>
#include <iostream>

#include "common/registration/Pose2.hpp"

namespace coral::clienttool {

void AddDdsOptions(CLI::App* sub, DdsOptions& o, bool json_flag) {
    sub->add_option("--domain", o.domain, "DDS domain id of the server")
        ->check(CLI::Range(0, 232))
        ->capture_default_str();
    sub->add_option("--prefix", o.prefix, "Topic prefix of the server")->capture_default_str();
    sub->add_option("--transport", o.transport, "DDS transports: shm+udp, shm or udp")
        ->check(CLI::IsMember({"shm+udp", "shm", "udp"}))
        ->capture_default_str();
    sub->add_option("--interface", o.interfaces,
                    "Address UDP may use (repeat; add 127.0.0.1 for loopback peers)");
    sub->add_option("--peer", o.peers,
                    "Initial peer address for discovery without multicast (repeat)");
    sub->add_option("--dds-xml", o.profiles_xml,
                    "Fast DDS XML profiles file (overrides the transport options)")
        ->check(CLI::ExistingFile);
    sub->add_option("--dds-profile", o.profile, "Participant profile name in --dds-xml");
    sub->add_option("--enclave", o.enclave,
                    "DDS Security: this client's enclave folder made by scripts/make-keystore "
                    "(cert, key, CA, governance, permissions); turns security on")
        ->check(CLI::ExistingDirectory);
    sub->add_option("--partition", o.partitions,
                    "DDS partition of the server(s) to address (repeat; default: the default "
                    "partition)");
    sub->add_option("--regions", o.regions_file,
                    "Region table YAML (margin_m, regions: [{partition, min_xy, max_xy}]): the "
                    "pose of each published scan picks the servers (docs/fleet.md)")
        ->check(CLI::ExistingFile);
    sub->add_option("--discovery-ms", o.discovery_ms,
                    "How long to wait for the server to be discovered [ms]")
        ->check(CLI::Range(0, 600000))
        ->capture_default_str();
    if (json_flag) sub->add_flag("--json", o.json, "Print the result as JSON on stdout");
}

ClientConfig MakeClientConfig(const DdsOptions& o, const std::string& client_id) {
    ClientConfig c;
    c.domain = o.domain;
    c.topic_prefix = o.prefix;
    c.client_id = client_id;
    if (!dds::ParseTransportKind(o.transport, c.transport.kind)) {
        throw CLI::ValidationError("--transport", "must be shm+udp, shm or udp");
    }
    c.transport.udp_interfaces = o.interfaces;
    c.transport.initial_peers = o.peers;
    c.transport.profiles_xml = o.profiles_xml;
    c.transport.participant_profile = o.profile;
    if (!o.profiles_xml.empty() && o.profile.empty()) {
        throw CLI::ValidationError("--dds-profile", "is needed with --dds-xml");
    }
    for (const auto& partition : o.partitions) {
        if (partition.empty() || partition.find_first_of("*?[]") != std::string::npos)
            throw CLI::ValidationError("--partition", "'" + partition +
                                                          "' is not a partition name (empty or "
                                                          "with a wildcard *?[])");
    }
    c.partitions = o.partitions;
    if (!o.regions_file.empty()) {
        auto table = LoadRegionTable(o.regions_file);
        if (!table.ok()) throw CLI::ValidationError("--regions", table.status().message());
        c.regions = *table;
    }
    if (!o.enclave.empty()) {
        c.security.enabled = true;
        c.security.enclave = o.enclave;
        auto files = dds::ResolveSecurityFiles(c.security, "--enclave");
        if (!files.ok()) throw CLI::ValidationError("--enclave", files.status().message());
    }
    return c;
}

int ExitCodeFor(const coral::Status& status) {
    switch (status.code()) {
        case StatusCode::kOk:
            return 0;
        case StatusCode::kTimeout:
            return 4;
        case StatusCode::kBadInput:
            return 2;
        default:
            return 3;
    }
}

int Report(const DdsOptions& options, const nlohmann::json& j, const std::string& text,
           const coral::Status& status) {
    if (options.json) {
        std::cout << j.dump(2) << "\n";
    } else {
        std::cout << text;
        if (!status.ok()) std::cerr << "coral-client: " << status.ToString() << "\n";
    }
    return ExitCodeFor(status);
}

// x, y, z [m] and yaw [deg] of a relative pose.
nlohmann::json PoseJson(const Eigen::Isometry3d& T) {
    const Eigen::Vector3d t = T.translation();
    const double yaw = YawOf(T.linear()) * 180.0 / M_PI;
    return {{"x", t.x()}, {"y", t.y()}, {"z", t.z()}, {"yaw_deg", yaw}};
}

nlohmann::json ToJson(const RecognizeResult& r) {
    nlohmann::json j;
    j["status"] = ToString(r.status.code());
    j["message"] = r.status.message();
    j["replied"] = r.replied;
    j["request_id"] = r.request_id;
    j["map_version"] = r.map_version;
    j["latency_ms"] = r.latency_ms;
    j["servers"] = r.servers;
    j["server"] = {{"queue_ms", r.server.queue_ms},     {"elevation_ms", r.server.elevation_ms},
                   {"network_ms", r.server.network_ms}, {"search_ms", r.server.search_ms},
                   {"total_ms", r.server.total_ms},     {"batch_size", r.server.batch_size},
                   {"verify_ms", r.server.verify_ms}};
    j["matches"] = nlohmann::json::array();
    for (const auto& m : r.matches) {
        const Eigen::Vector3d t = m.T_world_place.translation();
        j["matches"].push_back(
            {{"place_id", m.place_id},
             {"distance", m.distance},
             {"confidence", m.confidence},
             {"accepted", m.accepted},
             {"source_run", m.source_run},
             {"source_frame", m.source_frame},
             {"position", {t.x(), t.y(), t.z()}},
             {"verified", m.verified},
             {"server_id", m.server_id},
             {"T_place_query", PoseJson(m.T_place_query)},
             {"query_position",
              {m.T_world_query().translation().x(), m.T_world_query().translation().y(),
               m.T_world_query().translation().z()}}});
    }
    return j;
}

nlohmann::json ToJson(const MapResult& r) {
    return {{"status", ToString(r.status.code())},
            {"message", r.status.message()},
            {"replied", r.replied},
            {"map_version", r.map_version},
            {"num_places", r.num_places},
            {"model_fingerprint", r.model_fingerprint},
            {"map_path", r.map_path}};
}

nlohmann::json ToJson(const ServerStatusInfo& s) {
    return {{"server_id", s.server_id},
            {"uptime_s", s.uptime_s},
            {"map_version", s.map_version},
            {"num_places", s.num_places},
            {"model_fingerprint", s.model_fingerprint},
            {"robots", s.robots},
            {"queue_depth", s.queue_depth},
            {"queue_capacity", s.queue_capacity},
            {"latency_ms",
             {{"p50", s.p50_ms},
              {"p90", s.p90_ms},
              {"p99", s.p99_ms},
              {"max", s.max_ms},
              {"count", s.latency_count}}},
            {"requests_total", s.requests_total},
            {"rejected_total", s.rejected_total},
            {"max_deadline_ms", s.max_deadline_ms}};
}

}  // namespace coral::clienttool
