#include "common/net/onednn/OnednnLinear.hpp"

#include <ATen/Parallel.h>

#include <dnnl.hpp>
#include <string>
#include <unordered_map>

#include "common/net/onednn/OnednnEngine.hpp"

namespace coral::net {

struct OnednnLinear::Plan {
    dnnl::inner_product_forward ip;
    dnnl::memory::desc src, dst, scratchpad;
    dnnl::memory weights, bias;  // reordered once, shared by the plans that want one layout
};

OnednnLinear::OnednnLinear(const torch::Tensor& weight, const torch::Tensor& bias, bool relu)
    : weight_(weight.detach().to(torch::kFloat).contiguous()),
      bias_(bias.defined() ? bias.detach().to(torch::kFloat).contiguous()
                           : torch::zeros({weight.size(0)})),
      relu_(relu) {
    TORCH_CHECK(weight_.dim() == 2 && bias_.dim() == 1 && bias_.size(0) == weight_.size(0),
                "OnednnLinear: weight [N, K] and bias [N]");
}

OnednnLinear::~OnednnLinear() = default;

std::shared_ptr<const OnednnLinear::Plan> OnednnLinear::PlanFor(int64_t rows) const {
    std::lock_guard<std::mutex> lock(mutex_);
    if (auto it = plans_.find(rows); it != plans_.end()) return it->second;
    std::shared_ptr<Plan> plan;
    try {
        using tag = dnnl::memory::format_tag;
        using dt = dnnl::memory::data_type;
        const int64_t n = weight_.size(0), k = weight_.size(1);
        const dnnl::memory::desc src({rows, k}, dt::bf16, tag::nc);
        const dnnl::memory::desc dst({rows, n}, dt::f32, tag::nc);
        const dnnl::memory::desc weights_any({n, k}, dt::bf16, tag::any);
        const dnnl::memory::desc bias_desc({n}, dt::f32, tag::a);
        dnnl::post_ops ops;
        if (relu_) ops.append_eltwise(1.f, dnnl::algorithm::eltwise_relu, 0.f, 0.f);
        dnnl::primitive_attr attr;
        attr.set_post_ops(ops);
        attr.set_scratchpad_mode(dnnl::scratchpad_mode::user);
        const dnnl::inner_product_forward::desc desc(dnnl::prop_kind::forward_inference, src,
                                                     weights_any, bias_desc, dst);
        const dnnl::inner_product_forward::primitive_desc pd(desc, attr, OnednnEngine());
        if (std::string(pd.impl_info_str()).rfind("ref", 0) != 0) {
            plan = std::make_shared<Plan>();
            plan->ip = dnnl::inner_product_forward(pd);
            plan->src = src;
            plan->dst = dst;
            plan->scratchpad = pd.scratchpad_desc();
            for (const auto& [other_rows, other] : plans_)
                if (other && other->weights.get_desc() == pd.weights_desc()) {
                    plan->weights = other->weights;
                    plan->bias = other->bias;
                    break;
                }
            if (!plan->weights) {
                dnnl::stream& s = OnednnThreadStream();
                dnnl::memory from({{n, k}, dt::f32, tag::oi}, OnednnEngine(), weight_.data_ptr());
                plan->weights = dnnl::memory(pd.weights_desc(), OnednnEngine());
                dnnl::reorder(from, plan->weights).execute(s, from, plan->weights);
                plan->bias = dnnl::memory(bias_desc, OnednnEngine());
                dnnl::memory bias_from(bias_desc, OnednnEngine(), bias_.data_ptr());
                dnnl::reorder(bias_from, plan->bias).execute(s, bias_from, plan->bias);
                s.wait();
            }
        }
    } catch (const dnnl::error&) {
        plan.reset();
    }
    plans_[rows] = plan;
    return plan;
}

torch::Tensor OnednnLinear::Run(const torch::Tensor& x) const {
    if (x.dim() != 2 || x.size(1) != weight_.size(1) || !x.device().is_cpu() ||
        x.scalar_type() != torch::kFloat || x.requires_grad() || x.size(0) < 1)
        return {};
    const std::shared_ptr<const Plan> plan = PlanFor(x.size(0));
    if (!plan) return {};
    const torch::Tensor in = x.to(torch::kBFloat16).contiguous();
    torch::Tensor out = torch::empty({x.size(0), weight_.size(0)}, x.options());
    at::internal::lazy_init_num_threads();  // oneDNN's OpenMP threads as libtorch's count
    std::unordered_map<int, dnnl::memory> args{
        {DNNL_ARG_SRC, dnnl::memory(plan->src, OnednnEngine(), in.data_ptr())},
        {DNNL_ARG_WEIGHTS, plan->weights},
        {DNNL_ARG_BIAS, plan->bias},
        {DNNL_ARG_DST, dnnl::memory(plan->dst, OnednnEngine(), out.data_ptr())}};
    if (const size_t bytes = plan->scratchpad.get_size(); bytes > 0)
        args.emplace(DNNL_ARG_SCRATCHPAD,
                     dnnl::memory(plan->scratchpad, OnednnEngine(), OnednnThreadScratch(bytes)));
    dnnl::stream& s = OnednnThreadStream();
    plan->ip.execute(s, args);
    s.wait();
    return out;
}

}  // namespace coral::net
