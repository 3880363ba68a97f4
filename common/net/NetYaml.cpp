// The one place where NetConfig meets YAML.
#include "common/net/NetYaml.hpp"

#include <yaml-cpp/yaml.h>

#include <set>

namespace coral {
namespace {

template <typename T>
Status Read(const YAML::Node& node, const char* key, T& out) {
    const YAML::Node v = node[key];
    if (!v) return Status::Ok();
    try {
        out = v.as<T>();
    } catch (const YAML::Exception& e) {
        return Status::BadInput(std::string("model.") + key + ": " + e.what());
    }
    return Status::Ok();
}

}  // namespace

Result<NetConfig> NetConfigFromYaml(const YAML::Node& model) {
    if (!model || !model.IsMap()) return Status::BadInput("config needs a `model:` mapping");
    static const std::set<std::string> kKeys = {"preset",
                                                "variant",
                                                "image_width",
                                                "image_height",
                                                "visual_stem_channels",
                                                "visual_channels",
                                                "visual_blocks",
                                                "visual_fpn_channels",
                                                "elevation_rows",
                                                "elevation_cols",
                                                "elevation_cell_size_m",
                                                "elevation_forward",
                                                "structural_convs",
                                                "structural_channels",
                                                "structural_fpn_channels",
                                                "structural_turns",
                                                "netvlad_clusters",
                                                "mlp_hidden",
                                                "descriptor_dim",
                                                "image_mean",
                                                "image_std"};
    for (const auto& kv : model) {
        const std::string key = kv.first.as<std::string>();
        if (!kKeys.count(key)) return Status::BadInput("model: unknown key '" + key + "'");
    }
    std::string preset = "paper";
    if (Status s = Read(model, "preset", preset); !s.ok()) return s;
    Result<NetConfig> base = NetPreset(preset);
    if (!base.ok()) return base.status();
    NetConfig c = base.value();
    std::string variant = ToString(c.variant);
    Status s = Read(model, "variant", variant);
    if (s.ok()) {
        Result<FusionVariant> v = ParseFusionVariant(variant);
        if (!v.ok()) return Status::BadInput("model.variant: " + v.status().message());
        c.variant = v.value();
    }
    if (s.ok()) s = Read(model, "image_width", c.image_width);
    if (s.ok()) s = Read(model, "image_height", c.image_height);
    if (s.ok()) s = Read(model, "visual_stem_channels", c.visual_stem_channels);
    if (s.ok()) s = Read(model, "visual_channels", c.visual_channels);
    if (s.ok()) s = Read(model, "visual_blocks", c.visual_blocks);
    if (s.ok()) s = Read(model, "visual_fpn_channels", c.visual_fpn_channels);
    if (s.ok()) s = Read(model, "elevation_rows", c.elevation_rows);
    if (s.ok()) s = Read(model, "elevation_cols", c.elevation_cols);
    if (s.ok()) s = Read(model, "elevation_cell_size_m", c.elevation_cell_size_m);
    if (s.ok()) s = Read(model, "elevation_forward", c.elevation_forward);
    if (s.ok()) s = Read(model, "structural_convs", c.structural_convs);
    if (s.ok()) s = Read(model, "structural_channels", c.structural_channels);
    if (s.ok()) s = Read(model, "structural_fpn_channels", c.structural_fpn_channels);
    if (s.ok()) s = Read(model, "structural_turns", c.structural_turns);
    if (s.ok()) s = Read(model, "netvlad_clusters", c.netvlad_clusters);
    if (s.ok()) s = Read(model, "mlp_hidden", c.mlp_hidden);
    if (s.ok()) s = Read(model, "descriptor_dim", c.descriptor_dim);
    if (s.ok()) s = Read(model, "image_mean", c.image_mean);
    if (s.ok()) s = Read(model, "image_std", c.image_std);
    if (!s.ok()) return s;
    if (Status v = Validate(c); !v.ok()) return v;
    return c;
}

Result<NetConfig> NetConfigFromYamlText(const std::string& text) {
    try {
        const YAML::Node root = YAML::Load(text);
        return NetConfigFromYaml(root["model"]);
    } catch (const YAML::Exception& e) {
        return Status::BadInput(std::string("model config is not valid YAML: ") + e.what());
    }
}

std::string NetConfigToYamlText(const NetConfig& c) {
    YAML::Emitter out;
    auto seq = [&out](const char* key, const auto& values) {
        out << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginSeq;
        for (const auto& v : values) out << v;
        out << YAML::EndSeq;
    };
    out << YAML::BeginMap << YAML::Key << "model" << YAML::Value << YAML::BeginMap;
    out << YAML::Key << "preset" << YAML::Value << c.preset;
    out << YAML::Key << "variant" << YAML::Value << ToString(c.variant);
    out << YAML::Key << "image_width" << YAML::Value << c.image_width;
    out << YAML::Key << "image_height" << YAML::Value << c.image_height;
    out << YAML::Key << "visual_stem_channels" << YAML::Value << c.visual_stem_channels;
    seq("visual_channels", c.visual_channels);
    seq("visual_blocks", c.visual_blocks);
    out << YAML::Key << "visual_fpn_channels" << YAML::Value << c.visual_fpn_channels;
    out << YAML::Key << "elevation_rows" << YAML::Value << c.elevation_rows;
    out << YAML::Key << "elevation_cols" << YAML::Value << c.elevation_cols;
    out << YAML::Key << "elevation_cell_size_m" << YAML::Value << c.elevation_cell_size_m;
    out << YAML::Key << "elevation_forward" << YAML::Value << c.elevation_forward;
    seq("structural_convs", c.structural_convs);
    seq("structural_channels", c.structural_channels);
    out << YAML::Key << "structural_fpn_channels" << YAML::Value << c.structural_fpn_channels;
    // Written only when on, so the config text (and fingerprint) of older models is unchanged.
    if (c.structural_turns != 1)
        out << YAML::Key << "structural_turns" << YAML::Value << c.structural_turns;
    out << YAML::Key << "netvlad_clusters" << YAML::Value << c.netvlad_clusters;
    out << YAML::Key << "mlp_hidden" << YAML::Value << c.mlp_hidden;
    out << YAML::Key << "descriptor_dim" << YAML::Value << c.descriptor_dim;
    seq("image_mean", c.image_mean);
    seq("image_std", c.image_std);
    out << YAML::EndMap << YAML::EndMap;
    return std::string(out.c_str()) + "\n";
}

}  // namespace coral
