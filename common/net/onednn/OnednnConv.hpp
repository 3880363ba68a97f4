#pragma once
// A folded convolution of inference run on oneDNN directly (issue 15). libtorch 1.13 reaches the
// same oneDNN kernels, but on every call it builds the primitive's descriptors and reorders the
// weights to the kernel's blocked layout: 35 - 40 us per call, more than the arithmetic of most
// of the lite network's 60 small convolutions (a 96-channel 3x3 on 4 x 4 cells: 12 us in oneDNN,
// 48 us through libtorch). Here the primitive and its reordered weights are made once per input
// shape and reused; the ReLU and a residual sum run inside the kernel (post-ops).
// With int8 (`model_precision: int8`) a bf16 input is quantized on each call at its own
// power-of-two step (Int8Range.hpp) and convolved by oneDNN's int8 (VNNI) kernels against
// weights quantized per output channel, the output written in bf16: about twice the multiply
// rate of bf16 on AVX512-VNNI.
#include <torch/torch.h>

#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <tuple>
#include <vector>

namespace coral::net {

struct Int8Range;

class OnednnConv {
  public:
    // weight [O, I, kh, kw] and bias [O] in fp32 (a batch norm's fold); square stride/padding.
    OnednnConv(const torch::Tensor& weight, const torch::Tensor& bias, int64_t stride,
               int64_t padding, bool relu, bool int8 = false);
    ~OnednnConv();
    OnednnConv(const OnednnConv&) = delete;
    OnednnConv& operator=(const OnednnConv&) = delete;

    // Whether Run takes `x`: 4-D, dense NHWC (channels_last), fp32 or bf16, I channels. With
    // int8, bf16 inputs run in int8 (fp32 ones in fp32).
    bool Accepts(const torch::Tensor& x) const;
    // conv(x) + bias, then the ReLU if made with relu; NHWC, x's dtype. With `accumulate` (the
    // output's shape, dtype and layout; written in place and returned): conv(x) + bias +
    // accumulate, then the ReLU if relu_after_sum (as a ResNet block ends) whatever the
    // constructor's relu says. Undefined when x or accumulate does not fit or oneDNN has no
    // kernel for this shape: the caller falls back to libtorch.
    torch::Tensor Run(const torch::Tensor& x, torch::Tensor* accumulate = nullptr,
                      bool relu_after_sum = false) const;

    // The kernel oneDNN chose for x (for tests and bench output), "" when none.
    std::string KernelFor(const torch::Tensor& x) const;
    bool int8() const { return int8_; }

  private:
    struct Plan;
    enum Post { kPlain, kSum, kSumRelu };  // the post-ops
    // N, H, W, dtype, Post, and for int8 inputs 1 + 2 x (exponent + 1024) + signed (0: none).
    using Key = std::tuple<int64_t, int64_t, int64_t, int, int, int>;
    std::shared_ptr<const Plan> PlanFor(const torch::Tensor& x, int post,
                                        const Int8Range* int8) const;
    // The plan for x: int8 at x's own step when made with int8 and x is bf16 and finite.
    std::shared_ptr<const Plan> PlanForInput(const torch::Tensor& x, int post) const;

    torch::Tensor weight_, bias_;  // fp32; [O, I, kh, kw] laid out OHWI (channels_last) / [O]
    int64_t stride_, padding_;
    bool relu_;
    bool int8_;
    std::vector<float> weight_scales_;  // int8: the step of each output channel's weights
    mutable std::mutex mutex_;
    mutable std::map<Key, std::shared_ptr<const Plan>> plans_;  // null: no kernel, fall back
};

}  // namespace coral::net
