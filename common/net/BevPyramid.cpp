#include "common/net/BevPyramid.hpp"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <functional>
#include <memory>

#include <ATen/Parallel.h>

#include "common/core/CpuClones.hpp"
#include "common/net/BevGather.hpp"

namespace coral::net {
namespace {

// Where cell (i, j) of the map turned by q quarter turns (torch::rot90(x, q, {2, 3}) of an
// R x K map) comes from: its row and column in the map itself.
struct Turn {
    int q;
    int64_t rows, cols;  // of the map before the turn
    void Source(int64_t i, int64_t j, int64_t& r, int64_t& c) const {
        switch (q) {
            case 0:
                r = i, c = j;
                break;
            case 1:
                r = j, c = cols - 1 - i;
                break;
            case 2:
                r = rows - 1 - i, c = cols - 1 - j;
                break;
            default:
                r = rows - 1 - j, c = i;
                break;
        }
    }
};

// The first level of the map turned by q quarter turns: the mean of each 2 x 2 block of the
// turned map, its cells added row by row as avg_pool2d adds them, for the features (n values a
// cell; a cell not sampled reads `zeros`) and for the mask, block rows [first, last). full,
// sampled, mask: the R x K map before the turn.
__attribute__((noinline)) CORAL_CPU_CLONES void FirstLevel(
    const float* full, const uint8_t* sampled, const float* zeros, const float* mask, int64_t rows,
    int64_t cols, int64_t n, int q, int64_t first, int64_t last, float* sum, float* weight) {
    const Turn turn{q, rows, cols};
    const int64_t half_cols = (q % 2 ? rows : cols) / 2;
    for (int64_t i = first; i < last; ++i)
        for (int64_t j = 0; j < half_cols; ++j) {
            const float* p[4];
            float m[4];
            for (int k = 0; k < 4; ++k) {
                int64_t r, c;
                turn.Source(2 * i + k / 2, 2 * j + k % 2, r, c);
                const int64_t cell = r * cols + c;
                p[k] = sampled[cell] ? full + cell * n : zeros;
                m[k] = mask[cell];
            }
            const int64_t block = i * half_cols + j;
            const float* __restrict a = p[0];
            const float* __restrict b = p[1];
            const float* __restrict c = p[2];
            const float* __restrict d = p[3];
            float* __restrict o = sum + block * n;
            for (int64_t k = 0; k < n; ++k) o[k] = (((a[k] + b[k]) + c[k]) + d[k]) / 4.f;
            weight[block] = (((m[0] + m[1]) + m[2]) + m[3]) / 4.f;
        }
}

// The next level: the mean of each 2 x 2 block of a rows x cols map of n values a cell, added as
// FirstLevel adds them, block rows [first, last).
__attribute__((noinline)) CORAL_CPU_CLONES void NextLevel(const float* in, int64_t cols, int64_t n,
                                                          int64_t first, int64_t last, float* out) {
    for (int64_t i = first; i < last; ++i)
        for (int64_t j = 0; j < cols / 2; ++j) {
            const float* __restrict a = in + ((2 * i) * cols + 2 * j) * n;
            const float* __restrict b = a + n;
            const float* __restrict c = a + cols * n;
            const float* __restrict d = c + n;
            float* __restrict o = out + (i * (cols / 2) + j) * n;
            for (int64_t k = 0; k < n; ++k) o[k] = (((a[k] + b[k]) + c[k]) + d[k]) / 4.f;
        }
}

// The bits of a float's bfloat16, rounded to nearest even as c10::BFloat16 rounds (NaN:
// 0x7FC0), in a form the compiler vectorises.
inline uint16_t Bf16Bits(float f) {
    uint32_t u;
    std::memcpy(&u, &f, sizeof u);
    const uint16_t rounded = static_cast<uint16_t>((u + (((u >> 16) & 1u) + 0x7FFFu)) >> 16);
    return f != f ? uint16_t{0x7FC0} : rounded;
}

// out (rows * cols cells of n values) = sum / max(weight, 1e-3), cell by cell, as fp32 or as
// bfloat16 bits.
__attribute__((noinline)) CORAL_CPU_CLONES void WriteMaskedFloat(const float* sum,
                                                                 const float* weight, int64_t cells,
                                                                 int64_t n, float* out) {
    for (int64_t i = 0; i < cells; ++i) {
        const float w = std::max(weight[i], 1e-3f);
        for (int64_t k = 0; k < n; ++k) out[i * n + k] = sum[i * n + k] / w;
    }
}
__attribute__((noinline)) CORAL_CPU_CLONES void WriteMaskedBf16(const float* sum,
                                                                const float* weight, int64_t cells,
                                                                int64_t n, uint16_t* out) {
    for (int64_t i = 0; i < cells; ++i) {
        const float w = std::max(weight[i], 1e-3f);
        for (int64_t k = 0; k < n; ++k) out[i * n + k] = Bf16Bits(sum[i * n + k] / w);
    }
}

}  // namespace

bool BevPyramid::Serves(int64_t rows, int64_t cols, int depth, int turns) {
    if (depth < 1 || depth > 30 || (turns != 1 && turns != 2 && turns != 4)) return false;
    const int64_t block = int64_t{1} << depth;
    return rows > 0 && cols > 0 && rows % block == 0 && cols % block == 0 &&
           (turns != 4 || rows == cols);
}

BevPyramid::BevPyramid(const torch::Tensor& visual, const torch::Tensor& grid,
                       const torch::Tensor& mask, int turns, int depth, torch::ScalarType dtype) {
    const BevInputs in(visual, grid, mask, "BevPyramid");
    const int64_t batch = in.batch, channels = in.channels, rows = in.rows, cols = in.cols;
    TORCH_CHECK(Serves(rows, cols, depth, turns), "BevPyramid: ", rows, " x ", cols,
                " does not halve ", depth, " times for ", turns, " turns");
    TORCH_CHECK(dtype == torch::kFloat || dtype == torch::kBFloat16,
                "BevPyramid: fp32 or bf16 only");
    const int64_t cells = rows * cols;
    const int step = 4 / turns;
    for (int l = 1; l <= depth; ++l) {
        // Odd quarter turns swap the sides; Serves() made them equal then.
        levels_.push_back(torch::empty(
            {turns * batch, channels, rows >> l, cols >> l},
            torch::TensorOptions(dtype).memory_format(torch::MemoryFormat::ChannelsLast)));
    }
    const std::vector<float> zeros(channels, 0.f);  // the cells without taps
    // One sample's pyramid with its own buffers. `parallel(n, grain, fn)` runs fn(begin, end)
    // over [0, n): serially where samples run side by side, else on libtorch's threads in
    // chunks of at least `grain` (batch 1 on two threads; the gather is most of the time).
    using Range = std::function<void(int64_t, int64_t)>;
    using Parallel = std::function<void(int64_t, int64_t, const Range&)>;
    constexpr int64_t kGrainValues = 1 << 14;  // a chunk's values: a thread's start is ~5 us
    auto one_sample = [&](int64_t b, const Parallel& parallel) {
        // Not zeroed: GatherCells writes every cell it samples, the rest read `zeros`.
        std::unique_ptr<float[]> full(new float[cells * channels]);
        std::vector<uint8_t> sampled(cells);
        // Per level: block means of the features and of the mask (the next level's input).
        std::vector<std::unique_ptr<float[]>> sum(depth + 1), weight(depth + 1);
        for (int l = 1; l <= depth; ++l) {
            sum[l].reset(new float[(cells >> (2 * l)) * channels]);
            weight[l].reset(new float[cells >> (2 * l)]);
        }
        parallel(cells, std::max<int64_t>(1, kGrainValues / (4 * channels)),
                 [&](int64_t begin, int64_t end) {
                     in.Gather(b, begin, end, full.get(), sampled.data());
                 });
        const float* mask_b = in.Mask(b);
        for (int t = 0; t < turns; ++t) {
            const Turn turn{t * step, rows, cols};
            const int64_t turned_cols = turn.q % 2 ? rows : cols;
            for (int l = 1; l <= depth; ++l) {
                const int64_t r = rows >> l, c = cols >> l;
                // Copy t of sample b: [C, r, c] with NHWC strides, r * c * C values.
                const int64_t at = (t * batch + b) * r * c * channels;
                parallel(
                    r, std::max<int64_t>(1, kGrainValues / (c * channels)),
                    [&](int64_t first, int64_t last) {
                        if (l == 1) {
                            FirstLevel(full.get(), sampled.data(), zeros.data(), mask_b, rows, cols,
                                       channels, turn.q, first, last, sum[1].get(),
                                       weight[1].get());
                        } else {  // from this copy's level before
                            const int64_t pc = turned_cols >> (l - 1);
                            NextLevel(sum[l - 1].get(), pc, channels, first, last, sum[l].get());
                            NextLevel(weight[l - 1].get(), pc, 1, first, last, weight[l].get());
                        }
                        const int64_t offset = first * c;  // the cells of these rows
                        if (dtype == torch::kFloat)
                            WriteMaskedFloat(
                                sum[l].get() + offset * channels, weight[l].get() + offset,
                                (last - first) * c, channels,
                                levels_[l - 1].data_ptr<float>() + at + offset * channels);
                        else
                            WriteMaskedBf16(sum[l].get() + offset * channels,
                                            weight[l].get() + offset, (last - first) * c, channels,
                                            reinterpret_cast<uint16_t*>(
                                                levels_[l - 1].data_ptr<at::BFloat16>()) +
                                                at + offset * channels);
                    });
            }
        }
    };
    if (batch >= at::get_num_threads()) {
        // Samples side by side on libtorch's intra-op threads (build-map's batches).
        at::parallel_for(0, batch, 1, [&](int64_t begin, int64_t end) {
            for (int64_t b = begin; b < end; ++b)
                one_sample(b, [](int64_t n, int64_t, const Range& fn) { fn(0, n); });
        });
    } else {
        for (int64_t b = 0; b < batch; ++b)
            one_sample(b, [](int64_t n, int64_t grain, const Range& fn) {
                at::parallel_for(0, n, grain, fn);
            });
    }
}

torch::Tensor BevPyramid::At(int64_t rows, int64_t cols) const {
    for (const torch::Tensor& level : levels_)
        if (level.size(2) == rows && level.size(3) == cols) return level;
    return torch::Tensor();
}

}  // namespace coral::net
