#pragma once
// A linear layer of inference at a low precision (y = W x + b, then an optional ReLU): the MLP's
// layers after SetPrecision (Precision.hpp). bf16 runs them on oneDNN's inner product
// (onednn/OnednnLinear.hpp), int8 on int8 weights (Int8Linear.hpp).
#include <torch/torch.h>

namespace coral::net {

class InferenceLinear {
  public:
    virtual ~InferenceLinear() = default;
    // x [B, K] fp32 on the CPU -> [B, N] fp32. Undefined when this layer cannot run x (the
    // caller runs the fp32 layers).
    virtual torch::Tensor Run(const torch::Tensor& x) const = 0;
};

}  // namespace coral::net
