#pragma once
// Configuration of the CORAL-VLAD network (paper Sec. III-B/C). Plain data, no torch types.
// Presets: "paper" (the paper's sizes) and "lite" (trainable on a 2-core CPU in about an hour).
#include <string>
#include <vector>

#include "common/core/Status.hpp"

namespace coral {

// Where and how the projected visual features join the structural stream (paper Sec. III-B).
enum class FusionVariant { kConFour, kSumFour, kConFirst, kSumFirst, kEleOnly, kVisOnly };

const char* ToString(FusionVariant variant);
Result<FusionVariant> ParseFusionVariant(const std::string& name);
bool UsesVision(FusionVariant variant);     // everything but ele-only
bool UsesStructure(FusionVariant variant);  // everything but vis-only

struct NetConfig {
    std::string preset = "paper";
    FusionVariant variant = FusionVariant::kConFour;
    // Visual stream: ResNet18 (stem 7x7 stride 2, no max-pool) + FPN back to stage-1 resolution.
    int image_width = 112;  // [px] network input; camera images are resized to this
    int image_height = 112;
    int visual_stem_channels = 64;
    std::vector<int> visual_channels = {64, 128, 256, 512};  // per ResNet stage
    std::vector<int> visual_blocks = {2, 2, 2, 2};           // basic blocks per stage
    int visual_fpn_channels = 256;
    // Structural stream: groups of 3x3 convs, stride 2 at the start of every group but the first;
    // the last three groups merged FPN-style at the resolution of the third.
    int elevation_rows = 80;  // [cells] must match the elevation image
    int elevation_cols = 80;
    // The rest of the elevation-image geometry the weights were trained on; the server, build-map
    // and eval build their images with these values, whatever their own config says.
    double elevation_cell_size_m = 0.5;
    bool elevation_forward = true;  // true: window ahead of the robot; false: centred on it
    std::vector<int> structural_convs = {2, 4, 4, 6, 6};
    std::vector<int> structural_channels = {64, 64, 128, 192, 256};
    int structural_fpn_channels = 256;
    // Rotation pooling (BEVPlace++, FACTS.md section 12): 1 = off; 2 or 4 = the structural stream
    // (with the projected camera features it fuses) runs on the robot-centred window turned by
    // every multiple of 360/turns degrees, each feature map is turned back and the maps are
    // max-pooled, so the descriptor is exactly the same for the window turned by those angles
    // (2: a street driven the other way). Costs turns x the structural stream; no weights.
    int structural_turns = 1;
    // Aggregation: NetVLAD, then an MLP to the descriptor, L2-normalised.
    int netvlad_clusters = 64;
    int mlp_hidden = 1024;  // 0 = a single linear layer
    int descriptor_dim = 256;
    // Image normalisation applied after BGR->RGB and scaling to 0..1.
    std::vector<float> image_mean = {0.485f, 0.456f, 0.406f};
    std::vector<float> image_std = {0.229f, 0.224f, 0.225f};
};

// "paper" or "lite"; anything else is BadInput.
Result<NetConfig> NetPreset(const std::string& name);
// Consistency checks (list lengths, positive sizes); the message names the offending key.
Status Validate(const NetConfig& config);

}  // namespace coral
