#pragma once
// A linear layer of inference (y = W x + b, then an optional ReLU) on oneDNN's bf16 inner
// product, for the MLP at the low precisions (issue 15). The paper preset's first MLP layer holds
// 16,384 x 1,024 weights: 64 MB in fp32, read in full for every descriptor at batch 1, so the
// layer runs at memory speed (1.6 ms of the 13 ms pass). In bf16 half the bytes move. The weights
// are converted and reordered once; the inputs are converted to bf16 (a few kB), the outputs and
// the bias stay fp32.
#include <torch/torch.h>

#include <cstdint>
#include <map>
#include <memory>
#include <mutex>

#include "common/net/InferenceLinear.hpp"

namespace coral::net {

class OnednnLinear : public InferenceLinear {
  public:
    // weight [N, K] and bias [N] (or undefined) in fp32.
    OnednnLinear(const torch::Tensor& weight, const torch::Tensor& bias, bool relu);
    ~OnednnLinear() override;
    OnednnLinear(const OnednnLinear&) = delete;
    OnednnLinear& operator=(const OnednnLinear&) = delete;

    // x [B, K] fp32 on the CPU -> [B, N] fp32. Undefined when x does not fit or oneDNN has only
    // its reference kernel here (the caller runs the fp32 layer).
    torch::Tensor Run(const torch::Tensor& x) const override;

  private:
    struct Plan;
    std::shared_ptr<const Plan> PlanFor(int64_t rows) const;

    torch::Tensor weight_, bias_;  // fp32
    bool relu_;
    mutable std::mutex mutex_;
    mutable std::map<int64_t, std::shared_ptr<const Plan>> plans_;  // by rows; null: no kernel
};

}  // namespace coral::net
