#include "common/net/BevGather.hpp"

#include <ATen/Parallel.h>

#include <cmath>
#include <cstring>

namespace coral::net {
namespace {

// out[c] = sum of w * row[c] over the taps inside the H x W map (zeros padding).
struct Taps {
    const float* row[4];
    float weight[4];
    int count = 0;
};

// The source pixel of a grid coordinate, as grid_sample unnormalises it (align_corners = false):
// ((g + 1) * size - 1) / 2.
float Unnormalise(float g, int64_t size) { return ((g + 1.f) * size - 1.f) / 2.f; }

Taps FindTaps(const float* features, int64_t height, int64_t width, int64_t channels, float gx,
              float gy) {
    Taps taps;
    const float ix = Unnormalise(gx, width), iy = Unnormalise(gy, height);
    // Outside (-1, size) every tap is padding; this also keeps floor() of huge values and NaN
    // (every comparison false) away from the integer conversion.
    if (!(ix > -1.f && ix < static_cast<float>(width) && iy > -1.f &&
          iy < static_cast<float>(height)))
        return taps;
    const float fx = std::floor(ix), fy = std::floor(iy);
    const int64_t x0 = static_cast<int64_t>(fx), y0 = static_cast<int64_t>(fy);
    const float ax = ix - fx, ay = iy - fy;  // weights as grid_sample: (x1 - ix) = 1 - ax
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

}  // namespace

torch::Tensor GatherToBev(const torch::Tensor& visual, const torch::Tensor& grid,
                          const torch::Tensor& mask, bool channels_last) {
    TORCH_CHECK(visual.dim() == 4 && grid.dim() == 4 && mask.dim() == 4,
                "GatherToBev: visual, grid and mask must be 4-D");
    const int64_t batch = visual.size(0), channels = visual.size(1);
    const int64_t height = visual.size(2), width = visual.size(3);
    const int64_t rows = grid.size(1), cols = grid.size(2);
    TORCH_CHECK(grid.size(0) == batch && grid.size(3) == 2,
                "GatherToBev: grid must be [B, R, K, 2]");
    TORCH_CHECK(
        mask.size(0) == batch && mask.size(1) == 1 && mask.size(2) == rows && mask.size(3) == cols,
        "GatherToBev: mask must be [B, 1, R, K]");
    // [B, H, W, C] rows of channels; a no-op for the streams' NHWC fp32 output.
    const torch::Tensor features =
        visual.to(torch::kFloat).contiguous(torch::MemoryFormat::ChannelsLast);
    const torch::Tensor g = grid.to(torch::kFloat).contiguous();
    const torch::Tensor m = mask.to(torch::kFloat).contiguous();
    torch::Tensor out =
        torch::empty({batch, channels, rows, cols},
                     features.options().memory_format(torch::MemoryFormat::ChannelsLast));
    const float* f = features.data_ptr<float>();
    const float* gp = g.data_ptr<float>();
    const float* mp = m.data_ptr<float>();
    float* op = out.data_ptr<float>();
    const int64_t cells = rows * cols;
    at::parallel_for(0, batch * cells, 256, [&](int64_t begin, int64_t end) {
        for (int64_t i = begin; i < end; ++i) {
            float* o = op + i * channels;
            const float weight = mp[i];
            const Taps taps = weight == 0.f
                                  ? Taps{}
                                  : FindTaps(f + (i / cells) * height * width * channels, height,
                                             width, channels, gp[2 * i], gp[2 * i + 1]);
            if (taps.count == 0) {
                std::memset(o, 0, channels * sizeof(float));
                continue;
            }
            for (int t = 0; t < taps.count; ++t) {
                const float w = taps.weight[t] * weight;
                const float* r = taps.row[t];
                if (t == 0) {
                    for (int64_t c = 0; c < channels; ++c) o[c] = w * r[c];
                } else {
                    for (int64_t c = 0; c < channels; ++c) o[c] += w * r[c];
                }
            }
        }
    });
    return channels_last ? out : out.contiguous();
}

}  // namespace coral::net
