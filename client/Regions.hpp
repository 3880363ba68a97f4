#pragma once
// Fleet scale-out (docs/fleet.md): which DDS partitions a client addresses from its pose, and how
// the replies of several servers become one top-k. No DDS types here.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "common/core/Status.hpp"

namespace coral {

struct PlaceMatchResult;
struct RecognizeResult;

// One server's share of a large map: an axis-aligned box in the map frame [m].
struct Region {
    std::string partition;  // the DDS partition its server's coral endpoints are in
    Eigen::Vector2d min_xy = Eigen::Vector2d::Zero();
    Eigen::Vector2d max_xy = Eigen::Vector2d::Zero();
};

struct RegionTable {
    std::vector<Region> regions;
    // A pose within this distance of a region's box also addresses that region, so a robot near
    // a border asks both sides and its sensor data already reaches the server it drives into.
    double margin_m = 0.0;
};

// Errors name the field: "regions[1].max_xy: ...". A region's box must be non-empty and finite,
// its partition a plain name (no wildcard), the margin finite and >= 0.
Status ValidateRegionTable(const RegionTable& table);
// Reads `margin_m: 10` and `regions: [{partition: west, min_xy: [x0, y0], max_xy: [x1, y1]}]`
// and validates it; the error names the file and the field.
Result<RegionTable> LoadRegionTable(const std::string& yaml_path);

// Partitions for a pose at xy [m], sorted and unique: `fixed` plus every region whose box grown
// by the margin holds xy; a pose in none of them addresses every region (a robot off the table
// asks everyone rather than no one).
std::vector<std::string> SelectPartitions(const RegionTable& table,
                                          const std::vector<std::string>& fixed,
                                          const Eigen::Vector2d& xy);
// Every partition the table or `fixed` names, sorted and unique.
std::vector<std::string> AllPartitions(const RegionTable& table,
                                       const std::vector<std::string>& fixed);

// One answer from the replies of several servers to the same request, k best first. The rule:
// the matches of every OK reply are pooled, verified matches (geometrically checked by their
// server) first, then by descriptor distance, ties by server then place id; the first k are kept.
// Distances from different servers are comparable only when they run the same model (the
// fingerprint in their ServerStatus). Status: OK when any reply is OK, else the first reply's.
// Timing and map_version come from the slowest OK reply; `servers` lists who answered.
RecognizeResult MergeReplies(std::vector<RecognizeResult> replies, int k);

}  // namespace coral
