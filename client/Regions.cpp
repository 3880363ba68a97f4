#include "client/Regions.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "client/Client.hpp"

namespace coral {

namespace {

bool PlainName(const std::string& name) {
    // Fast DDS takes '*', '?' and '[' as wildcards: such a name would match many partitions.
    return !name.empty() && name.find_first_of("*?[]") == std::string::npos;
}

}  // namespace

Status ValidateRegionTable(const RegionTable& table) {
    if (!std::isfinite(table.margin_m) || table.margin_m < 0)
        return Status::BadInput("margin_m must be a finite distance >= 0 [m]");
    for (size_t i = 0; i < table.regions.size(); ++i) {
        const Region& r = table.regions[i];
        const std::string field = "regions[" + std::to_string(i) + "]";
        if (!PlainName(r.partition))
            return Status::BadInput(field + ".partition: '" + r.partition +
                                    "' is not a partition name (empty or with a wildcard *?[])");
        if (!r.min_xy.allFinite()) return Status::BadInput(field + ".min_xy: not finite");
        if (!r.max_xy.allFinite()) return Status::BadInput(field + ".max_xy: not finite");
        if (!(r.max_xy.array() > r.min_xy.array()).all())
            return Status::BadInput(field + ".max_xy: must exceed min_xy in x and y");
    }
    return Status::Ok();
}

Result<RegionTable> LoadRegionTable(const std::string& yaml_path) {
    auto bad = [&](const std::string& m) { return Status::BadInput(yaml_path + ": " + m); };
    YAML::Node root;
    try {
        root = YAML::LoadFile(yaml_path);
    } catch (const YAML::BadFile&) {
        return Status::NotFound(yaml_path + ": cannot read the region table");
    } catch (const YAML::Exception& e) {
        return bad(std::string("not YAML: ") + e.what());
    }
    if (!root.IsMap()) return bad("must be a map with `regions:` (and `margin_m:`)");
    RegionTable table;
    try {
        for (const auto& key : root) {
            const auto name = key.first.as<std::string>();
            if (name != "regions" && name != "margin_m") return bad("unknown key '" + name + "'");
        }
        if (root["margin_m"]) table.margin_m = root["margin_m"].as<double>();
        const YAML::Node list = root["regions"];
        if (!list || !list.IsSequence() || list.size() == 0)
            return bad("regions: a list of {partition, min_xy, max_xy} is needed");
        for (size_t i = 0; i < list.size(); ++i) {
            const std::string field = "regions[" + std::to_string(i) + "]";
            const YAML::Node n = list[i];
            if (!n.IsMap()) return bad(field + ": must be a map");
            for (const auto& key : n) {
                const auto name = key.first.as<std::string>();
                if (name != "partition" && name != "min_xy" && name != "max_xy")
                    return bad(field + ": unknown key '" + name + "'");
            }
            Region r;
            if (!n["partition"]) return bad(field + ".partition: missing");
            r.partition = n["partition"].as<std::string>();
            for (const char* corner : {"min_xy", "max_xy"}) {
                const YAML::Node v = n[corner];
                if (!v || !v.IsSequence() || v.size() != 2)
                    return bad(field + "." + corner + ": must be [x, y] in metres");
                Eigen::Vector2d& xy = std::string(corner) == "min_xy" ? r.min_xy : r.max_xy;
                xy = {v[0].as<double>(), v[1].as<double>()};
            }
            table.regions.push_back(r);
        }
    } catch (const YAML::Exception& e) {
        return bad(std::string("bad value: ") + e.what());
    }
    if (Status s = ValidateRegionTable(table); !s.ok()) return bad(s.message());
    return table;
}

std::vector<std::string> AllPartitions(const RegionTable& table,
                                       const std::vector<std::string>& fixed) {
    std::set<std::string> all(fixed.begin(), fixed.end());
    for (const Region& r : table.regions) all.insert(r.partition);
    return {all.begin(), all.end()};
}

std::vector<std::string> SelectPartitions(const RegionTable& table,
                                          const std::vector<std::string>& fixed,
                                          const Eigen::Vector2d& xy) {
    std::set<std::string> selected(fixed.begin(), fixed.end());
    bool inside_any = false;
    for (const Region& r : table.regions) {
        const Eigen::Array2d lo = r.min_xy.array() - table.margin_m;
        const Eigen::Array2d hi = r.max_xy.array() + table.margin_m;
        if ((xy.array() >= lo).all() && (xy.array() <= hi).all()) {
            selected.insert(r.partition);
            inside_any = true;
        }
    }
    if (!inside_any) return AllPartitions(table, fixed);
    return {selected.begin(), selected.end()};
}

RecognizeResult MergeReplies(std::vector<RecognizeResult> replies, int k) {
    RecognizeResult merged;
    if (replies.empty()) {
        merged.status = Status::Timeout("no reply from coral-server within the timeout");
        return merged;
    }
    merged.request_id = replies.front().request_id;
    merged.status = replies.front().status;
    const RecognizeResult* slowest = nullptr;
    for (auto& r : replies) {
        merged.replied = merged.replied || r.replied;
        merged.latency_ms = std::max(merged.latency_ms, r.latency_ms);
        for (auto& id : r.servers) merged.servers.push_back(id);
        if (!r.status.ok()) continue;
        if (!slowest || r.server.total_ms > slowest->server.total_ms) slowest = &r;
        for (auto& m : r.matches) merged.matches.push_back(m);
    }
    if (slowest) {
        merged.status = Status::Ok();
        merged.map_version = slowest->map_version;
        merged.server = slowest->server;
    }
    std::stable_sort(merged.matches.begin(), merged.matches.end(),
                     [](const PlaceMatchResult& a, const PlaceMatchResult& b) {
                         if (a.verified != b.verified) return a.verified;
                         if (a.distance != b.distance) return a.distance < b.distance;
                         if (a.server_id != b.server_id) return a.server_id < b.server_id;
                         return a.place_id < b.place_id;
                     });
    if (static_cast<int>(merged.matches.size()) > std::max(k, 0))
        merged.matches.resize(std::max(k, 0));
    return merged;
}

}  // namespace coral
