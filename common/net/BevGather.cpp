#include "common/net/BevGather.hpp"

#include <ATen/Parallel.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

#include "common/core/Bf16.hpp"
#include "common/core/CpuClones.hpp"

namespace coral::net {
namespace {

// out[c] = sum of w * row[c] over the taps inside the H x W map (zeros padding); T: fp32, or
// bf16 as its bit patterns (uint16_t).
template <typename T>
struct Taps {
    const T* row[4];
    float weight[4];
    int count = 0;
};

inline float Value(float v) { return v; }
inline float Value(uint16_t bits) { return Bf16ToFloat(bits); }

// The source pixel of a grid coordinate, as grid_sample unnormalises it (align_corners = false):
// ((g + 1) * size - 1) / 2.
float Unnormalise(float g, int64_t size) { return ((g + 1.f) * size - 1.f) / 2.f; }

// The top-left tap (x0, y0) of a grid coordinate and its fractions (ax, ay); false when every
// tap is padding.
bool TapOrigin(float gx, float gy, int64_t height, int64_t width, int64_t& x0, int64_t& y0,
               float& ax, float& ay) {
    const float ix = Unnormalise(gx, width), iy = Unnormalise(gy, height);
    // Outside (-1, size) every tap is padding; this also keeps floor() of huge values and NaN
    // (every comparison false) away from the integer conversion.
    if (!(ix > -1.f && ix < static_cast<float>(width) && iy > -1.f &&
          iy < static_cast<float>(height)))
        return false;
    const float fx = std::floor(ix), fy = std::floor(iy);
    x0 = static_cast<int64_t>(fx), y0 = static_cast<int64_t>(fy);
    ax = ix - fx, ay = iy - fy;  // weights as grid_sample: (x1 - ix) = 1 - ax
    return true;
}

template <typename T>
Taps<T> FindTaps(const T* features, int64_t height, int64_t width, int64_t channels, float gx,
                 float gy) {
    Taps<T> taps;
    int64_t x0 = 0, y0 = 0;
    float ax = 0.f, ay = 0.f;
    if (!TapOrigin(gx, gy, height, width, x0, y0, ax, ay)) return taps;
    const float wx[2] = {1.f - ax, ax}, wy[2] = {1.f - ay, ay};
    for (int dy = 0; dy < 2; ++dy) {
        const int64_t y = y0 + dy;
        if (y < 0 || y >= height) continue;
        for (int dx = 0; dx < 2; ++dx) {
            const int64_t x = x0 + dx;
            if (x < 0 || x >= width) continue;
            taps.row[taps.count] = features + (y * width + x) * channels;
            taps.weight[taps.count] = wx[dx] * wy[dy];
            ++taps.count;
        }
    }
    return taps;
}

// GatherCells for features of type T, inlined into each CPU clone below.
template <typename T>
__attribute__((always_inline)) inline void GatherCellsOf(const T* features, int64_t height,
                                                         int64_t width, int64_t channels,
                                                         const float* grid_xy, const float* mask,
                                                         int64_t begin, int64_t end, float* out,
                                                         uint8_t* sampled) {
    for (int64_t i = begin; i < end; ++i) {
        float* o = out + i * channels;
        const float weight = mask[i];
        const Taps<T> taps = weight == 0.f ? Taps<T>{}
                                           : FindTaps(features, height, width, channels,
                                                      grid_xy[2 * i], grid_xy[2 * i + 1]);
        if (sampled) sampled[i] = taps.count > 0;
        if (taps.count == 0) {
            if (!sampled) std::memset(o, 0, channels * sizeof(float));
            continue;
        }
        for (int t = 0; t < taps.count; ++t) {
            const float w = taps.weight[t] * weight;
            const T* r = taps.row[t];
            if (t == 0) {
                for (int64_t c = 0; c < channels; ++c) o[c] = w * Value(r[c]);
            } else {
                for (int64_t c = 0; c < channels; ++c) o[c] += w * Value(r[c]);
            }
        }
    }
}

}  // namespace

CORAL_CPU_CLONES void GatherCells(const float* features, int64_t height, int64_t width,
                                  int64_t channels, const float* grid_xy, const float* mask,
                                  int64_t begin, int64_t end, float* out, uint8_t* sampled) {
    GatherCellsOf(features, height, width, channels, grid_xy, mask, begin, end, out, sampled);
}

CORAL_CPU_CLONES void GatherCells(const uint16_t* features, int64_t height, int64_t width,
                                  int64_t channels, const float* grid_xy, const float* mask,
                                  int64_t begin, int64_t end, float* out, uint8_t* sampled) {
    GatherCellsOf(features, height, width, channels, grid_xy, mask, begin, end, out, sampled);
}

BevInputs::BevInputs(const torch::Tensor& visual, const torch::Tensor& grid_,
                     const torch::Tensor& mask_, const char* who) {
    TORCH_CHECK(visual.dim() == 4 && grid_.dim() == 4 && mask_.dim() == 4, who,
                ": visual, grid and mask must be 4-D");
    batch = visual.size(0), channels = visual.size(1);
    height = visual.size(2), width = visual.size(3);
    rows = grid_.size(1), cols = grid_.size(2);
    TORCH_CHECK(grid_.size(0) == batch && grid_.size(3) == 2, who, ": grid must be [B, R, K, 2]");
    TORCH_CHECK(mask_.size(0) == batch && mask_.size(1) == 1 && mask_.size(2) == rows &&
                    mask_.size(3) == cols,
                who, ": mask must be [B, 1, R, K]");
    // bf16 stays bf16: GatherCells converts the values it reads (the paper preset's 56 x 56 x 256
    // map converted whole took 0.1 ms).
    features = (visual.scalar_type() == torch::kBFloat16 ? visual : visual.to(torch::kFloat))
                   .contiguous(torch::MemoryFormat::ChannelsLast);
    grid = grid_.to(torch::kFloat).contiguous();
    mask = mask_.to(torch::kFloat).contiguous();
}

void BevInputs::Gather(int64_t b, int64_t begin, int64_t end, float* out, uint8_t* sampled) const {
    const int64_t at = b * height * width * channels;
    if (features.scalar_type() == torch::kBFloat16)
        GatherCells(static_cast<const uint16_t*>(features.data_ptr()) + at, height, width, channels,
                    Grid(b), Mask(b), begin, end, out, sampled);
    else
        GatherCells(features.data_ptr<float>() + at, height, width, channels, Grid(b), Mask(b),
                    begin, end, out, sampled);
}
const float* BevInputs::Grid(int64_t b) const {
    return grid.data_ptr<float>() + 2 * b * rows * cols;
}
const float* BevInputs::Mask(int64_t b) const { return mask.data_ptr<float>() + b * rows * cols; }

std::vector<RowBand> TappedRows(const torch::Tensor& grid_, const torch::Tensor& mask_,
                                int64_t height, int64_t width) {
    TORCH_CHECK(grid_.dim() == 4 && grid_.size(3) == 2 && mask_.dim() == 4 &&
                    mask_.size(0) == grid_.size(0) && mask_.size(1) == 1 &&
                    mask_.size(2) == grid_.size(1) && mask_.size(3) == grid_.size(2),
                "TappedRows: grid [B, R, K, 2] and mask [B, 1, R, K]");
    const torch::Tensor grid = grid_.to(torch::kFloat).contiguous();
    const torch::Tensor mask = mask_.to(torch::kFloat).contiguous();
    const int64_t cells = grid.size(1) * grid.size(2);
    std::vector<RowBand> rows;
    for (int64_t b = 0; b < grid.size(0); ++b) {
        const float* g = grid.data_ptr<float>() + 2 * b * cells;
        const float* m = mask.data_ptr<float>() + b * cells;
        int64_t lo = height, hi = 0;
        for (int64_t i = 0; i < cells; ++i) {
            int64_t x0 = 0, y0 = 0;
            float ax = 0.f, ay = 0.f;
            // As GatherCells: a masked cell reads nothing; both rows of the taps, even at
            // weight 0 (the product with a stale value is read all the same).
            if (m[i] == 0.f || !TapOrigin(g[2 * i], g[2 * i + 1], height, width, x0, y0, ax, ay))
                continue;
            lo = std::min(lo, std::max<int64_t>(y0, 0));
            hi = std::max(hi, std::min<int64_t>(y0 + 2, height));
        }
        rows.push_back(lo < hi ? RowBand{lo, hi} : RowBand{});
    }
    return rows;
}

torch::Tensor GatherToBev(const torch::Tensor& visual, const torch::Tensor& grid,
                          const torch::Tensor& mask, bool channels_last) {
    const BevInputs in(visual, grid, mask, "GatherToBev");
    torch::Tensor out =
        torch::empty({in.batch, in.channels, in.rows, in.cols},
                     in.grid.options().memory_format(torch::MemoryFormat::ChannelsLast));
    float* op = out.data_ptr<float>();
    const int64_t cells = in.rows * in.cols;
    at::parallel_for(0, in.batch * cells, 256, [&](int64_t begin, int64_t end) {
        // Chunks may span samples: gather each sample's part with its own feature map.
        for (int64_t i = begin; i < end;) {
            const int64_t b = i / cells, stop = std::min(end, (b + 1) * cells);
            in.Gather(b, i - b * cells, stop - b * cells, op + b * cells * in.channels, nullptr);
            i = stop;
        }
    });
    return channels_last ? out : out.contiguous();
}

}  // namespace coral::net
