#pragma once
// The dynamic int8 quantization of a convolution's input (issue 15, `model_precision: int8`):
// every call measures its own bf16 input and picks the power-of-two step at which the input fits
// 8 bits, so no calibration data is needed and no input saturates. oneDNN 2.6's int8 kernels
// take their output scales only when the primitive is made (no runtime scales on brgconv), so
// the step is a power of two: a convolution meets only a handful of them (one primitive each,
// OnednnConv), and the input keeps 7 - 8 significant bits (a step below 2x the ideal one).
#include <cstddef>
#include <cstdint>

namespace coral::net {

// Steps from 2^-kMaxStepExponent to 2^kMaxStepExponent: the step and its inverse times any
// weight step stay normal floats.
constexpr int kMaxStepExponent = 100;

struct Int8Range {
    // false: an infinity or NaN in the input, or a step beyond kMaxStepExponent (the caller
    // runs bf16)
    bool usable = true;
    bool is_signed = false;  // a value below zero: s8 (step max|x| / 127), else u8 (max / 255)
    int exponent = 0;        // the step is 2^exponent; 0 for an all-zero input
};

// The range of n bf16 values given as their bit patterns.
Int8Range Bf16Int8Range(const uint16_t* bits, size_t n);

}  // namespace coral::net
