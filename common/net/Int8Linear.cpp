#include "common/net/Int8Linear.hpp"

#include <ATen/Parallel.h>
#include <immintrin.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "common/net/Precision.hpp"

namespace coral::net {
namespace {

constexpr int64_t kGroupRows = 64;  // outputs per group: four 16-lane accumulators
// Quads of inputs per pass over the batch: 64 KB of a group's weights, read from memory once and
// from the L2 cache by the other rows of the batch.
constexpr int64_t kChunkQuads = 256;
constexpr int32_t kOffset = 32768;  // a 16-bit input X is sent as X + 32768 = 256 high + low

// One input row at its step: high and low bytes of X + 32768, X = round(x / step) in
// [-32767, 32767]; the padding past n reads X = 0. False for an infinity or NaN.
__attribute__((target("avx512f,avx512bw"))) bool QuantizeRow(const float* x, int64_t n,
                                                             int64_t padded, uint8_t* high,
                                                             uint8_t* low, float* step) {
    __m512 top = _mm512_setzero_ps(), finite = _mm512_setzero_ps();
    int64_t k = 0;
    for (; k + 16 <= n; k += 16) {
        const __m512 v = _mm512_loadu_ps(x + k);
        top = _mm512_max_ps(top, _mm512_abs_ps(v));
        finite = _mm512_add_ps(finite, _mm512_mul_ps(v, _mm512_setzero_ps()));  // NaN if not
    }
    float largest = _mm512_reduce_max_ps(top);
    float nan_check = _mm512_reduce_add_ps(finite);
    for (int64_t t = k; t < n; ++t) {
        largest = std::max(largest, std::fabs(x[t]));
        nan_check += x[t] * 0.f;
    }
    if (!std::isfinite(nan_check) || !std::isfinite(largest)) return false;
    *step = largest > 0.f ? largest / 32767.f : 1.f;
    const float inverse = 1.f / *step;
    const __m512 scale = _mm512_set1_ps(inverse);
    const __m512i lo = _mm512_set1_epi32(-32767), hi = _mm512_set1_epi32(32767);
    const __m512i offset = _mm512_set1_epi32(kOffset), byte = _mm512_set1_epi32(255);
    for (k = 0; k + 16 <= n; k += 16) {
        __m512i q = _mm512_cvtps_epi32(_mm512_mul_ps(_mm512_loadu_ps(x + k), scale));  // nearest
        q = _mm512_add_epi32(_mm512_min_epi32(_mm512_max_epi32(q, lo), hi), offset);
        _mm_storeu_si128(reinterpret_cast<__m128i*>(high + k),
                         _mm512_cvtepi32_epi8(_mm512_srli_epi32(q, 8)));
        _mm_storeu_si128(reinterpret_cast<__m128i*>(low + k),
                         _mm512_cvtepi32_epi8(_mm512_and_si512(q, byte)));
    }
    for (; k < padded; ++k) {
        const int32_t q =
            k < n ? std::clamp<int32_t>(static_cast<int32_t>(std::nearbyint(x[k] * inverse)),
                                        -32767, 32767) +
                        kOffset
                  : kOffset;
        high[k] = static_cast<uint8_t>(q >> 8);
        low[k] = static_cast<uint8_t>(q & 255);
    }
    return true;
}

// Where weight (n, k) lies in the layout MultiplyGroup reads: [groups][quads][kGroupRows][4].
size_t WeightAt(int64_t n, int64_t k, int64_t quads) {
    return static_cast<size_t>(
        (((n / kGroupRows) * quads + k / 4) * kGroupRows + n % kGroupRows) * 4 + k % 4);
}

int32_t Load4(const uint8_t* p) {
    int32_t v;
    std::memcpy(&v, p, sizeof v);
    return v;
}

// A group's sums for every row of the batch: sums[b][0..63] of the weights times the high bytes,
// sums[b][64..127] times the low ones.
__attribute__((target("avx512f,avx512bw,avx512vnni"))) void MultiplyGroup(
    const int8_t* weights, int64_t quads, const uint8_t* high, const uint8_t* low, int64_t rows,
    int64_t row_stride, int32_t* sums) {
    std::fill(sums, sums + rows * 2 * kGroupRows, 0);
    for (int64_t c0 = 0; c0 < quads; c0 += kChunkQuads) {
        const int64_t c1 = std::min(quads, c0 + kChunkQuads);
        for (int64_t b = 0; b < rows; ++b) {
            int32_t* s = sums + b * 2 * kGroupRows;
            __m512i h0 = _mm512_loadu_si512(s), h1 = _mm512_loadu_si512(s + 16),
                    h2 = _mm512_loadu_si512(s + 32), h3 = _mm512_loadu_si512(s + 48);
            __m512i l0 = _mm512_loadu_si512(s + 64), l1 = _mm512_loadu_si512(s + 80),
                    l2 = _mm512_loadu_si512(s + 96), l3 = _mm512_loadu_si512(s + 112);
            const uint8_t* hb = high + b * row_stride;
            const uint8_t* lb = low + b * row_stride;
            for (int64_t c = c0; c < c1; ++c) {
                const __m512i hh = _mm512_set1_epi32(Load4(hb + 4 * c));
                const __m512i ll = _mm512_set1_epi32(Load4(lb + 4 * c));
                const int8_t* w = weights + c * 4 * kGroupRows;
                const __m512i w0 = _mm512_loadu_si512(w), w1 = _mm512_loadu_si512(w + 64),
                              w2 = _mm512_loadu_si512(w + 128), w3 = _mm512_loadu_si512(w + 192);
                h0 = _mm512_dpbusd_epi32(h0, hh, w0);
                h1 = _mm512_dpbusd_epi32(h1, hh, w1);
                h2 = _mm512_dpbusd_epi32(h2, hh, w2);
                h3 = _mm512_dpbusd_epi32(h3, hh, w3);
                l0 = _mm512_dpbusd_epi32(l0, ll, w0);
                l1 = _mm512_dpbusd_epi32(l1, ll, w1);
                l2 = _mm512_dpbusd_epi32(l2, ll, w2);
                l3 = _mm512_dpbusd_epi32(l3, ll, w3);
            }
            _mm512_storeu_si512(s, h0);
            _mm512_storeu_si512(s + 16, h1);
            _mm512_storeu_si512(s + 32, h2);
            _mm512_storeu_si512(s + 48, h3);
            _mm512_storeu_si512(s + 64, l0);
            _mm512_storeu_si512(s + 80, l1);
            _mm512_storeu_si512(s + 96, l2);
            _mm512_storeu_si512(s + 112, l3);
        }
    }
}

}  // namespace

Int8Linear::Int8Linear(const torch::Tensor& weight, const torch::Tensor& bias, bool relu)
    : relu_(relu) {
    TORCH_CHECK(weight.dim() == 2 && weight.size(1) <= kMaxInputs &&
                    (!bias.defined() || (bias.dim() == 1 && bias.size(0) == weight.size(0))),
                "Int8Linear: weight [N, K] with K <= ", kMaxInputs, " and bias [N]");
    const torch::Tensor w = weight.detach().to(torch::kFloat).contiguous();
    outputs_ = w.size(0);
    inputs_ = w.size(1);
    groups_ = (outputs_ + kGroupRows - 1) / kGroupRows;
    quads_ = (inputs_ + 3) / 4;
    weights_.assign(static_cast<size_t>(groups_ * quads_ * 4 * kGroupRows), 0);
    row_sums_.assign(static_cast<size_t>(outputs_), 0);
    steps_.assign(static_cast<size_t>(outputs_), 1.f);
    const float* from = w.data_ptr<float>();
    for (int64_t n = 0; n < outputs_; ++n) {
        const float* row = from + n * inputs_;
        float top = 0.f;
        for (int64_t k = 0; k < inputs_; ++k) top = std::max(top, std::fabs(row[k]));
        const float step = top > 0.f && std::isfinite(top) ? top / 127.f : 1.f;
        steps_[static_cast<size_t>(n)] = step;
        for (int64_t k = 0; k < inputs_; ++k) {
            const auto q = static_cast<int8_t>(
                std::isfinite(row[k]) ? std::clamp(std::nearbyint(row[k] / step), -127.f, 127.f)
                                      : 0.f);
            weights_[WeightAt(n, k, quads_)] = q;
            row_sums_[static_cast<size_t>(n)] += q;
        }
    }
    bias_.assign(static_cast<size_t>(outputs_), 0.f);
    if (bias.defined()) {
        const torch::Tensor b = bias.detach().to(torch::kFloat).contiguous();
        std::copy(b.data_ptr<float>(), b.data_ptr<float>() + outputs_, bias_.begin());
    }
}

torch::Tensor Int8Linear::Run(const torch::Tensor& x) const {
    if (x.dim() != 2 || x.size(1) != inputs_ || !x.device().is_cpu() ||
        x.scalar_type() != torch::kFloat || x.requires_grad() || x.size(0) < 1 ||
        !CpuHasAvx512Vnni())
        return {};
    const torch::Tensor in = x.contiguous();
    const int64_t rows = in.size(0), padded = quads_ * 4;
    std::vector<uint8_t> high(static_cast<size_t>(rows * padded)),
        low(static_cast<size_t>(rows * padded));
    std::vector<float> input_steps(static_cast<size_t>(rows));
    for (int64_t b = 0; b < rows; ++b)
        if (!QuantizeRow(in.data_ptr<float>() + b * inputs_, inputs_, padded,
                         high.data() + b * padded, low.data() + b * padded,
                         &input_steps[static_cast<size_t>(b)]))
            return {};
    torch::Tensor out = torch::empty({rows, outputs_}, x.options());
    float* y = out.data_ptr<float>();
    at::parallel_for(0, groups_, 1, [&](int64_t g0, int64_t g1) {
        std::vector<int32_t> sums(static_cast<size_t>(rows * 2 * kGroupRows));
        for (int64_t g = g0; g < g1; ++g) {
            MultiplyGroup(weights_.data() + WeightAt(g * kGroupRows, 0, quads_), quads_,
                          high.data(), low.data(), rows, padded, sums.data());
            for (int64_t b = 0; b < rows; ++b)
                for (int64_t r = 0; r < kGroupRows && g * kGroupRows + r < outputs_; ++r) {
                    const int64_t n = g * kGroupRows + r;
                    const int32_t* s = sums.data() + b * 2 * kGroupRows;
                    // sum w (X + 32768) = 256 sum w high + sum w low; less 32768 sum w.
                    const int64_t total = 256 * static_cast<int64_t>(s[r]) + s[kGroupRows + r] -
                                          int64_t{kOffset} * row_sums_[static_cast<size_t>(n)];
                    const float v = static_cast<float>(
                                        static_cast<double>(total) *
                                        (static_cast<double>(input_steps[static_cast<size_t>(b)]) *
                                         steps_[static_cast<size_t>(n)])) +
                                    bias_[static_cast<size_t>(n)];
                    y[b * outputs_ + n] = relu_ && !(v > 0.f) ? 0.f : v;
                }
        }
    });
    return out;
}

torch::Tensor Int8Linear::DequantizedWeight() const {
    torch::Tensor w = torch::empty({outputs_, inputs_});
    float* to = w.data_ptr<float>();
    for (int64_t n = 0; n < outputs_; ++n)
        for (int64_t k = 0; k < inputs_; ++k)
            to[n * inputs_ + k] = weights_[WeightAt(n, k, quads_)] * steps_[static_cast<size_t>(n)];
    return w;
}

}  // namespace coral::net
