#pragma once
// YAML for the elevation configuration (keys = struct field names):
//   elevation:
//     map:   {cell_size_m: 0.5, size_cells: 200, mahalanobis_gate: 2.5, on_pose_jump: reset, ...}
//     image: {rows: 80, cols: 80, cell_size_m: 0.5, forward: true, min_height_m: -2.0, ...}
// Missing keys keep their defaults; unknown keys and bad values are errors naming the key.
#include <string>

#include "common/core/Status.hpp"
#include "common/elevation/ObservationBuilder.hpp"

namespace YAML {
class Node;
}

namespace coral {

// `where` prefixes error messages ("elevation.map").
Status ParseElevationMapConfig(const YAML::Node& node, const std::string& where,
                               ElevationMapConfig& out);
Status ParseElevationImageConfig(const YAML::Node& node, const std::string& where,
                                 ElevationImageConfig& out);
// node holds optional `map` and `image` sections; the result is validated.
Result<ObservationConfig> ObservationConfigFromYaml(const YAML::Node& node,
                                                    const std::string& where = "elevation");
// Reads `key` (default "elevation") from a YAML file; a missing key gives the defaults.
Result<ObservationConfig> LoadObservationConfig(const std::string& path,
                                                const std::string& key = "elevation");

}  // namespace coral
