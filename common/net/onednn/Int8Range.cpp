#include "common/net/onednn/Int8Range.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

#include <ATen/Parallel.h>

#include "common/core/Bf16.hpp"
#include "common/core/CpuClones.hpp"

namespace coral::net {
namespace {

// The largest magnitude's bit pattern, over all values and over those with the sign bit set. For
// bf16 (as for any IEEE format) the magnitudes' bit patterns order as the magnitudes do, so the
// range is two integer maxima, in 16-bit vector instructions (the sign as a mask, no branch).
CORAL_CPU_CLONES void MagnitudeBits(const uint16_t* bits, size_t n, uint16_t* max_magnitude,
                                    uint16_t* max_negative) {
    uint16_t top = 0, negative = 0;
    for (size_t i = 0; i < n; ++i) {
        const uint16_t magnitude = bits[i] & 0x7fff;
        const uint16_t sign_mask = static_cast<uint16_t>(static_cast<int16_t>(bits[i]) >> 15);
        const uint16_t negative_magnitude = magnitude & sign_mask;
        top = magnitude > top ? magnitude : top;
        negative = negative_magnitude > negative ? negative_magnitude : negative;
    }
    *max_magnitude = top;
    *max_negative = negative;
}

}  // namespace

Int8Range Bf16Int8Range(const uint16_t* bits, size_t n) {
    // In chunks on libtorch's threads: one thread reading a 1.6 MB input left the other waiting
    // (paper preset, 3 ms per pass).
    constexpr int64_t kChunk = 1 << 15;
    const int64_t chunks = (static_cast<int64_t>(n) + kChunk - 1) / kChunk;
    std::vector<uint16_t> tops(chunks, 0);
    std::vector<uint16_t> negatives(chunks, 0);
    at::parallel_for(0, chunks, 4, [&](int64_t begin, int64_t end) {
        for (int64_t c = begin; c < end; ++c) {
            const size_t first = static_cast<size_t>(c * kChunk);
            MagnitudeBits(bits + first, std::min(n - first, static_cast<size_t>(kChunk)), &tops[c],
                          &negatives[c]);
        }
    });
    Int8Range range;
    uint16_t top = 0;
    for (int64_t c = 0; c < chunks; ++c) {
        top = std::max(top, tops[c]);
        // -0 is not below zero (oneDNN's ReLU writes 0 x a negative input, -0).
        range.is_signed = range.is_signed || negatives[c] != 0;
    }
    if (top >= 0x7f80) {  // the exponent field all ones: infinity or NaN
        range.usable = false;
        return range;
    }
    if (top == 0) return range;
    const float max_abs = Bf16ToFloat(top);
    const double levels = range.is_signed ? 127.0 : 255.0;
    range.exponent = static_cast<int>(std::ceil(std::log2(max_abs / levels)));
    range.usable = std::abs(range.exponent) <= kMaxStepExponent;
    return range;
}

}  // namespace coral::net
