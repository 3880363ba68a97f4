#pragma once
// Low-precision inference (issue 15): the convolution streams of a folded network in bfloat16
// (their convolutions optionally in int8), NetVLAD in fp32 (StreamFormat, CoralVlad.hpp), the
// MLP on bf16 weights (int8: int8 weights, Int8Linear.hpp).
#include <string>

#include "common/core/Status.hpp"
#include "common/net/CoralVlad.hpp"

namespace coral::net {

// Whether this CPU (and its OS) runs AVX512-BF16 instructions, which oneDNN's fast bf16
// convolutions need; elsewhere oneDNN emulates bf16, slower than fp32.
bool CpuHasAvx512Bf16();

// Whether this CPU runs AVX512-VNNI, which oneDNN's fast int8 convolutions need.
bool CpuHasAvx512Vnni();

// "fp32", "bf16" or "int8" (channels_last: NHWC weights and activations) on a network in eval
// mode with its batch norms folded (FoldBatchNorms). fp32 undoes an earlier low precision.
// int8: the activations in bf16 and every convolution on oneDNN in int8, each input quantized
// at its own step (onednn/Int8Range.hpp), and the MLP on int8 weights (Int8Linear.hpp); needs
// channels_last, onednn and AVX512-VNNI as well.
// Refuses another name and a precision this CPU lacks the instructions for, naming the reason.
// With channels_last and `onednn` the folded convolutions run on oneDNN directly (Layers.hpp).
Status SetPrecision(CoralVladImpl& net, const std::string& precision, bool channels_last,
                    bool onednn = true);

// The least cosine over rows of two [B, D] descriptor batches.
double MinRowCosine(const torch::Tensor& a, const torch::Tensor& b);

// The least cosine between the network's descriptors at its precision and at fp32 on a fixed
// synthetic batch (BenchInput.hpp): the check a low-precision model must pass before use. Runs
// the network at fp32 for a moment: not while other threads use it.
double PrecisionAgreement(CoralVladImpl& net);

}  // namespace coral::net
