#pragma once
// Building blocks of CORAL-VLAD (paper Sec. III-B/C) as libtorch modules. Internal to
// common/net and tools/train; DescriptorModel.hpp keeps torch out of everyone else's way.
#include <torch/torch.h>

#include <functional>
#include <memory>
#include <vector>

#include "common/net/RowBand.hpp"
#include "common/net/onednn/OnednnConv.hpp"

namespace coral::net {

// Counts multiply-adds x2 of convolutions and linear layers while a FlopScope is alive on this
// thread (for `coral bench-model`).
class FlopScope {
  public:
    FlopScope();
    ~FlopScope();
    double flops() const { return flops_; }
    static void Add(double flops);

  private:
    double flops_ = 0.0;
    FlopScope* previous_ = nullptr;
};

// 3x3 (or kxk) conv + batch norm (+ ReLU).
struct ConvBnImpl : torch::nn::Module {
    ConvBnImpl(int in, int out, int kernel, int stride, bool relu);
    torch::Tensor forward(const torch::Tensor& x);
    // forward(x) + acc, then the ReLU if `relu_after` (this ConvBn's own ReLU flag is not used).
    // Inference on oneDNN writes the sum into `acc` (which must be a fresh tensor of the
    // output's shape); elsewhere acc is left alone.
    torch::Tensor ForwardPlus(const torch::Tensor& x, torch::Tensor acc, bool relu_after);
    // forward(x) where only sample b's rows rows[b] are read afterwards: inference on oneDNN
    // computes those rows alone (OnednnConv::RunRows; the others zero), elsewhere all rows.
    torch::Tensor ForwardRows(const torch::Tensor& x, const std::vector<RowBand>& rows);
    // Inference: the batch norm's running statistics folded into the convolution (w' = w g / s,
    // b' = beta - mean g / s with s = sqrt(var + eps)), one convolution with a bias instead of
    // two passes. Used in eval mode only; train(true) drops it (the statistics change again).
    void FoldBatchNorm();
    void train(bool on = true) override;
    // forward (acc null) or ForwardPlus; with `quantized`, x as another int8 convolution
    // quantized it (OnednnConv::Quantize).
    torch::Tensor Apply(const torch::Tensor& x, torch::Tensor* acc, bool relu_out,
                        const OnednnConv::Quantized* quantized = nullptr);
    torch::nn::Conv2d conv{nullptr};
    torch::nn::BatchNorm2d bn{nullptr};
    bool relu;
    torch::Tensor folded_weight, folded_bias;  // undefined unless folded
    // The fold in a lower precision (ConvertFoldedConvs), used for inputs of that dtype; fp32
    // inputs still use the fp32 fold.
    torch::Tensor low_weight, low_bias;
    // With channels_last (ConvertFoldedConvs): the fp32 fold on oneDNN, for NHWC inputs of
    // either precision (bf16 weights converted from it); null otherwise.
    std::shared_ptr<const OnednnConv> onednn;
    // Whether model_precision int8 may quantize this convolution's input (ConvertFoldedConvs).
    // Off for the layers on the raw signals (CoralVlad.cpp): the visual stem and the structural
    // stream's first group, whose features of the elevation image span a range that one 8-bit
    // step per call cannot hold (docs/net.md: in int8 they moved the shipped model's descriptors
    // to cosine 0.977).
    bool int8_inputs = true;
};
TORCH_MODULE(ConvBn);

// FoldBatchNorm() on every ConvBn below `module`, which must be in eval mode (BAD use otherwise:
// throws). For inference-only copies of a network (DescriptorModel, bench-model).
void FoldBatchNorms(torch::nn::Module& module);

// After FoldBatchNorms: every folded ConvBn below `module` also holds its fold in `dtype` (bf16:
// oneDNN's bf16 kernels) and runs in it for inputs of that dtype; with channels_last the weights
// (the fp32 fold too) are laid out NHWC, oneDNN's native order, so NHWC activations need no
// reorder around each convolution, and (with `onednn`) the convolutions run on oneDNN directly
// (onednn/OnednnConv.hpp) instead of through libtorch's convolution; with `int8` as well
// (dtype bf16) they run bf16 inputs in int8 (OnednnConv), but for ConvBns without int8_inputs.
void ConvertFoldedConvs(torch::nn::Module& module, torch::ScalarType dtype, bool channels_last,
                        bool onednn = true, bool int8 = false);

// ResNet basic block: two 3x3 convs with an identity (or 1x1 projection) shortcut.
struct BasicBlockImpl : torch::nn::Module {
    BasicBlockImpl(int in, int out, int stride);
    torch::Tensor forward(const torch::Tensor& x);
    // forward; in inference on oneDNN, an identity shortcut's sum is written into x's own
    // memory when this call holds the only handle to x (moved in), else into a copy of x.
    torch::Tensor Forward(torch::Tensor x);
    ConvBn a{nullptr}, b{nullptr}, shortcut{nullptr};
};
TORCH_MODULE(BasicBlock);

// A stage of basic blocks, the first with the given stride.
torch::nn::Sequential MakeStage(int in, int out, int blocks, int stride);
// stage->forward(x), each block's output moved into the next block (BasicBlockImpl::Forward:
// no copy of it for an identity shortcut's sum).
torch::Tensor RunStage(torch::nn::SequentialImpl& stage, torch::Tensor x);

// The rows of an H x W output map that are read afterwards, per sample (the projection layer's,
// TappedRows); an empty function: all of them.
using RowsRead = std::function<std::vector<RowBand>(int64_t height, int64_t width)>;

// Top-down FPN: lateral 1x1 convs, nearest upsampling + sum down to the finest input, one 3x3
// smoothing conv. Inputs finest first.
struct FpnImpl : torch::nn::Module {
    FpnImpl(const std::vector<int>& in_channels, int out_channels);
    // With rows_read (inference): the smoothing convolution at those rows only (ForwardRows).
    torch::Tensor forward(const std::vector<torch::Tensor>& features,
                          const RowsRead& rows_read = {});
    torch::nn::ModuleList laterals;
    ConvBn smooth{nullptr};
};
TORCH_MODULE(Fpn);

// Parameter-free projection layer: bilinear sample of the visual feature map at each BEV cell's
// pixel (grid [B,R,C,2] in grid_sample coordinates, align_corners = false), zero where masked.
// Always in fp32 (torch 1.13's grid_sample has no bf16 kernel).
torch::Tensor ProjectToBev(const torch::Tensor& visual, const torch::Tensor& grid,
                           const torch::Tensor& mask);

// Masked average pooling of BEV features to a target size: cells without a pixel do not dilute
// the mean.
torch::Tensor MaskedPool(const torch::Tensor& bev, const torch::Tensor& mask, int64_t rows,
                         int64_t cols);

// MaskedPool to successively smaller sizes (the fused groups of the structural stream, each half
// the one before): a level that halves the previous one and divides the full map into equal
// blocks is pooled from the previous level (a mean of equal-sized block means is the block
// mean), a quarter of the work of pooling the full map again; any other size from the full
// map. Equals MaskedPool at every size.
class MaskedPyramid {
  public:
    MaskedPyramid(torch::Tensor bev, torch::Tensor mask);
    torch::Tensor At(int64_t rows, int64_t cols);

  private:
    torch::Tensor bev_, mask_;
    torch::Tensor sum_, weight_;  // mean of bev and of mask at the last size asked for
};

// NetVLAD (Arandjelovic et al.): soft assignment to K clusters, residual sums, intra- and
// global L2 normalisation. Output [B, K*D].
struct NetVladImpl : torch::nn::Module {
    NetVladImpl(int dim, int clusters);
    // Without a gradient in eval mode through NetVladInference (NetVladInference.hpp) unless
    // `fused_inference` is off (tests and benchmarks compare the two).
    torch::Tensor forward(const torch::Tensor& x);
    bool fused_inference = true;
    // NetVLAD's data-driven initialisation: centroids = K local descriptors drawn from a feature
    // map [B, D, H, W], assignment = scaled dot product with them. Without it the centroid term
    // dominates every residual and all descriptors start (and, under the lazy loss, stay) alike.
    void InitFromFeatures(const torch::Tensor& features, double alpha = 10.0);
    torch::nn::Conv2d assign{nullptr};
    torch::Tensor centroids;  // [K, D]
    int dim, clusters;
};
TORCH_MODULE(NetVlad);

}  // namespace coral::net
