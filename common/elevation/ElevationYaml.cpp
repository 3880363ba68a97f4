#include "common/elevation/ElevationYaml.hpp"

#include <yaml-cpp/yaml.h>

#include <functional>
#include <map>

namespace coral {

namespace {

using Setter = std::function<Status(const YAML::Node&, const std::string& key)>;
using Fields = std::map<std::string, Setter>;

template <typename T>
Setter Number(T& field) {
    return [&field](const YAML::Node& v, const std::string& key) -> Status {
        try {
            if (!v.IsScalar()) throw YAML::Exception(v.Mark(), "not a scalar");
            field = v.as<T>();
            return Status::Ok();
        } catch (const YAML::Exception&) {
            return Status::BadInput(key + ": expected " +
                                    (std::is_integral<T>::value ? "an integer" : "a number") +
                                    (v.IsScalar() ? ", got '" + v.Scalar() + "'" : ""));
        }
    };
}

Setter Bool(bool& field) {
    return [&field](const YAML::Node& v, const std::string& key) -> Status {
        try {
            if (!v.IsScalar()) throw YAML::Exception(v.Mark(), "not a scalar");
            field = v.as<bool>();
            return Status::Ok();
        } catch (const YAML::Exception&) {
            return Status::BadInput(key + ": expected true or false" +
                                    (v.IsScalar() ? ", got '" + v.Scalar() + "'" : ""));
        }
    };
}

Setter Policy(JumpPolicy& field) {
    return [&field](const YAML::Node& v, const std::string& key) -> Status {
        const std::string s = v.IsScalar() ? v.Scalar() : "";
        if (s == "reset") {
            field = JumpPolicy::kReset;
        } else if (s == "reject") {
            field = JumpPolicy::kReject;
        } else {
            return Status::BadInput(key + ": expected reset or reject, got '" + s + "'");
        }
        return Status::Ok();
    };
}

Status Apply(const YAML::Node& node, const std::string& where, const Fields& fields) {
    if (!node || node.IsNull()) return Status::Ok();
    if (!node.IsMap()) return Status::BadInput(where + ": expected a mapping of keys to values");
    for (const auto& kv : node) {
        const std::string key = kv.first.as<std::string>();
        auto it = fields.find(key);
        if (it == fields.end()) {
            std::string known;
            for (const auto& f : fields) known += (known.empty() ? "" : ", ") + f.first;
            return Status::BadInput(where + ": unknown key '" + key + "' (known: " + known + ")");
        }
        Status st = it->second(kv.second, where + "." + key);
        if (!st.ok()) return st;
    }
    return Status::Ok();
}

}  // namespace

Status ParseElevationMapConfig(const YAML::Node& node, const std::string& where,
                               ElevationMapConfig& c) {
    const Fields fields = {
        {"cell_size_m", Number(c.cell_size_m)},
        {"size_cells", Number(c.size_cells)},
        {"sensor_min_radius_m", Number(c.sensor_min_radius_m)},
        {"sensor_beam_constant_m", Number(c.sensor_beam_constant_m)},
        {"sensor_beam_angle_rad", Number(c.sensor_beam_angle_rad)},
        {"min_range_m", Number(c.min_range_m)},
        {"max_range_m", Number(c.max_range_m)},
        {"min_point_height_m", Number(c.min_point_height_m)},
        {"max_point_height_m", Number(c.max_point_height_m)},
        {"min_variance_m2", Number(c.min_variance_m2)},
        {"max_variance_m2", Number(c.max_variance_m2)},
        {"mahalanobis_gate", Number(c.mahalanobis_gate)},
        {"stale_time_s", Number(c.stale_time_s)},
        {"motion_variance_per_m", Number(c.motion_variance_per_m)},
        {"ray_tracing", Bool(c.ray_tracing)},
        {"ray_clear_sigmas", Number(c.ray_clear_sigmas)},
        {"ray_clear_margin_m", Number(c.ray_clear_margin_m)},
        {"ray_end_margin_m", Number(c.ray_end_margin_m)},
        {"ray_azimuth_bins", Number(c.ray_azimuth_bins)},
        {"max_pose_jump_m", Number(c.max_pose_jump_m)},
        {"max_pose_jump_deg", Number(c.max_pose_jump_deg)},
        {"on_pose_jump", Policy(c.on_pose_jump)},
        {"reset_time_backwards_s", Number(c.reset_time_backwards_s)},
    };
    Status st = Apply(node, where, fields);
    if (!st.ok()) return st;
    st = c.Validate();
    return st.ok() ? st : Status::BadInput(where + ": " + st.message());
}

Status ParseElevationImageConfig(const YAML::Node& node, const std::string& where,
                                 ElevationImageConfig& c) {
    const Fields fields = {
        {"rows", Number(c.rows)},
        {"cols", Number(c.cols)},
        {"cell_size_m", Number(c.cell_size_m)},
        {"forward", Bool(c.forward)},
        {"min_height_m", Number(c.min_height_m)},
        {"max_height_m", Number(c.max_height_m)},
        {"fill_unobserved", Bool(c.fill_unobserved)},
    };
    Status st = Apply(node, where, fields);
    if (!st.ok()) return st;
    st = c.Validate();
    return st.ok() ? st : Status::BadInput(where + ": " + st.message());
}

Result<ObservationConfig> ObservationConfigFromYaml(const YAML::Node& node,
                                                    const std::string& where) {
    ObservationConfig config;
    if (!node || node.IsNull()) return config;
    if (!node.IsMap()) return Status::BadInput(where + ": expected a mapping with map and image");
    for (const auto& kv : node) {
        const std::string key = kv.first.as<std::string>();
        if (key != "map" && key != "image")
            return Status::BadInput(where + ": unknown key '" + key + "' (known: image, map)");
    }
    Status st = ParseElevationMapConfig(node["map"], where + ".map", config.map);
    if (!st.ok()) return st;
    st = ParseElevationImageConfig(node["image"], where + ".image", config.image);
    if (!st.ok()) return st;
    // Without an explicit map.size_cells the map grows to hold a wide image window.
    if (!(node["map"] && node["map"].IsMap() && node["map"]["size_cells"]))
        config.GrowMapToWindow();
    st = config.Validate();
    if (!st.ok()) return Status::BadInput(where + ": " + st.message());
    return config;
}

Result<ObservationConfig> LoadObservationConfig(const std::string& path, const std::string& key) {
    YAML::Node root;
    try {
        root = YAML::LoadFile(path);
    } catch (const YAML::BadFile&) {
        return Status::NotFound("cannot read config file " + path);
    } catch (const YAML::Exception& e) {
        return Status::BadInput(path + ": " + e.what());
    }
    if (root.IsNull()) return ObservationConfig{};
    if (!root.IsMap()) return Status::BadInput(path + ": expected a mapping at the top level");
    Result<ObservationConfig> config = ObservationConfigFromYaml(root[key], path + ": " + key);
    return config;
}

}  // namespace coral
