#pragma once
// A matrix product of inference in fp32 on oneDNN's matmul, on libtorch's threads: NetVLAD's two
// products per sample (NetVladInference.cpp). Through libtorch they ran on OpenBLAS, which the
// network keeps at one thread beside libtorch's (SetTorchThreads): 0.3 ms of the paper preset's
// pass for 13 MFLOP, the other thread waiting. A primitive per shape and strides, made once.
#include <torch/torch.h>

namespace coral::net {

// a [M, K] x b [K, N] (+ bias [N] on every row) -> [M, N] fp32, contiguous. a and b may be
// transposed views (any strides). Undefined when they are not 2-D fp32 CPU tensors of matching
// sizes, when the product would record a gradient, or when oneDNN has only its reference kernel
// here (the caller runs libtorch's product).
torch::Tensor OnednnMatmul(const torch::Tensor& a, const torch::Tensor& b,
                           const torch::Tensor& bias = {});

}  // namespace coral::net
