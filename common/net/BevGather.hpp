#pragma once
// The projection layer for inference (issue 15): the same bilinear sample as ProjectToBev
// (grid_sample, align_corners = false, zeros padding, times the mask), gathered from NHWC
// features so that each cell reads its four taps' channels as contiguous rows. libtorch 1.13's
// grid_sample on NCHW features reads one value per tap and channel (0.65 ms of the lite
// network's 5 - 6 ms). No gradient: training keeps ProjectToBev.
#include <torch/torch.h>

namespace coral::net {

// visual [B, C, H, W] (any float dtype and layout), grid [B, R, K, 2] fp32 (x, y in [-1, 1]),
// mask [B, 1, R, K] fp32. Returns [B, C, R, K] fp32, NHWC in memory (channels_last) when
// `channels_last`, else contiguous. A cell whose mask is 0 or whose coordinates are not finite
// is zero. Throws c10::Error on mismatched shapes.
torch::Tensor GatherToBev(const torch::Tensor& visual, const torch::Tensor& grid,
                          const torch::Tensor& mask, bool channels_last);

}  // namespace coral::net
