#include "common/net/NetConfig.hpp"

namespace coral {
namespace {

struct VariantName {
    FusionVariant variant;
    const char* name;
};
constexpr VariantName kVariants[] = {
    {FusionVariant::kConFour, "con-four"},   {FusionVariant::kSumFour, "sum-four"},
    {FusionVariant::kConFirst, "con-first"}, {FusionVariant::kSumFirst, "sum-first"},
    {FusionVariant::kEleOnly, "ele-only"},   {FusionVariant::kVisOnly, "vis-only"},
};

Status CheckPositive(const std::vector<int>& values, const char* key) {
    for (int v : values)
        if (v <= 0) return Status::BadInput(std::string("model.") + key + ": values must be > 0");
    return Status::Ok();
}

}  // namespace

const char* ToString(FusionVariant variant) {
    for (const auto& v : kVariants)
        if (v.variant == variant) return v.name;
    return "unknown";
}

Result<FusionVariant> ParseFusionVariant(const std::string& name) {
    for (const auto& v : kVariants)
        if (name == v.name) return v.variant;
    return Status::BadInput("unknown fusion variant '" + name +
                            "' (con-four, sum-four, con-first, sum-first, ele-only, vis-only)");
}

bool UsesVision(FusionVariant variant) { return variant != FusionVariant::kEleOnly; }
bool UsesStructure(FusionVariant variant) { return variant != FusionVariant::kVisOnly; }

Result<NetConfig> NetPreset(const std::string& name) {
    NetConfig c;  // defaults are the paper's sizes
    if (name == "paper") return c;
    if (name == "lite") {
        // About 40x fewer multiply-adds than "paper" (see docs/net.md for measured figures).
        c.preset = "lite";
        c.image_width = 64;
        c.image_height = 64;
        c.visual_stem_channels = 16;
        c.visual_channels = {16, 32, 64, 96};
        c.visual_fpn_channels = 32;
        c.structural_channels = {16, 24, 32, 48, 64};
        c.structural_fpn_channels = 64;
        c.netvlad_clusters = 32;
        c.mlp_hidden = 512;
        return c;
    }
    return Status::BadInput("unknown model preset '" + name + "' (paper, lite)");
}

Status Validate(const NetConfig& c) {
    if (c.image_width < 16 || c.image_height < 16)
        return Status::BadInput("model.image_width/image_height must be >= 16");
    if (c.elevation_rows < 16 || c.elevation_cols < 16)
        return Status::BadInput("model.elevation_rows/elevation_cols must be >= 16");
    if (c.visual_channels.size() != 4 || c.visual_blocks.size() != 4)
        return Status::BadInput(
            "model.visual_channels and model.visual_blocks need 4 values (ResNet stages)");
    if (c.structural_convs.size() != 5 || c.structural_channels.size() != 5)
        return Status::BadInput(
            "model.structural_convs and model.structural_channels need 5 values");
    for (size_t g = 1; g < 5; ++g)
        if (c.structural_convs[g] % 2 != 0)
            return Status::BadInput(
                "model.structural_convs: groups 2..5 are residual pairs, counts must be even");
    Status s = CheckPositive(c.visual_channels, "visual_channels");
    if (s.ok()) s = CheckPositive(c.visual_blocks, "visual_blocks");
    if (s.ok()) s = CheckPositive(c.structural_convs, "structural_convs");
    if (s.ok()) s = CheckPositive(c.structural_channels, "structural_channels");
    if (!s.ok()) return s;
    if (c.visual_stem_channels <= 0 || c.visual_fpn_channels <= 0 || c.structural_fpn_channels <= 0)
        return Status::BadInput("model: stem and FPN channel counts must be > 0");
    if (c.netvlad_clusters <= 0) return Status::BadInput("model.netvlad_clusters must be > 0");
    if (c.mlp_hidden < 0) return Status::BadInput("model.mlp_hidden must be >= 0");
    if (c.descriptor_dim <= 0) return Status::BadInput("model.descriptor_dim must be > 0");
    if (c.image_mean.size() != 3 || c.image_std.size() != 3)
        return Status::BadInput("model.image_mean and model.image_std need 3 values (R, G, B)");
    for (float v : c.image_std)
        if (v <= 0.f) return Status::BadInput("model.image_std values must be > 0");
    // The structural stream halves the grid four times.
    if (c.elevation_rows % 16 != 0 || c.elevation_cols % 16 != 0)
        return Status::BadInput(
            "model.elevation_rows/cols must be multiples of 16 (four stride-2 groups)");
    if (c.image_width % 16 != 0 || c.image_height % 16 != 0)
        return Status::BadInput("model.image_width/height must be multiples of 16");
    if (c.structural_turns != 1 && c.structural_turns != 2 && c.structural_turns != 4)
        return Status::BadInput("model.structural_turns must be 1, 2 or 4");
    if (c.structural_turns > 1) {
        if (!UsesStructure(c.variant))
            return Status::BadInput(
                "model.structural_turns needs a structural stream (not vis-only)");
        if (c.structural_turns == 4 && c.elevation_rows != c.elevation_cols)
            return Status::BadInput(
                "model.structural_turns: 4 needs a square window (elevation_rows = "
                "elevation_cols)");
    }
    return Status::Ok();
}

}  // namespace coral
