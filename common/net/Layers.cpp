#include "common/net/Layers.hpp"

#include "common/net/NetVladInference.hpp"

#include <optional>

namespace coral::net {
namespace F = torch::nn::functional;
namespace {
thread_local FlopScope* g_scope = nullptr;

// ReLU in place. bf16 through its int16 view: a bf16 is negative exactly when its int16 bits are
// (the sign bit), so clamping the bits at 0 is the ReLU, in native int16 vector instructions
// (libtorch 1.13's bf16 ReLU converts every element to float and back, ten times slower).
torch::Tensor ReluInPlace(torch::Tensor y) {
    if (y.scalar_type() == torch::kBFloat16) {
        y.view(torch::kShort).relu_();
        return y;
    }
    return torch::relu_(y);
}

// ConvBn's padding: kernel / 2 on both axes, as its constructor sets it.
int64_t PaddingOf(const torch::nn::detail::ConvNdOptions<2>& o) {
    return o.kernel_size()->at(0) / 2;
}

void CountConv(const torch::nn::Conv2d& conv, const torch::Tensor& out) {
    if (!g_scope) return;
    const auto& w = conv->weight;  // [out, in, kh, kw]
    FlopScope::Add(2.0 * w.size(1) * w.size(2) * w.size(3) * out.numel());
}
}  // namespace

FlopScope::FlopScope() : previous_(g_scope) { g_scope = this; }
FlopScope::~FlopScope() { g_scope = previous_; }
void FlopScope::Add(double flops) {
    if (g_scope) g_scope->flops_ += flops;
}

ConvBnImpl::ConvBnImpl(int in, int out, int kernel, int stride, bool relu_) : relu(relu_) {
    conv = register_module("conv", torch::nn::Conv2d(torch::nn::Conv2dOptions(in, out, kernel)
                                                         .stride(stride)
                                                         .padding(kernel / 2)
                                                         .bias(false)));
    bn = register_module("bn", torch::nn::BatchNorm2d(out));
}

torch::Tensor ConvBnImpl::forward(const torch::Tensor& x) { return Apply(x, nullptr, relu); }

torch::Tensor ConvBnImpl::ForwardPlus(const torch::Tensor& x, torch::Tensor acc, bool relu_after) {
    return Apply(x, &acc, relu_after);
}

torch::Tensor ConvBnImpl::ForwardRows(const torch::Tensor& x, const std::vector<RowBand>& rows) {
    if (folded_weight.defined() && !is_training() && onednn) {
        torch::Tensor y = onednn->RunRows(x, rows);
        if (y.defined()) {
            CountConv(conv, y);  // as the whole map: FLOPs are the network's, not the band's
            return y;
        }
    }
    return forward(x);
}

torch::Tensor ConvBnImpl::Apply(const torch::Tensor& x, torch::Tensor* acc, bool relu_out,
                                const OnednnConv::Quantized* quantized) {
    if (folded_weight.defined() && !is_training()) {  // inference
        if (onednn) {
            torch::Tensor y = onednn->Run(x, acc, relu_out, quantized);
            if (y.defined()) {
                CountConv(conv, y);
                return y;
            }
        }
        const auto& o = conv->options;
        const bool low = low_weight.defined() && x.scalar_type() == low_weight.scalar_type();
        torch::Tensor y = F::conv2d(x, low ? low_weight : folded_weight,
                                    F::Conv2dFuncOptions()
                                        .bias(low ? low_bias : folded_bias)
                                        .stride(o.stride())
                                        .padding(o.padding()));
        CountConv(conv, y);
        if (acc) y.add_(*acc);
        return relu_out ? ReluInPlace(y) : y;
    }
    torch::Tensor y = conv(x);
    CountConv(conv, y);
    y = bn(y);
    if (acc) y = y + *acc;
    return relu_out ? torch::relu(y) : y;
}

void ConvBnImpl::FoldBatchNorm() {
    TORCH_CHECK(!is_training(), "FoldBatchNorm needs eval mode");
    torch::NoGradGuard no_grad;
    const torch::Tensor scale = bn->weight / torch::sqrt(bn->running_var + bn->options.eps());
    folded_weight = (conv->weight * scale.view({-1, 1, 1, 1})).contiguous();
    folded_bias = (bn->bias - bn->running_mean * scale).contiguous();
}

void ConvBnImpl::train(bool on) {
    if (on) {
        folded_weight = folded_bias = low_weight = low_bias = torch::Tensor();
        onednn.reset();
    }
    torch::nn::Module::train(on);
}

void FoldBatchNorms(torch::nn::Module& module) {
    for (const auto& m : module.modules(/*include_self=*/true))
        if (auto* cb = dynamic_cast<ConvBnImpl*>(m.get())) cb->FoldBatchNorm();
}

void ConvertFoldedConvs(torch::nn::Module& module, torch::ScalarType dtype, bool channels_last,
                        bool onednn, bool int8) {
    const auto format =
        channels_last ? torch::MemoryFormat::ChannelsLast : torch::MemoryFormat::Contiguous;
    torch::NoGradGuard no_grad;
    for (const auto& m : module.modules(/*include_self=*/true)) {
        auto* cb = dynamic_cast<ConvBnImpl*>(m.get());
        if (!cb) continue;
        TORCH_CHECK(cb->folded_weight.defined(), "ConvertFoldedConvs needs FoldBatchNorms first");
        cb->folded_weight = cb->folded_weight.contiguous(format);
        const auto& o = cb->conv->options;
        cb->onednn = channels_last && onednn
                         ? std::make_shared<const OnednnConv>(cb->folded_weight, cb->folded_bias,
                                                              o.stride()->at(0), PaddingOf(o),
                                                              cb->relu, int8 && cb->int8_inputs)
                         : nullptr;
        if (dtype == torch::kFloat) {
            cb->low_weight = cb->low_bias = torch::Tensor();
        } else {
            cb->low_weight = cb->folded_weight.to(dtype).contiguous(format);
            cb->low_bias = cb->folded_bias.to(dtype);
        }
    }
}

BasicBlockImpl::BasicBlockImpl(int in, int out, int stride) {
    a = register_module("a", ConvBn(in, out, 3, stride, true));
    b = register_module("b", ConvBn(out, out, 3, 1, false));
    if (stride != 1 || in != out)
        shortcut = register_module("shortcut", ConvBn(in, out, 1, stride, false));
}

torch::Tensor BasicBlockImpl::forward(const torch::Tensor& x) { return Forward(x); }

torch::Tensor BasicBlockImpl::Forward(torch::Tensor x) {
    if (b->onednn && !is_training()) {
        // int8: x measured and quantized once for a and the shortcut.
        std::optional<OnednnConv::Quantized> q;
        if (shortcut && shortcut->onednn && shortcut->onednn->int8() && a->onednn)
            q = a->onednn->Quantize(x);
        const OnednnConv::Quantized* shared = q ? &*q : nullptr;
        // The residual sum and ReLU inside b's kernel, written into the skip tensor: the
        // shortcut's output, or x itself where this call holds the only handle to x and its
        // memory (moved in: RunStage), else a copy.
        const bool x_alone = x.use_count() == 1 && x.storage().use_count() == 1;
        torch::Tensor skip = shortcut  ? shortcut->Apply(x, nullptr, shortcut->relu, shared)
                             : x_alone ? x
                                       : x.clone(torch::MemoryFormat::ChannelsLast);
        return b->ForwardPlus(a->Apply(x, nullptr, a->relu, shared), skip, /*relu_after=*/true);
    }
    torch::Tensor skip = shortcut ? shortcut(x) : x;
    if (x.scalar_type() == torch::kBFloat16) return ReluInPlace(b(a(x)).add_(skip));  // inference
    return torch::relu(b(a(x)) + skip);
}

torch::Tensor RunStage(torch::nn::SequentialImpl& stage, torch::Tensor x) {
    for (auto& module : stage) {
        if (auto* block = module.ptr()->as<BasicBlockImpl>())
            x = block->Forward(std::move(x));
        else
            x = module.forward(std::move(x));
    }
    return x;
}

torch::nn::Sequential MakeStage(int in, int out, int blocks, int stride) {
    torch::nn::Sequential stage;
    for (int i = 0; i < blocks; ++i)
        stage->push_back(BasicBlock(i == 0 ? in : out, out, i == 0 ? stride : 1));
    return stage;
}

FpnImpl::FpnImpl(const std::vector<int>& in_channels, int out_channels) {
    for (int c : in_channels) laterals->push_back(ConvBn(c, out_channels, 1, 1, false));
    register_module("laterals", laterals);
    smooth = register_module("smooth", ConvBn(out_channels, out_channels, 3, 1, true));
}

torch::Tensor FpnImpl::forward(const std::vector<torch::Tensor>& features,
                               const RowsRead& rows_read) {
    const int n = static_cast<int>(features.size());
    torch::Tensor top = laterals[n - 1]->as<ConvBnImpl>()->forward(features[n - 1]);
    for (int i = n - 2; i >= 0; --i) {
        // The lateral's output has the size of its input (a 1x1 convolution, stride 1).
        torch::Tensor up = F::interpolate(
            top, F::InterpolateFuncOptions()
                     .size(std::vector<int64_t>{features[i].size(2), features[i].size(3)})
                     .mode(torch::kNearest));
        top = laterals[i]->as<ConvBnImpl>()->ForwardPlus(features[i], up, /*relu_after=*/false);
    }
    if (rows_read) return smooth->ForwardRows(top, rows_read(top.size(2), top.size(3)));
    return smooth(top);
}

torch::Tensor ProjectToBev(const torch::Tensor& visual, const torch::Tensor& grid,
                           const torch::Tensor& mask) {
    torch::Tensor sampled = F::grid_sample(visual.to(torch::kFloat), grid.to(torch::kFloat),
                                           F::GridSampleFuncOptions()
                                               .mode(torch::kBilinear)
                                               .padding_mode(torch::kZeros)
                                               .align_corners(false));
    return sampled * mask.to(torch::kFloat);
}

torch::Tensor MaskedPool(const torch::Tensor& bev, const torch::Tensor& mask, int64_t rows,
                         int64_t cols) {
    const std::vector<int64_t> size{rows, cols};
    if (bev.size(2) == rows && bev.size(3) == cols) return bev;
    torch::Tensor sum = F::adaptive_avg_pool2d(bev, F::AdaptiveAvgPool2dFuncOptions(size));
    torch::Tensor weight = F::adaptive_avg_pool2d(mask, F::AdaptiveAvgPool2dFuncOptions(size));
    return sum / weight.clamp_min(1e-3);
}

MaskedPyramid::MaskedPyramid(torch::Tensor bev, torch::Tensor mask)
    : bev_(std::move(bev)), mask_(std::move(mask)), sum_(bev_), weight_(mask_) {}

torch::Tensor MaskedPyramid::At(int64_t rows, int64_t cols) {
    if (bev_.size(2) == rows && bev_.size(3) == cols) return bev_;  // as MaskedPool
    // Exact only when the full map splits into equal blocks at the target size.
    const bool blocks = bev_.size(2) % rows == 0 && bev_.size(3) % cols == 0;
    if (blocks && sum_.size(2) == 2 * rows && sum_.size(3) == 2 * cols) {
        sum_ = F::avg_pool2d(sum_, F::AvgPool2dFuncOptions(2));
        weight_ = F::avg_pool2d(weight_, F::AvgPool2dFuncOptions(2));
    } else if (sum_.size(2) != rows || sum_.size(3) != cols) {
        const std::vector<int64_t> size{rows, cols};
        sum_ = F::adaptive_avg_pool2d(bev_, F::AdaptiveAvgPool2dFuncOptions(size));
        weight_ = F::adaptive_avg_pool2d(mask_, F::AdaptiveAvgPool2dFuncOptions(size));
    }
    return sum_ / weight_.clamp_min(1e-3);
}

NetVladImpl::NetVladImpl(int dim_, int clusters_) : dim(dim_), clusters(clusters_) {
    assign = register_module(
        "assign", torch::nn::Conv2d(torch::nn::Conv2dOptions(dim, clusters, 1).bias(true)));
    // Unit-norm, in the positive orthant like the (post-ReLU, L2-normalised) local features.
    centroids = register_parameter("centroids", F::normalize(torch::randn({clusters, dim}).abs(),
                                                             F::NormalizeFuncOptions().dim(1)));
}

void NetVladImpl::InitFromFeatures(const torch::Tensor& features, double alpha) {
    torch::NoGradGuard no_grad;
    torch::Tensor x = F::normalize(features, F::NormalizeFuncOptions().dim(1));
    x = x.permute({0, 2, 3, 1}).reshape({-1, dim});  // [N, D]
    const int64_t n = x.size(0);
    torch::Tensor pick = n >= clusters ? torch::randperm(n).slice(0, 0, clusters)
                                       : torch::randint(n, {clusters}, torch::kLong);
    torch::Tensor c = x.index_select(0, pick) + 1e-3 * torch::randn({clusters, dim});
    c = F::normalize(c, F::NormalizeFuncOptions().dim(1));
    centroids.copy_(c);
    assign->weight.copy_((alpha * c).view({clusters, dim, 1, 1}));
    assign->bias.fill_(0.0);
}

torch::Tensor NetVladImpl::forward(const torch::Tensor& input) {
    if (fused_inference && !is_training() && !torch::GradMode::is_enabled() &&
        input.scalar_type() == torch::kFloat) {
        FlopScope::Add(4.0 * input.size(0) * clusters * dim * input.size(2) * input.size(3));
        return NetVladInference(*this, input);  // the assignment and the residual sums
    }
    torch::Tensor x =
        F::normalize(input, F::NormalizeFuncOptions().dim(1));  // per-location descriptors
    const int64_t batch = x.size(0);
    torch::Tensor logits = assign(x);
    CountConv(assign, logits);
    torch::Tensor soft = torch::softmax(logits.flatten(2), 1);  // [B, K, N]
    torch::Tensor flat = x.flatten(2);                          // [B, D, N]
    FlopScope::Add(2.0 * batch * clusters * dim * flat.size(2));
    torch::Tensor vlad = torch::bmm(soft, flat.transpose(1, 2)) -
                         centroids.unsqueeze(0) * soft.sum(2).unsqueeze(2);  // [B, K, D]
    vlad = F::normalize(vlad, F::NormalizeFuncOptions().dim(2));             // intra-normalisation
    return F::normalize(vlad.reshape({batch, -1}), F::NormalizeFuncOptions().dim(1));
}

}  // namespace coral::net
