#pragma once
// Tiny network configs and observations for the Net*/Train* tests (fast on 2 cores).
#include <torch/torch.h>
#include <opencv2/core.hpp>
#include <string>

#include "common/elevation/Observation.hpp"
#include "common/net/NetConfig.hpp"

namespace coral::test {

// The largest element-wise difference of two tensors of any dtypes, in double.
inline double MaxAbsDiff(const torch::Tensor& a, const torch::Tensor& b) {
    return (a.to(torch::kDouble) - b.to(torch::kDouble)).abs().max().item<double>();
}

// A parameterised test's name for a fusion variant ("con-four" -> "con_four").
struct VariantTestName {
    template <typename Info>
    std::string operator()(const Info& info) const {
        std::string n = ToString(info.param);
        for (char& ch : n)
            if (ch == '-') ch = '_';
        return n;
    }
};

inline NetConfig TinyNetConfig(FusionVariant variant = FusionVariant::kConFour) {
    NetConfig c;
    c.preset = "lite";  // base preset; every size below overrides it
    c.variant = variant;
    c.image_width = 32;
    c.image_height = 32;
    c.visual_stem_channels = 8;
    c.visual_channels = {8, 8, 16, 16};
    c.visual_blocks = {1, 1, 1, 1};
    c.visual_fpn_channels = 8;
    c.elevation_rows = 32;
    c.elevation_cols = 32;
    c.structural_convs = {2, 2, 2, 2, 2};
    c.structural_channels = {8, 8, 8, 16, 16};
    c.structural_fpn_channels = 8;
    c.netvlad_clusters = 4;
    c.mlp_hidden = 16;
    c.descriptor_dim = 32;
    return c;
}

inline PlaceObservation TinyObservation(const NetConfig& c, uint64_t seed, bool with_image = true) {
    cv::RNG rng(seed);
    PlaceObservation o;
    o.elevation.grey.create(c.elevation_rows, c.elevation_cols, CV_8UC1);
    rng.fill(o.elevation.grey, cv::RNG::UNIFORM, 0, 256);
    if (with_image) {
        o.image.create(48, 64, CV_8UC3);
        rng.fill(o.image, cv::RNG::UNIFORM, 0, 256);
        o.projection.rows = c.elevation_rows;
        o.projection.cols = c.elevation_cols;
        const int cells = c.elevation_rows * c.elevation_cols;
        o.projection.grid_xy.resize(2 * cells);
        o.projection.mask.resize(cells);
        for (int i = 0; i < cells; ++i) {
            o.projection.grid_xy[2 * i] = static_cast<float>(rng.uniform(-1.0, 1.0));
            o.projection.grid_xy[2 * i + 1] = static_cast<float>(rng.uniform(-1.0, 1.0));
            o.projection.mask[i] = rng.uniform(0, 3) > 0 ? 1 : 0;
        }
    }
    return o;
}

}  // namespace coral::test
