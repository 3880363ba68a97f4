#pragma once
// The projection layer for inference (issue 15): the same bilinear sample as ProjectToBev
// (grid_sample, align_corners = false, zeros padding, times the mask), gathered from NHWC
// features so that each cell reads its four taps' channels as contiguous rows. libtorch 1.13's
// grid_sample on NCHW features reads one value per tap and channel (0.65 ms of the lite
// network's 5 - 6 ms). No gradient: training keeps ProjectToBev.
#include <torch/torch.h>

#include <cstdint>
#include <vector>

#include "common/net/RowBand.hpp"

namespace coral::net {

// visual [B, C, H, W] (any float dtype and layout), grid [B, R, K, 2] fp32 (x, y in [-1, 1]),
// mask [B, 1, R, K] fp32. Returns [B, C, R, K] fp32, NHWC in memory (channels_last) when
// `channels_last`, else contiguous. A cell whose mask is 0 or whose coordinates are not finite
// is zero. Throws c10::Error on mismatched shapes.
torch::Tensor GatherToBev(const torch::Tensor& visual, const torch::Tensor& grid,
                          const torch::Tensor& mask, bool channels_last);

// The rows of an H x W feature map that GatherToBev reads for each sample of grid and mask (the
// rows of every tap of every unmasked cell inside the map, weight 0 included); an empty band
// for a sample that reads none. The visual stream computes its last convolution at those rows
// only (OnednnConv::RunRows). Throws c10::Error on mismatched shapes.
std::vector<RowBand> TappedRows(const torch::Tensor& grid, const torch::Tensor& mask,
                                int64_t height, int64_t width);

// The inputs of a gather, checked (c10::Error naming `who` on mismatched shapes) and in the
// layout GatherCells reads: features [B, H, W, C] rows of channels, bf16 or else fp32 (a no-op
// for the streams' NHWC output), grid and mask fp32 contiguous.
struct BevInputs {
    BevInputs(const torch::Tensor& visual, const torch::Tensor& grid, const torch::Tensor& mask,
              const char* who);
    torch::Tensor features, grid, mask;
    int64_t batch, channels, height, width;  // of the features
    int64_t rows, cols;                      // of the BEV grid
    // GatherCells of sample b's cells [begin, end) into out (cell-indexed, as GatherCells).
    void Gather(int64_t b, int64_t begin, int64_t end, float* out, uint8_t* sampled) const;
    // Sample b's grid and mask.
    const float* Grid(int64_t b) const;
    const float* Mask(int64_t b) const;
};

// GatherToBev's cells [begin, end) of one sample: features [H, W, C] fp32 rows of channels,
// grid_xy [cells, 2], mask [cells]; writes C values per cell at out + cell * C. A cell without
// taps (masked, outside the image or not finite) is zero; with `sampled` (indexed as the cells)
// it is left unwritten and sampled[cell] set to 0 instead (1 for the others).
void GatherCells(const float* features, int64_t height, int64_t width, int64_t channels,
                 const float* grid_xy, const float* mask, int64_t begin, int64_t end, float* out,
                 uint8_t* sampled = nullptr);
// The same for bf16 features given as their bit patterns (the same values as gathering them
// converted to fp32).
void GatherCells(const uint16_t* features, int64_t height, int64_t width, int64_t channels,
                 const float* grid_xy, const float* mask, int64_t begin, int64_t end, float* out,
                 uint8_t* sampled = nullptr);

}  // namespace coral::net
