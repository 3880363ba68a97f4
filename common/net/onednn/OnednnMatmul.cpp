#include "common/net/onednn/OnednnMatmul.hpp"

#include <ATen/Parallel.h>

#include <array>
#include <dnnl.hpp>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>

#include "common/net/onednn/OnednnEngine.hpp"

namespace coral::net {
namespace {

struct Plan {
    dnnl::matmul matmul;
    dnnl::memory::desc a, b, bias, c, scratchpad;
};

// M, K, N, a's strides, b's strides, with a bias.
using Key = std::array<int64_t, 8>;

std::shared_ptr<const Plan> PlanFor(const Key& key) {
    static std::mutex mutex;
    static std::map<Key, std::shared_ptr<const Plan>> plans;  // null: no kernel
    std::lock_guard<std::mutex> lock(mutex);
    if (auto it = plans.find(key); it != plans.end()) return it->second;
    std::shared_ptr<Plan> plan;
    try {
        using dt = dnnl::memory::data_type;
        const int64_t m = key[0], k = key[1], n = key[2];
        const dnnl::memory::desc a({m, k}, dt::f32, dnnl::memory::dims{key[3], key[4]});
        const dnnl::memory::desc b({k, n}, dt::f32, dnnl::memory::dims{key[5], key[6]});
        const dnnl::memory::desc c({m, n}, dt::f32, dnnl::memory::dims{n, 1});
        const dnnl::memory::desc bias =
            key[7] ? dnnl::memory::desc({1, n}, dt::f32, dnnl::memory::dims{n, 1})
                   : dnnl::memory::desc();
        dnnl::primitive_attr attr;
        attr.set_scratchpad_mode(dnnl::scratchpad_mode::user);  // thread-safe
        const dnnl::matmul::primitive_desc pd(dnnl::matmul::desc(a, b, bias, c), attr,
                                              OnednnEngine());
        if (std::string(pd.impl_info_str()).rfind("ref", 0) != 0) {
            plan = std::make_shared<Plan>();
            plan->matmul = dnnl::matmul(pd);
            plan->a = a;
            plan->b = b;
            plan->bias = bias;
            plan->c = c;
            plan->scratchpad = pd.scratchpad_desc();
        }
    } catch (const dnnl::error&) {
        plan.reset();
    }
    plans[key] = plan;
    return plan;
}

// A parameter keeps requires_grad in inference: only a product that would record a gradient is
// refused.
bool NoGradient(const torch::Tensor& t) {
    return !t.requires_grad() || !torch::GradMode::is_enabled();
}

bool Usable(const torch::Tensor& t) {
    return t.dim() == 2 && t.device().is_cpu() && t.scalar_type() == torch::kFloat && NoGradient(t);
}

}  // namespace

torch::Tensor OnednnMatmul(const torch::Tensor& a, const torch::Tensor& b,
                           const torch::Tensor& bias) {
    if (!Usable(a) || !Usable(b) || a.size(1) != b.size(0) || a.numel() == 0 || b.numel() == 0)
        return {};
    torch::Tensor row;
    if (bias.defined()) {
        if (bias.dim() != 1 || bias.size(0) != b.size(1) || !bias.device().is_cpu() ||
            !NoGradient(bias))
            return {};
        row = bias.to(torch::kFloat).contiguous();
    }
    const Key key{a.size(0),   a.size(1),   b.size(1),   a.stride(0),
                  a.stride(1), b.stride(0), b.stride(1), row.defined()};
    const std::shared_ptr<const Plan> plan = PlanFor(key);
    if (!plan) return {};
    torch::Tensor c = torch::empty({a.size(0), b.size(1)}, a.options());
    at::internal::lazy_init_num_threads();  // oneDNN's OpenMP threads as libtorch's count
    const dnnl::engine& engine = OnednnEngine();
    std::unordered_map<int, dnnl::memory> args{
        {DNNL_ARG_SRC, dnnl::memory(plan->a, engine, const_cast<void*>(a.data_ptr()))},
        {DNNL_ARG_WEIGHTS, dnnl::memory(plan->b, engine, const_cast<void*>(b.data_ptr()))},
        {DNNL_ARG_DST, dnnl::memory(plan->c, engine, c.data_ptr())}};
    if (row.defined())
        args.emplace(DNNL_ARG_BIAS, dnnl::memory(plan->bias, engine, row.data_ptr()));
    if (const size_t bytes = plan->scratchpad.get_size(); bytes > 0)
        args.emplace(DNNL_ARG_SCRATCHPAD,
                     dnnl::memory(plan->scratchpad, engine, OnednnThreadScratch(bytes)));
    dnnl::stream& s = OnednnThreadStream();
    plan->matmul.execute(s, args);
    s.wait();
    return c;
}

}  // namespace coral::net
