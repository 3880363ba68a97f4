#pragma once
// The CORAL-VLAD network (paper Fig. 2): visual stream (ResNet18 + FPN), projection layer,
// structural stream with fusion, NetVLAD and an MLP to an L2-normalised descriptor.
#include <torch/torch.h>

#include <opencv2/core.hpp>

#include <functional>
#include <memory>
#include <vector>

#include "common/net/BevPyramid.hpp"
#include "common/net/InferenceLinear.hpp"
#include "common/net/Layers.hpp"
#include "common/net/NetConfig.hpp"

namespace coral::net {

// A batch of preprocessed inputs (see Preprocess.hpp).
struct NetInput {
    torch::Tensor image;      // [B, 3, H, W] float, normalised RGB
    torch::Tensor elevation;  // [B, 1, R, C] float, grey / 255
    torch::Tensor grid;       // [B, R, C, 2] float, grid_sample coordinates
    torch::Tensor mask;       // [B, 1, R, C] float, 1 = cell projects into the image
};

// ResNet18 without max-pool, FPN back to the resolution of the first stage (H/2 x W/2).
struct VisualStreamImpl : torch::nn::Module {
    explicit VisualStreamImpl(const NetConfig& config);
    // With rows_read: only those rows of the output are read afterwards (FpnImpl::forward).
    torch::Tensor forward(const torch::Tensor& image, const RowsRead& rows_read = {});
    ConvBn stem{nullptr};
    torch::nn::ModuleList stages;
    Fpn fpn{nullptr};
};
TORCH_MODULE(VisualStream);

// Groups of 2/4/4/6/6 convs; projected visual features join after the residual groups 2..5
// ("Four") or after group 2 only ("First"), by concatenation or sum; last three groups merged
// by an FPN at the resolution of group 3.
struct StructuralStreamImpl : torch::nn::Module {
    StructuralStreamImpl(const NetConfig& config, int visual_channels);
    // bev/mask may be undefined for ele-only.
    torch::Tensor forward(const torch::Tensor& elevation, const torch::Tensor& bev,
                          const torch::Tensor& mask);
    // Inference with the fused groups' camera features made ahead (BevPyramid.hpp).
    torch::Tensor forward(const torch::Tensor& elevation, const BevPyramid& pyramid);
    bool FusesAt(int group) const;
    // Halvings of the BEV grid below the last fused group (0 when nothing fuses).
    int FusedDepth() const;
    FusionVariant variant;
    torch::nn::ModuleList groups;
    torch::nn::ModuleList fusion;   // one 1x1 ConvBn per fused group (Conv1x1(Pool(V)))
    std::vector<int> fusion_index;  // group -> index in fusion, -1 if none
    Fpn fpn{nullptr};

