#include "common/net/CoralVlad.hpp"

#include <algorithm>
#include <optional>

#include "common/net/BevGather.hpp"
#include "common/net/TensorMemory.hpp"

namespace coral::net {
namespace F = torch::nn::functional;

VisualStreamImpl::VisualStreamImpl(const NetConfig& c) {
    stem = register_module("stem", ConvBn(3, c.visual_stem_channels, 7, 2, true));
    stem->int8_inputs = false;  // the image (Layers.hpp)
    int in = c.visual_stem_channels;
    for (int s = 0; s < 4; ++s) {
        stages->push_back(MakeStage(in, c.visual_channels[s], c.visual_blocks[s], s == 0 ? 1 : 2));
        in = c.visual_channels[s];
    }
    register_module("stages", stages);
    fpn = register_module("fpn", Fpn(c.visual_channels, c.visual_fpn_channels));
}

torch::Tensor VisualStreamImpl::forward(const torch::Tensor& image, const RowsRead& rows_read) {
    std::vector<torch::Tensor> features;
    torch::Tensor x = stem(image);
    for (size_t s = 0; s < stages->size(); ++s) {
        // Moved in: a first block without a shortcut may take its sum in x's memory.
        x = RunStage(*stages[s]->as<torch::nn::SequentialImpl>(), std::move(x));
        features.push_back(x);
    }
    return fpn(features, rows_read);
}

bool StructuralStreamImpl::FusesAt(int group) const {
    switch (variant) {
        case FusionVariant::kConFour:
        case FusionVariant::kSumFour:
            return group >= 1;
        case FusionVariant::kConFirst:
        case FusionVariant::kSumFirst:
            return group == 1;
        default:
            return false;
    }
}

StructuralStreamImpl::StructuralStreamImpl(const NetConfig& c, int visual_channels)
    : variant(c.variant) {
    const bool concat = variant == FusionVariant::kConFour || variant == FusionVariant::kConFirst;
    std::vector<int> out_channels;
    int in = 1;
    for (int g = 0; g < 5; ++g) {
        const int width = c.structural_channels[g];
        torch::nn::Sequential group;
        if (g == 0) {
            for (int i = 0; i < c.structural_convs[0]; ++i) {
                ConvBn conv(i == 0 ? in : width, width, 3, 1, true);
                conv->int8_inputs = false;  // the elevation image's features (Layers.hpp)
                group->push_back(conv);
            }
        } else {
            group = MakeStage(in, width, c.structural_convs[g] / 2, 2);
        }
        groups->push_back(group);
        int out = width;
        if (FusesAt(g)) {
            fusion_index.push_back(static_cast<int>(fusion->size()));
            fusion->push_back(ConvBn(visual_channels, width, 1, 1, true));
            if (concat) out = 2 * width;
        } else {
            fusion_index.push_back(-1);
        }
        out_channels.push_back(out);
        in = out;
    }
    register_module("groups", groups);
    register_module("fusion", fusion);
    fpn = register_module("fpn",
                          Fpn(std::vector<int>{out_channels[2], out_channels[3], out_channels[4]},
                              c.structural_fpn_channels));
}

int StructuralStreamImpl::FusedDepth() const {
    int depth = 0;
    for (int g = 0; g < 5; ++g)
        if (FusesAt(g)) depth = g;  // groups 1..4 each halve the grid (stride 2)
    return depth;
}

torch::Tensor StructuralStreamImpl::forward(const torch::Tensor& elevation,
                                            const torch::Tensor& bev, const torch::Tensor& mask) {
    std::optional<MaskedPyramid> pooled;
    if (bev.defined()) pooled.emplace(bev, mask);
    return Run(elevation, [&](const torch::Tensor& x) {
        // Pooled in fp32 (the mask's mean), convolved in the stream's format.
        return pooled->At(x.size(2), x.size(3))
            .to(x.scalar_type())
            .contiguous(x.suggest_memory_format());
    });
}

torch::Tensor StructuralStreamImpl::forward(const torch::Tensor& elevation,
                                            const BevPyramid& pyramid) {
    return Run(elevation, [&](const torch::Tensor& x) {
        torch::Tensor v = pyramid.At(x.size(2), x.size(3));
        TORCH_CHECK(v.defined() && v.scalar_type() == x.scalar_type(),
                    "BevPyramid has no level of ", x.size(2), " x ", x.size(3), " in ",
                    x.scalar_type());
        return v;
    });
}

torch::Tensor StructuralStreamImpl::Run(
    const torch::Tensor& elevation,
    const std::function<torch::Tensor(const torch::Tensor&)>& pooled_at) {
    const bool concat = variant == FusionVariant::kConFour || variant == FusionVariant::kConFirst;
    std::vector<torch::Tensor> merged;
    torch::Tensor x = elevation;
    for (int g = 0; g < 5; ++g) {
        x = RunStage(*groups[g]->as<torch::nn::SequentialImpl>(), std::move(x));
        if (fusion_index[g] >= 0) {
            // V_i = Conv1x1(Pool(V)) matched to S_i, then F_i = [V_i, S_i] or V_i + S_i.
            torch::Tensor v = fusion[fusion_index[g]]->as<ConvBnImpl>()->forward(pooled_at(x));
            x = concat ? torch::cat({x, v}, 1) : x + v;
        }
        if (g >= 2) merged.push_back(x);
    }
    return fpn(merged);
}

CoralVladImpl::CoralVladImpl(const NetConfig& c) : config(c) {
    UseTensorMemoryCache();  // forward passes reuse their tensors' memory (TensorMemory.hpp)
    int vlad_dim = c.structural_fpn_channels;
    if (UsesVision(c.variant)) visual = register_module("visual", VisualStream(c));
    if (UsesStructure(c.variant)) {
        structural = register_module("structural", StructuralStream(c, c.visual_fpn_channels));
    } else {
        vlad_dim = c.visual_fpn_channels;  // vis-only: NetVLAD over the image feature map
    }
    vlad = register_module("vlad", NetVlad(vlad_dim, c.netvlad_clusters));
    const int vlad_out = vlad_dim * c.netvlad_clusters;
    mlp = torch::nn::Sequential();
    if (c.mlp_hidden > 0) {
        mlp->push_back(torch::nn::Linear(vlad_out, c.mlp_hidden));
        mlp->push_back(torch::nn::ReLU());
        mlp->push_back(torch::nn::Linear(c.mlp_hidden, c.descriptor_dim));
    } else {
        mlp->push_back(torch::nn::Linear(vlad_out, c.descriptor_dim));
    }
    register_module("mlp", mlp);
    // Zero biases: with default ones the last bias outweighs W * h, so every descriptor would
    // start as normalize(bias), i.e. all alike (the lazy loss then sits at alpha + beta).
    torch::NoGradGuard no_grad;
    for (auto& p : mlp->named_parameters())
        if (p.key().find("bias") != std::string::npos) p.value().zero_();
}

torch::Tensor CoralVladImpl::ToStream(const torch::Tensor& t) const {
    return t.to(streams.dtype)
        .contiguous(streams.channels_last ? torch::MemoryFormat::ChannelsLast
                                          : torch::MemoryFormat::Contiguous);
}

namespace {
// fp32 in the stream's layout (NetVLAD and the projection take either; an NHWC map made NCHW
// cost 85 us per pass of the paper preset).
torch::Tensor FromStream(const torch::Tensor& t) { return t.to(torch::kFloat); }
}  // namespace

torch::Tensor CoralVladImpl::Project(const torch::Tensor& visual_features,
                                     const NetInput& in) const {
    // NHWC BEV features with channels_last streams: the fused groups' pooling is ~9x faster on
    // them, and the oneDNN convolutions take NHWC. (Before the convolutions ran on oneDNN, large
    // maps stayed NCHW: paper batch 8 was then faster so; now NHWC is, 51.8 against 74.8 ms per
    // descriptor, bench/README.md.)
    const bool nhwc = streams.channels_last;
    if (!visual_features.requires_grad() && !in.grid.requires_grad())
        return GatherToBev(visual_features, in.grid, in.mask, nhwc);  // inference
    torch::Tensor bev = ProjectToBev(FromStream(visual_features), in.grid, in.mask);
    return nhwc ? bev.contiguous(torch::MemoryFormat::ChannelsLast) : bev;
}

bool CoralVladImpl::UsesBevPyramid(const torch::Tensor& visual_features, const NetInput& in) const {
    // Inference with NHWC streams of a type BevPyramid writes.
    return bev_pyramid && structural && !visual_features.requires_grad() &&
           !in.grid.requires_grad() && streams.channels_last &&
           (streams.dtype == torch::kFloat || streams.dtype == torch::kBFloat16) &&
           BevPyramid::Serves(in.grid.size(1), in.grid.size(2), structural->FusedDepth(),
                              std::max(1, config.structural_turns));
}

BevPyramid CoralVladImpl::MakeBevPyramid(const torch::Tensor& visual_features,
                                         const NetInput& in) const {
    return BevPyramid(visual_features, in.grid, in.mask, std::max(1, config.structural_turns),
                      structural->FusedDepth(), streams.dtype);
}

RowsRead CoralVladImpl::VisualRowsRead(const NetInput& in) const {
    // Without a structural stream (vis-only) NetVLAD reads the whole map.
    if (!sampled_rows || is_training() || in.grid.requires_grad() || !structural) return {};
    const torch::Tensor grid = in.grid, mask = in.mask;
    return [grid, mask](int64_t height, int64_t width) {
        return TappedRows(grid, mask, height, width);
    };
}

torch::Tensor CoralVladImpl::Features(const NetInput& in, const torch::Tensor& visual_features) {
    auto seen = [&] {
        return visual_features.defined() ? visual_features
                                         : visual(ToStream(in.image), VisualRowsRead(in));
    };
    if (config.variant == FusionVariant::kVisOnly) return FromStream(seen());
    const int turns = std::max(1, config.structural_turns);
    std::optional<BevPyramid> pyramid;
    torch::Tensor bev, mask;
    if (config.variant != FusionVariant::kEleOnly) {
        const torch::Tensor v = seen();
        if (UsesBevPyramid(v, in)) {
            pyramid = MakeBevPyramid(v, in);
        } else {
            bev = Project(v, in);
            mask = in.mask;
        }
    }
    auto run = [&](const torch::Tensor& elevation, const torch::Tensor& b, const torch::Tensor& m) {
        return pyramid ? structural->forward(elevation, *pyramid)
                       : structural->forward(elevation, b, m);
    };
    if (turns <= 1) return FromStream(run(ToStream(in.elevation), bev, mask));
    // Rotation pooling: all turned copies in one batch (turn k = k * 4/turns quarter turns of the
    // cell grid), each feature map turned back, then the element-wise max. Turning the input by
    // one step permutes the copies and turns the pooled map, so NetVLAD's sum over cells (and
    // the descriptor) is unchanged.
    const int64_t step = 4 / turns;
    // rot90 by 0 would copy.
    auto turn = [](const torch::Tensor& t, int64_t k) {
        return k == 0 ? t : torch::rot90(t, k, {2, 3});
    };
    auto stack = [&](const torch::Tensor& t) {
        if (!t.defined()) return t;
        std::vector<torch::Tensor> copies;
        for (int k = 0; k < turns; ++k) copies.push_back(turn(t, k * step));
        return torch::cat(copies, 0);
    };
    const torch::Tensor all = run(ToStream(stack(in.elevation)), stack(bev), stack(mask));
    const int64_t batch = in.elevation.size(0);
    torch::Tensor pooled;
    for (int k = 0; k < turns; ++k) {
        torch::Tensor f = turn(all.narrow(0, k * batch, batch), -k * step);
        pooled = pooled.defined() ? torch::max(pooled, f) : f;
    }
    return FromStream(pooled);
}

torch::Tensor CoralVladImpl::forward(const NetInput& in, const torch::Tensor& visual_features) {
    torch::Tensor v = vlad(Features(in, visual_features));
    const int64_t batch = v.size(0);
    const double hidden = config.mlp_hidden > 0 ? config.mlp_hidden : 0;
    FlopScope::Add(2.0 * batch *
                   (hidden > 0 ? v.size(1) * hidden + hidden * config.descriptor_dim
                               : v.size(1) * config.descriptor_dim));
    return F::normalize(Mlp(v), F::NormalizeFuncOptions().dim(1));
}

void CoralVladImpl::train(bool on) {
    if (on) low_mlp.clear();  // the weights change again
    torch::nn::Module::train(on);
}

torch::Tensor CoralVladImpl::Mlp(const torch::Tensor& v) {
    // Up to kMlpRowsAsVectors rows in inference: each layer a matrix-vector product per row.
    // OpenBLAS 0.3.21 runs a GEMM of a few rows as a whole GEMM, packing the 4 MB weight matrix
    // on every call (bench/README.md); more rows amortise the packing.
    const int64_t rows = v.size(0);
    if (!low_mlp.empty() && !v.requires_grad() && !is_training()) {
        torch::Tensor x = v;
        for (const auto& layer : low_mlp)
            if (x.defined()) x = layer->Run(x);
        if (x.defined()) return x;  // else a layer without a kernel: the fp32 layers below
    }
    if (rows > kMlpRowsAsVectors || v.requires_grad() || is_training()) return mlp->forward(v);
    for (const auto& m : mlp->children())
        if (!m->as<torch::nn::LinearImpl>() && !m->as<torch::nn::ReLUImpl>())
            return mlp->forward(v);
    std::vector<torch::Tensor> out;
    for (int64_t i = 0; i < rows; ++i) {
        torch::Tensor x = v[i];
        for (const auto& m : mlp->children()) {
            if (auto* linear = m->as<torch::nn::LinearImpl>())
                x = linear->bias.defined() ? torch::addmv(linear->bias, linear->weight, x)
                                           : torch::mv(linear->weight, x);
            else
                x = torch::relu(x);
        }
        out.push_back(x);
    }
    return torch::stack(out);
}

namespace {

// The weights of MakeStage(in, out, blocks, stride): blocks basic blocks of two 3x3 convolutions.
double StageWeights(double in, double out, double blocks) {
    return blocks < 1 ? 0 : 9 * in * out + 9 * out * out * (2 * blocks - 1);
}

}  // namespace

// Mirrors the constructors above.
double MinParameterCount(const NetConfig& c) {
    double n = 0;
    if (UsesVision(c.variant)) {
        n += 3.0 * 49 * c.visual_stem_channels;
        double in = c.visual_stem_channels;
        for (size_t s = 0; s < c.visual_channels.size() && s < c.visual_blocks.size(); ++s) {
            n += StageWeights(in, c.visual_channels[s], c.visual_blocks[s]);
            in = c.visual_channels[s];
            n += in * c.visual_fpn_channels;  // FPN lateral
        }
        n += 9.0 * c.visual_fpn_channels * c.visual_fpn_channels;  // FPN smooth
    }
    double vlad_dim = c.visual_fpn_channels;
    if (UsesStructure(c.variant)) {
        const bool concat =
            c.variant == FusionVariant::kConFour || c.variant == FusionVariant::kConFirst;
        const bool fuses_all =
            c.variant == FusionVariant::kConFour || c.variant == FusionVariant::kSumFour;
        const bool fuses_first =
            c.variant == FusionVariant::kConFirst || c.variant == FusionVariant::kSumFirst;
        double in = 1;
        for (size_t g = 0; g < c.structural_channels.size() && g < c.structural_convs.size(); ++g) {
            const double width = c.structural_channels[g];
            if (g == 0)
                n += c.structural_convs[0] < 1
                         ? 0
                         : 9 * width * (1 + width * (c.structural_convs[0] - 1));
            else
                n += StageWeights(in, width, c.structural_convs[g] / 2);
            double out = width;
            if ((fuses_all && g >= 1) || (fuses_first && g == 1)) {
                n += double(c.visual_fpn_channels) * width;
                if (concat) out = 2 * width;
            }
            if (g >= 2) n += out * c.structural_fpn_channels;  // FPN lateral
            in = out;
        }
        n += 9.0 * c.structural_fpn_channels * c.structural_fpn_channels;
        vlad_dim = c.structural_fpn_channels;
    }
    n += 2 * vlad_dim * c.netvlad_clusters;  // assignment convolution and centroids
    const double vlad_out = vlad_dim * c.netvlad_clusters;
    n += c.mlp_hidden > 0 ? vlad_out * c.mlp_hidden + double(c.mlp_hidden) * c.descriptor_dim
                          : vlad_out * c.descriptor_dim;
    return n;
}

int64_t CountParameters(torch::nn::Module& module) {
    int64_t n = 0;
    for (const auto& p : module.parameters()) n += p.numel();
    return n;
}

}  // namespace coral::net
