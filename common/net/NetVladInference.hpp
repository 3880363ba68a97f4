#pragma once
// NetVLAD for inference (issue 15): the same aggregation as NetVladImpl::forward (per-location
// L2 normalisation, soft assignment, residual sums, intra- and global L2 normalisation) in two
// matrix products, a softmax and two loops per sample, instead of about twenty tensor
// operations (four normalisations alone took 68 us of a 2.1 ms pass of the lite network, the
// assignment's 1x1 convolution libtorch's slow path). The same values up to the summation
// order of the products (tests/unit/NetVladInference_test.cpp).
#include <torch/torch.h>

namespace coral::net {

struct NetVladImpl;

// input [B, D, H, W] fp32 (any layout: NHWC read as it lies, others made NCHW); returns
// [B, K * D] fp32. No gradient.
torch::Tensor NetVladInference(const NetVladImpl& vlad, const torch::Tensor& input);

}  // namespace coral::net
