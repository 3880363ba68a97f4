#pragma once
// A linear layer of inference on int8 weights (issue 15, `model_precision: int8`): the MLP. The
// paper preset's first MLP layer holds 16,384 x 1,024 weights, read in full for every descriptor
// at batch 1, so the layer runs at memory speed: 32 MB in bf16 (oneDNN's inner product), 16 MB
// here. Each weight row is quantized symmetrically at its own step (max |w| / 127); each input
// row at its own 16-bit step (max |x| / 32767), split into a high and a low byte that AVX512-VNNI
// multiplies against the same weight bytes (vpdpbusd, unsigned x signed). The input keeps more
// bits than bf16 does; the only error of note is the weights' rounding. The integer sums are
// exact, one float multiply per output turns them back. oneDNN 2.6 has no such layer: its int8
// inner product would quantize the input to 8 bits at a step fixed when its primitive is made.
#include <torch/torch.h>

#include <cstdint>
#include <vector>

#include "common/net/InferenceLinear.hpp"

namespace coral::net {

class Int8Linear : public InferenceLinear {
  public:
    // weight [N, K] and bias [N] (or undefined) in fp32; K at most kMaxInputs.
    Int8Linear(const torch::Tensor& weight, const torch::Tensor& bias, bool relu);

    // The longest input whose sums fit int32: K x 255 x 127 < 2^31.
    static constexpr int64_t kMaxInputs = 65536;

    // x [B, K] fp32 on the CPU -> [B, N] fp32; each row alone (the same bits in any batch).
    // Undefined on a CPU without AVX512-VNNI, for an x of another shape or type, or a row with
    // an infinity or NaN (the caller's fp32 layer carries it).
    torch::Tensor Run(const torch::Tensor& x) const override;

    // The weights the kernel multiplies, [N, K] fp32 (each row's int8 values times its step).
    torch::Tensor DequantizedWeight() const;

  private:
    int64_t outputs_, inputs_;
    int64_t groups_;  // of kGroupRows outputs, the last one padded with zero weights
    int64_t quads_;   // of 4 inputs, the last one padded
    // [groups][quads][kGroupRows][4]: one 64-byte load holds 16 outputs x 4 inputs, as vpdpbusd
    // takes them.
    std::vector<int8_t> weights_;
    std::vector<int32_t> row_sums_;  // of each output's int8 weights (the inputs' offset)
    std::vector<float> steps_, bias_;
    bool relu_;
};

}  // namespace coral::net