  private:
    // pooled_at(x): the camera features for a fused group's output x, at its size, in its
    // dtype and memory format.
    torch::Tensor Run(const torch::Tensor& elevation,
                      const std::function<torch::Tensor(const torch::Tensor&)>& pooled_at);
};
TORCH_MODULE(StructuralStream);

// The arithmetic of the visual and structural streams (set by SetPrecision, Precision.hpp).
struct StreamFormat {
    torch::ScalarType dtype = torch::kFloat;
    bool channels_last = false;  // NHWC activations (oneDNN's native order)
};

struct CoralVladImpl : torch::nn::Module {
    explicit CoralVladImpl(const NetConfig& config);
    // [B, descriptor_dim], unit norm, fp32. `visual`: the visual stream's output for
    // input.image when already made (CameraFeatures.hpp), else undefined.
    torch::Tensor forward(const NetInput& input, const torch::Tensor& visual = {});
    // The MLP on NetVLAD's output [B, K*D] (before the final normalisation); in inference on
    // low_mlp when set, else up to kMlpRowsAsVectors rows as matrix-vector products, more as the
    // Sequential's GEMMs.
    torch::Tensor Mlp(const torch::Tensor& vlad_output);
    static constexpr int64_t kMlpRowsAsVectors = 4;
    // The map NetVLAD aggregates, fp32.
    torch::Tensor Features(const NetInput& input, const torch::Tensor& visual = {});
    // A stream input in `streams` format. The streams run in it from their inputs on; the visual
    // features return to fp32 in the projection (Project), the pooled BEV features enter the
    // fusion convolutions in it, and NetVLAD and the MLP run in fp32 on the structural output.
    torch::Tensor ToStream(const torch::Tensor& t) const;
    // The projection layer on the visual stream's output: the BEV features the structural
    // stream fuses, fp32, NHWC with channels_last streams. Without a gradient to keep
    // (inference) through GatherToBev, else ProjectToBev.
    torch::Tensor Project(const torch::Tensor& visual_features, const NetInput& input) const;
    // Whether Features makes the fused groups' inputs through BevPyramid for these inputs
    // (bev_pyramid, inference, NHWC fp32 or bf16 streams, a grid that halves to the last fused
    // group), and that pyramid.
    bool UsesBevPyramid(const torch::Tensor& visual_features, const NetInput& input) const;
    BevPyramid MakeBevPyramid(const torch::Tensor& visual_features, const NetInput& input) const;
    StreamFormat streams;
    // Inference with NHWC streams: the fused groups' camera features through BevPyramid (false:
    // the projection, turns and pooling as tensor operations, for tests and benchmarks).
    bool bev_pyramid = true;
    // Inference of a fused variant: the visual stream's last convolution only at the rows of its
    // output the projection layer reads (TappedRows, OnednnConv::RunRows; the other rows zero,
    // the descriptor the same). A camera sees the ground and what stands on it in a band of its
    // rows; the paper preset's smoothing convolution is a third of its multiply-adds. False: the
    // whole map, for tests and benchmarks.
    bool sampled_rows = true;
    // The rows of the visual stream's output that Features reads for these inputs (TappedRows)
    // with sampled_rows in inference of a fused variant, else an empty function (all rows).
    RowsRead VisualRowsRead(const NetInput& input) const;
    NetConfig config;
    VisualStream visual{nullptr};
    StructuralStream structural{nullptr};
    NetVlad vlad{nullptr};
    torch::nn::Sequential mlp{nullptr};
    // At the low precisions (SetPrecision): the MLP's linear layers, each with the ReLU after
    // it, on oneDNN in bf16 (int8: on int8 weights, Int8Linear.hpp); empty at fp32 and in
    // training (train(true) drops it).
    std::vector<std::shared_ptr<const InferenceLinear>> low_mlp;
    void train(bool on = true) override;
};
TORCH_MODULE(CoralVlad);

int64_t CountParameters(torch::nn::Module& module);
// A lower bound on CountParameters(CoralVlad(config)) from the config alone: the convolution and
// linear weights, without biases, batch norms and shortcuts. It lets a loader refuse a config
// whose network the file's weights section cannot hold before building it (a damaged or hostile
// config could otherwise ask for terabytes). Double: the products of absurd sizes overflow int64.
double MinParameterCount(const NetConfig& config);

}  // namespace coral::net

namespace coral {
struct PreparedSample;
namespace net {
// Normalises a batch of prepared samples into tensors (Preprocess.hpp makes the samples).
// Without `images` the image tensor stays undefined (every visual feature made ahead).
NetInput ToTensors(const std::vector<const PreparedSample*>& batch, const NetConfig& config,
                   bool images = true);
// The network's image input of B RGB8 frames at the config's input size (PrepareImage's output):
// [B, 3, H, W] float with the config's mean and deviation (what ToTensors puts in NetInput::image).
torch::Tensor ImageTensor(const std::vector<const cv::Mat*>& rgb, const NetConfig& config);
}  // namespace net
}  // namespace coral
