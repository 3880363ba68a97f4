#include "common/net/onednn/OnednnConv.hpp"

#include "common/net/onednn/OnednnEngine.hpp"

#include <ATen/Parallel.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <dnnl.hpp>
#include <string>
#include <unordered_map>
#include <vector>

namespace coral::net {
namespace {

dnnl::memory::data_type DataType(torch::ScalarType t) {
    return t == torch::kBFloat16 ? dnnl::memory::data_type::bf16 : dnnl::memory::data_type::f32;
}

}  // namespace

struct OnednnConv::Plan {
    dnnl::convolution_forward conv;
    dnnl::memory::desc src, dst, scratchpad;
    dnnl::memory weights, bias;  // reordered once, owned by the plan
    // int8: the input's reorder to u8 / s8 at the plan's step (a null handle in a plan of bf16
    // or fp32 inputs), and the quantized input's layout.
    dnnl::reorder quantize;
    dnnl::memory::desc quantized;
    std::vector<int64_t> out_shape;
    std::string kernel;
};

OnednnConv::OnednnConv(const torch::Tensor& weight, const torch::Tensor& bias, int64_t stride,
                       int64_t padding, bool relu, bool int8)
    // OHWI in memory: the channels_last fold itself (ConvertFoldedConvs), not a second copy.
    : weight_(weight.detach().to(torch::kFloat).contiguous(torch::MemoryFormat::ChannelsLast)),
      bias_(bias.detach().to(torch::kFloat).contiguous()),
      stride_(stride),
      padding_(padding),
      relu_(relu),
      int8_(int8) {
    TORCH_CHECK(weight_.dim() == 4 && bias_.dim() == 1 && bias_.size(0) == weight_.size(0),
                "OnednnConv: weight [O, I, kh, kw] and bias [O]");
    if (int8_) {
        // Symmetric per output channel: the largest weight of a channel maps to 127.
        const torch::Tensor top = weight_.abs().amax({1, 2, 3}).contiguous();
        const float* t = top.data_ptr<float>();
        for (int64_t o = 0; o < top.numel(); ++o)
            weight_scales_.push_back(t[o] > 0.f && std::isfinite(t[o]) ? t[o] / 127.f : 1.f);
    }
}

OnednnConv::~OnednnConv() = default;

bool OnednnConv::Accepts(const torch::Tensor& x) const {
    return x.dim() == 4 && x.size(1) == weight_.size(1) && x.device().is_cpu() &&
           (x.scalar_type() == torch::kFloat || x.scalar_type() == torch::kBFloat16) &&
           x.is_contiguous(torch::MemoryFormat::ChannelsLast) && !x.requires_grad() &&
           x.size(2) + 2 * padding_ >= weight_.size(2) &&
           x.size(3) + 2 * padding_ >= weight_.size(3);
}

std::shared_ptr<const OnednnConv::Plan> OnednnConv::PlanFor(const torch::Tensor& x, int post,
                                                            const Int8Range* int8,
                                                            RowPads pads) const {
    const int quant = int8 ? 1 + 2 * (int8->exponent + 1024) + (int8->is_signed ? 1 : 0) : 0;
    const Key key{x.size(0),
                  x.size(2),
                  x.size(3),
                  static_cast<int>(x.scalar_type()),
                  post,
                  quant,
                  pads.top * 1024 + pads.bottom};
    std::lock_guard<std::mutex> lock(mutex_);
    if (auto it = plans_.find(key); it != plans_.end()) return it->second;
    std::shared_ptr<Plan> plan;
    try {
        using tag = dnnl::memory::format_tag;
        using dt = dnnl::memory::data_type;
        const dt type = DataType(x.scalar_type());
        const int64_t n = x.size(0), out = weight_.size(0);
        const int64_t kh = weight_.size(2), kw = weight_.size(3);
        const int64_t ho = (x.size(2) + pads.top + pads.bottom - kh) / stride_ + 1;
        const int64_t wo = (x.size(3) + 2 * padding_ - kw) / stride_ + 1;
        const dnnl::memory::dims src_dims{n, x.size(1), x.size(2), x.size(3)};
        const dnnl::memory::desc src(src_dims, type, tag::nhwc);
        const dnnl::memory::desc dst({n, out, ho, wo}, type, tag::nhwc);
        const dt input_type = !int8 ? type : int8->is_signed ? dt::s8 : dt::u8;
        const dnnl::memory::desc quantized(src_dims, input_type, tag::nhwc);
        const dnnl::memory::desc weights_any({out, weight_.size(1), kh, kw}, int8 ? dt::s8 : type,
                                             tag::any);
        const dnnl::memory::desc bias_desc({out}, dt::f32, tag::a);
        // int8: the input step 2^exponent times each channel's weight step turns the int32 sums
        // back into values. oneDNN 2.x scales after the bias (dst = scale (sum + bias)), so the
        // bias is divided by the same step.
        const float step = int8 ? std::ldexp(1.f, int8->exponent) : 1.f;
        std::vector<float> output_scales;
        for (float w : weight_scales_) output_scales.push_back(w * step);
        dnnl::post_ops ops;
        if (post != kPlain) ops.append_sum(1.f);
        if (post == kPlain ? relu_ : post == kSumRelu)
            ops.append_eltwise(1.f, dnnl::algorithm::eltwise_relu, 0.f, 0.f);
        dnnl::primitive_attr attr;
        attr.set_post_ops(ops);
        attr.set_scratchpad_mode(dnnl::scratchpad_mode::user);  // thread-safe: OnednnThreadScratch
        if (int8) attr.set_output_scales(1 << 1, output_scales);  // per output channel
        const dnnl::convolution_forward::desc desc(
            dnnl::prop_kind::forward_inference, dnnl::algorithm::convolution_direct,
            int8 ? quantized : src, weights_any, bias_desc, dst, {stride_, stride_},
            {pads.top, padding_}, {pads.bottom, padding_});
        const dnnl::convolution_forward::primitive_desc pd(desc, attr, OnednnEngine());
        const std::string kernel = pd.impl_info_str();
        // oneDNN's reference kernels are far slower than libtorch's own paths.
        if (kernel.rfind("ref", 0) != 0) {
            plan = std::make_shared<Plan>();
            plan->conv = dnnl::convolution_forward(pd);
            plan->src = src;
            plan->dst = dst;
            plan->scratchpad = pd.scratchpad_desc();
            plan->kernel = kernel;
            plan->out_shape = {n, out, ho, wo};
            if (int8) {
                dnnl::primitive_attr to_steps;
                to_steps.set_output_scales(0, {std::ldexp(1.f, -int8->exponent)});
                plan->quantize = dnnl::reorder(dnnl::reorder::primitive_desc(
                    OnednnEngine(), src, OnednnEngine(), quantized, to_steps));
                plan->quantized = quantized;
            }
            // The fp32 fold, reordered (and for bf16 converted, for int8 quantized) once to the
            // kernel's layout; shapes whose kernels want the same layout share one copy (the
            // paper preset's weights are 148 MB at fp32). An int8 bias depends on the step.
            for (const auto& [other_key, other] : plans_)
                if (other && other->weights.get_desc() == pd.weights_desc()) {
                    plan->weights = other->weights;
                    if (!int8) plan->bias = other->bias;
                    break;
                }
            dnnl::stream& s = OnednnThreadStream();
            if (!plan->weights) {
                const dnnl::memory::desc plain({out, weight_.size(1), kh, kw}, dt::f32, tag::ohwi);
                dnnl::memory from(plain, OnednnEngine(), weight_.data_ptr());
                plan->weights = dnnl::memory(pd.weights_desc(), OnednnEngine());
                dnnl::primitive_attr to_steps;
                if (int8) {
                    std::vector<float> inverse;
                    for (float w : weight_scales_) inverse.push_back(1.f / w);
                    to_steps.set_output_scales(1 << 0, inverse);
                }
                dnnl::reorder(dnnl::reorder::primitive_desc(OnednnEngine(), plain, OnednnEngine(),
                                                            pd.weights_desc(), to_steps))
                    .execute(s, from, plan->weights);
            }
            if (!plan->bias) {
                plan->bias = dnnl::memory(bias_desc, OnednnEngine());
                float* b = static_cast<float*>(plan->bias.get_data_handle());
                const float* from = bias_.data_ptr<float>();
                for (int64_t o = 0; o < out; ++o)
                    b[o] = int8 ? from[o] / output_scales[o] : from[o];
            }
            s.wait();
        }
    } catch (const dnnl::error&) {
        plan.reset();  // no kernel for this shape: libtorch runs it
    }
    plans_[key] = plan;
    return plan;
}

std::optional<Int8Range> OnednnConv::RangeOf(const torch::Tensor& x) const {
    if (!int8_ || x.scalar_type() != torch::kBFloat16) return std::nullopt;
    const Int8Range range =
        Bf16Int8Range(static_cast<const uint16_t*>(x.data_ptr()), static_cast<size_t>(x.numel()));
    // An input with an infinity or NaN, or of a step beyond the usable ones, runs in bf16.
    if (!range.usable) return std::nullopt;
    return range;
}

std::shared_ptr<const OnednnConv::Plan> OnednnConv::PlanForInput(const torch::Tensor& x, int post,
                                                                 RowPads pads,
                                                                 const Int8Range* known) const {
    // `known` only where RangeOf would measure: an fp32 input or a bf16 convolution ignores it.
    const std::optional<Int8Range> range = known && int8_ && x.scalar_type() == torch::kBFloat16
                                               ? std::optional<Int8Range>(*known)
                                               : RangeOf(x);
    if (range)  // a shape without an int8 kernel runs in bf16
        if (std::shared_ptr<const Plan> plan = PlanFor(x, post, &*range, pads)) return plan;
    return PlanFor(x, post, nullptr, pads);
}

void OnednnConv::QuantizeInput(const Plan& plan, const torch::Tensor& x, void* to) const {
    dnnl::memory src(plan.src, OnednnEngine(), const_cast<void*>(x.data_ptr()));
    dnnl::memory quantized(plan.quantized, OnednnEngine(), to);
    plan.quantize.execute(OnednnThreadStream(), src, quantized);
}

torch::Tensor OnednnConv::Run(const torch::Tensor& x, torch::Tensor* accumulate,
                              bool relu_after_sum, const Quantized* quantized) const {
    if (!Accepts(x)) return {};
    const int post = accumulate ? (relu_after_sum ? kSumRelu : kSum) : kPlain;
    const std::shared_ptr<const Plan> plan =
        PlanForInput(x, post, FullPads(), quantized ? &quantized->range : nullptr);
    if (!plan) return {};
    // The shared bytes serve a plan at their step (a shape without an int8 kernel runs bf16).
    if (quantized && (!plan->quantize ||
                      static_cast<size_t>(quantized->data.numel()) < plan->quantized.get_size()))
        quantized = nullptr;
    torch::Tensor out;
    if (accumulate) {
        if (!accumulate->sizes().equals(plan->out_shape) ||
            accumulate->scalar_type() != x.scalar_type() ||
            !accumulate->is_contiguous(torch::MemoryFormat::ChannelsLast))
            return {};
        out = *accumulate;
    } else {
        out = torch::empty(plan->out_shape,
                           x.options().memory_format(torch::MemoryFormat::ChannelsLast));
    }
    Execute(*plan, x, out, quantized);
    return out;
}

std::optional<OnednnConv::Quantized> OnednnConv::Quantize(const torch::Tensor& x) const {
    const std::optional<Int8Range> range = Accepts(x) ? RangeOf(x) : std::nullopt;
    if (!range) return std::nullopt;
    const std::shared_ptr<const Plan> plan = PlanFor(x, kPlain, &*range, FullPads());
    if (!plan || !plan->quantize) return std::nullopt;
    Quantized q{*range, torch::empty({static_cast<int64_t>(plan->quantized.get_size())},
                                     x.options().dtype(torch::kUInt8))};
    at::internal::lazy_init_num_threads();  // oneDNN's OpenMP threads as libtorch's count
    dnnl::stream& s = OnednnThreadStream();
    QuantizeInput(*plan, x, q.data.data_ptr());
    s.wait();
    return q;
}

torch::Tensor OnednnConv::RunRows(const torch::Tensor& x, const std::vector<RowBand>& rows) const {
    const int64_t kh = weight_.size(2);
    if (!Accepts(x) || stride_ != 1 || kh != 2 * padding_ + 1 ||
        static_cast<int64_t>(rows.size()) != x.size(0))
        return {};
    const int64_t height = x.size(2);
    // The output has the input's size (stride 1, "same" padding).
    torch::Tensor out = torch::empty({x.size(0), weight_.size(0), height, x.size(3)},
                                     x.options().memory_format(torch::MemoryFormat::ChannelsLast));
    for (int64_t b = 0; b < x.size(0); ++b) {
        const RowBand& band = rows[static_cast<size_t>(b)];
        const int64_t r0 = std::clamp<int64_t>(band.begin / kRowAlign * kRowAlign, 0, height);
        const int64_t r1 =
            band.end <= band.begin
                ? r0  // an empty band: nothing is read
                : std::clamp<int64_t>((band.end + kRowAlign - 1) / kRowAlign * kRowAlign, r0,
                                      height);
        torch::Tensor sample = out.narrow(0, b, 1);
        sample.narrow(2, 0, r0).zero_();
        sample.narrow(2, r1, height - r1).zero_();
        if (r0 == r1) continue;
        // The input rows the band reads; the map's own padding only at its edges.
        const int64_t in0 = std::max<int64_t>(0, r0 - padding_);
        const int64_t in1 = std::min<int64_t>(height, r1 + padding_);
        const RowPads pads{in0 - (r0 - padding_), (r1 + padding_) - in1};
        const torch::Tensor input = x.narrow(0, b, 1).narrow(2, in0, in1 - in0);
        const std::shared_ptr<const Plan> plan = PlanForInput(input, kPlain, pads);
        if (!plan) return {};
        // Rows of one sample of an NHWC map are contiguous: the band is a pointer and a shape.
        Execute(*plan, input, sample.narrow(2, r0, r1 - r0));
    }
    return out;
}

void OnednnConv::Execute(const Plan& plan, const torch::Tensor& x, const torch::Tensor& out,
                         const Quantized* quantized) const {
    at::internal::lazy_init_num_threads();  // oneDNN's OpenMP threads as libtorch's count
    dnnl::stream& s = OnednnThreadStream();
    dnnl::memory src(plan.src, OnednnEngine(), const_cast<void*>(x.data_ptr()));
    if (plan.quantize) {
        // Shared: the same bytes as the plan's reorder would write (its step, its layout).
        void* bytes = quantized ? quantized->data.data_ptr()
                                : OnednnThreadQuantized(plan.quantized.get_size());
        if (!quantized) QuantizeInput(plan, x, bytes);
        src = dnnl::memory(plan.quantized, OnednnEngine(), bytes);
    }
    dnnl::memory dst(plan.dst, OnednnEngine(), out.data_ptr());
    std::unordered_map<int, dnnl::memory> args{{DNNL_ARG_SRC, src},
                                               {DNNL_ARG_WEIGHTS, plan.weights},
                                               {DNNL_ARG_BIAS, plan.bias},
                                               {DNNL_ARG_DST, dst}};
    if (const size_t bytes = plan.scratchpad.get_size(); bytes > 0)
        args.emplace(DNNL_ARG_SCRATCHPAD,
                     dnnl::memory(plan.scratchpad, OnednnEngine(), OnednnThreadScratch(bytes)));
    plan.conv.execute(s, args);
    s.wait();
}

std::string OnednnConv::KernelFor(const torch::Tensor& x) const {
    if (!Accepts(x)) return "";
    const std::shared_ptr<const Plan> plan = PlanForInput(x, kPlain, FullPads());
    return plan ? plan->kernel : "";
}

}  // namespace coral::net
