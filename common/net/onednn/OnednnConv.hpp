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
#include <optional>
#include <string>
#include <tuple>
#include <vector>

#include "common/net/RowBand.hpp"
#include "common/net/onednn/Int8Range.hpp"

namespace coral::net {

class OnednnConv {
  public:
    // An int8 input measured and quantized once for every int8 convolution that reads it (a
    // residual block's first convolution and its shortcut): u8 / s8 NHWC at the input's step.
    struct Quantized {
        Int8Range range;
        torch::Tensor data;  // the quantized bytes
    };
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
    // With `quantized` (Quantize(x) of a convolution of the same input x): x is not measured
    // and quantized again.
    torch::Tensor Run(const torch::Tensor& x, torch::Tensor* accumulate = nullptr,
                      bool relu_after_sum = false, const Quantized* quantized = nullptr) const;
    // Run for some output rows only: sample b's rows [rows[b].begin, rows[b].end) (widened to
    // multiples of kRowAlign, so that a few shapes serve every band), the sample's other rows
    // zero. Each band is one convolution over the input rows it reads, padded only where the
    // map ends: the rows it computes are those Run computes. For a stride-1 convolution whose
    // output a sampler reads at a few rows (the visual stream's last convolution, CoralVlad.cpp).
    // Undefined where Run would be, or for a stride other than 1 or rows of another batch size.
    torch::Tensor RunRows(const torch::Tensor& x, const std::vector<RowBand>& rows) const;
    static constexpr int64_t kRowAlign = 8;

    // x quantized as Run would quantize it; nothing when Run would not run x in int8.
    std::optional<Quantized> Quantize(const torch::Tensor& x) const;

    // The kernel oneDNN chose for x (for tests and bench output), "" when none.
    std::string KernelFor(const torch::Tensor& x) const;
    bool int8() const { return int8_; }

  private:
    struct Plan;
    enum Post { kPlain, kSum, kSumRelu };  // the post-ops
    // The padding of the map's top and bottom rows (a row band's are 0 where it does not end
    // at the map's edge).
    struct RowPads {
        int64_t top, bottom;
    };
    // N, H, W, dtype, Post, for int8 inputs 1 + 2 x (exponent + 1024) + signed (0: none), and
    // the row pads as top x 1024 + bottom.
    using Key = std::tuple<int64_t, int64_t, int64_t, int, int, int, int64_t>;
    std::shared_ptr<const Plan> PlanFor(const torch::Tensor& x, int post, const Int8Range* int8,
                                        RowPads pads) const;
    // x's range when this convolution runs x in int8: made with int8, x bf16 and of a usable
    // range (Int8Range.hpp); else none.
    std::optional<Int8Range> RangeOf(const torch::Tensor& x) const;
    // The plan for x: int8 at x's own step (RangeOf, or `known` when x was measured already)
    // where it has one, else x's own dtype.
    std::shared_ptr<const Plan> PlanForInput(const torch::Tensor& x, int post, RowPads pads,
                                             const Int8Range* known = nullptr) const;
    // The plan's reorder of x to its quantized input, written at `to`, queued on this thread's
    // stream (the caller waits for it).
    void QuantizeInput(const Plan& plan, const torch::Tensor& x, void* to) const;
    RowPads FullPads() const { return {padding_, padding_}; }
    // Runs a plan on input x (its plan's shape) into out (the plan's output shape, NHWC).
    // With `quantized`, the plan's quantized input is read from it.
    void Execute(const Plan& plan, const torch::Tensor& x, const torch::Tensor& out,
                 const Quantized* quantized = nullptr) const;

    torch::Tensor weight_, bias_;  // fp32; [O, I, kh, kw] laid out OHWI (channels_last) / [O]
    int64_t stride_, padding_;
    bool relu_;
    bool int8_;
    std::vector<float> weight_scales_;  // int8: the step of each output channel's weights
    mutable std::mutex mutex_;
    mutable std::map<Key, std::shared_ptr<const Plan>> plans_;  // null: no kernel, fall back
};

}  // namespace coral::net
