#include "common/net/onednn/OnednnConv.hpp"

#include <ATen/Parallel.h>

#include <cstdint>
#include <dnnl.hpp>
#include <string>
#include <unordered_map>
#include <vector>

namespace coral::net {
namespace {

dnnl::engine& Engine() {
    static dnnl::engine engine(dnnl::engine::kind::cpu, 0);
    return engine;
}

// A stream per thread: the server's workers run the network concurrently.
dnnl::stream& ThreadStream() {
    thread_local dnnl::stream stream(Engine());
    return stream;
}

// The scratchpad of this thread's calls (oneDNN's user mode): one call at a time per thread, so
// one buffer per thread, grown to the largest asked for. A fresh buffer per call was slower on
// large maps (paper preset, batch 8: page faults on every call).
void* ThreadScratch(size_t bytes) {
    thread_local std::vector<uint8_t> buffer;
    if (buffer.size() < bytes) buffer.resize(bytes);
    return buffer.data();
}

dnnl::memory::data_type DataType(torch::ScalarType t) {
    return t == torch::kBFloat16 ? dnnl::memory::data_type::bf16 : dnnl::memory::data_type::f32;
}

}  // namespace

struct OnednnConv::Plan {
    dnnl::convolution_forward conv;
    dnnl::memory::desc src, dst, scratchpad;
    dnnl::memory weights, bias;  // reordered once, owned by the plan
    std::vector<int64_t> out_shape;
    std::string kernel;
};

OnednnConv::OnednnConv(const torch::Tensor& weight, const torch::Tensor& bias, int64_t stride,
                       int64_t padding, bool relu)
    // OHWI in memory: the channels_last fold itself (ConvertFoldedConvs), not a second copy.
    : weight_(weight.detach().to(torch::kFloat).contiguous(torch::MemoryFormat::ChannelsLast)),
      bias_(bias.detach().to(torch::kFloat).contiguous()),
      stride_(stride),
      padding_(padding),
      relu_(relu) {
    TORCH_CHECK(weight_.dim() == 4 && bias_.dim() == 1 && bias_.size(0) == weight_.size(0),
                "OnednnConv: weight [O, I, kh, kw] and bias [O]");
}

OnednnConv::~OnednnConv() = default;

bool OnednnConv::Accepts(const torch::Tensor& x) const {
    return x.dim() == 4 && x.size(1) == weight_.size(1) && x.device().is_cpu() &&
           (x.scalar_type() == torch::kFloat || x.scalar_type() == torch::kBFloat16) &&
           x.is_contiguous(torch::MemoryFormat::ChannelsLast) && !x.requires_grad() &&
           x.size(2) + 2 * padding_ >= weight_.size(2) &&
           x.size(3) + 2 * padding_ >= weight_.size(3);
}

std::shared_ptr<const OnednnConv::Plan> OnednnConv::PlanFor(const torch::Tensor& x,
                                                            int post) const {
    const Key key{x.size(0), x.size(2), x.size(3), static_cast<int>(x.scalar_type()), post};
    std::lock_guard<std::mutex> lock(mutex_);
    if (auto it = plans_.find(key); it != plans_.end()) return it->second;
    std::shared_ptr<Plan> plan;
    try {
        using tag = dnnl::memory::format_tag;
        using dt = dnnl::memory::data_type;
        const dt type = DataType(x.scalar_type());
        const int64_t n = x.size(0), out = weight_.size(0);
        const int64_t kh = weight_.size(2), kw = weight_.size(3);
        const int64_t ho = (x.size(2) + 2 * padding_ - kh) / stride_ + 1;
        const int64_t wo = (x.size(3) + 2 * padding_ - kw) / stride_ + 1;
        const dnnl::memory::desc src({n, x.size(1), x.size(2), x.size(3)}, type, tag::nhwc);
        const dnnl::memory::desc dst({n, out, ho, wo}, type, tag::nhwc);
        const dnnl::memory::desc weights_any({out, weight_.size(1), kh, kw}, type, tag::any);
        const dnnl::memory::desc bias_desc({out}, dt::f32, tag::a);
        dnnl::post_ops ops;
        if (post != kPlain) ops.append_sum(1.f);
        if (post == kPlain ? relu_ : post == kSumRelu)
            ops.append_eltwise(1.f, dnnl::algorithm::eltwise_relu, 0.f, 0.f);
        dnnl::primitive_attr attr;
        attr.set_post_ops(ops);
        attr.set_scratchpad_mode(dnnl::scratchpad_mode::user);  // thread-safe: ThreadScratch
        const dnnl::convolution_forward::desc desc(dnnl::prop_kind::forward_inference,
                                                   dnnl::algorithm::convolution_direct, src,
                                                   weights_any, bias_desc, dst, {stride_, stride_},
                                                   {padding_, padding_}, {padding_, padding_});
        const dnnl::convolution_forward::primitive_desc pd(desc, attr, Engine());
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
            // The fp32 fold, reordered (and for bf16 converted) once to the kernel's layout;
            // shapes whose kernels want the same layout share one copy (the paper preset's
            // weights are 148 MB at fp32).
            for (const auto& [other_key, other] : plans_)
                if (other && other->weights.get_desc() == pd.weights_desc()) {
                    plan->weights = other->weights;
                    plan->bias = other->bias;
                    break;
                }
            if (!plan->weights) {
                const dnnl::memory::desc plain({out, weight_.size(1), kh, kw}, dt::f32, tag::ohwi);
                dnnl::memory from(plain, Engine(), weight_.data_ptr());
                plan->weights = dnnl::memory(pd.weights_desc(), Engine());
                dnnl::stream& s = ThreadStream();
                dnnl::reorder(from, plan->weights).execute(s, from, plan->weights);
                plan->bias = dnnl::memory(bias_desc, Engine());
                dnnl::memory bias_from(bias_desc, Engine(), bias_.data_ptr());
                dnnl::reorder(bias_from, plan->bias).execute(s, bias_from, plan->bias);
                s.wait();
            }
        }
    } catch (const dnnl::error&) {
        plan.reset();  // no kernel for this shape: libtorch runs it
    }
    plans_[key] = plan;
    return plan;
}

torch::Tensor OnednnConv::Run(const torch::Tensor& x, torch::Tensor* accumulate,
                              bool relu_after_sum) const {
    if (!Accepts(x)) return {};
    const std::shared_ptr<const Plan> plan =
        PlanFor(x, accumulate ? (relu_after_sum ? kSumRelu : kSum) : kPlain);
    if (!plan) return {};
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
    at::internal::lazy_init_num_threads();  // oneDNN's OpenMP threads as libtorch's count
    dnnl::memory src(plan->src, Engine(), const_cast<void*>(x.data_ptr()));
    dnnl::memory dst(plan->dst, Engine(), out.data_ptr());
    std::unordered_map<int, dnnl::memory> args{{DNNL_ARG_SRC, src},
                                               {DNNL_ARG_WEIGHTS, plan->weights},
                                               {DNNL_ARG_BIAS, plan->bias},
                                               {DNNL_ARG_DST, dst}};
    if (const size_t bytes = plan->scratchpad.get_size(); bytes > 0)
        args.emplace(DNNL_ARG_SCRATCHPAD,
                     dnnl::memory(plan->scratchpad, Engine(), ThreadScratch(bytes)));
    dnnl::stream& s = ThreadStream();
    plan->conv.execute(s, args);
    s.wait();
    return out;
}

std::string OnednnConv::KernelFor(const torch::Tensor& x) const {
    if (!Accepts(x)) return "";
    const std::shared_ptr<const Plan> plan = PlanFor(x, kPlain);
    return plan ? plan->kernel : "";
}

}  // namespace coral::net
