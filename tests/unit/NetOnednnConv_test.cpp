// OnednnConv (folded convolutions of inference on oneDNN directly) against libtorch's conv2d:
// the network's kernel sizes and strides, its fused ReLU and residual sums, fp32 and bf16; and
// a whole network with and without it.
#include <gtest/gtest.h>

#include <atomic>
#include <thread>
#include <vector>

#include "common/net/BenchInput.hpp"
#include "common/net/CoralVlad.hpp"
#include "common/net/DescriptorModel.hpp"
#include "common/net/NetConfig.hpp"
#include "common/net/NetYaml.hpp"
#include "common/net/Precision.hpp"
#include "common/net/onednn/OnednnConv.hpp"
#include "tests/unit/NetTestUtil.hpp"

namespace coral {
namespace {
namespace F = torch::nn::functional;

struct Shape {
    int64_t batch, in, out, size, kernel, stride;
};

torch::Tensor Nhwc(const torch::Tensor& t) {
    return t.contiguous(torch::MemoryFormat::ChannelsLast);
}

class OnednnConvShapes : public ::testing::TestWithParam<Shape> {};

TEST_P(OnednnConvShapes, EqualsLibtorchWithReluAndResidual) {
    const Shape p = GetParam();
    torch::manual_seed(p.in * 100 + p.out + p.kernel);
    c10::InferenceMode guard;
    const torch::Tensor w = torch::randn({p.out, p.in, p.kernel, p.kernel}) * 0.2;
    const torch::Tensor b = torch::randn({p.out});
    const torch::Tensor x = Nhwc(torch::randn({p.batch, p.in, p.size, p.size}));
    const int64_t pad = p.kernel / 2;
    const torch::Tensor want =
        F::conv2d(x.contiguous(), w, F::Conv2dFuncOptions().bias(b).stride(p.stride).padding(pad));
    if (net::OnednnConv(w, b, p.stride, pad, false).KernelFor(x).empty())
        GTEST_SKIP() << "oneDNN has only its reference kernel for this shape on this CPU (it "
                        "stays on libtorch's convolution)";
    for (const bool relu : {false, true}) {
        net::OnednnConv conv(w, b, p.stride, pad, relu);
        EXPECT_EQ(conv.KernelFor(x).rfind("ref", 0), std::string::npos) << conv.KernelFor(x);
        const torch::Tensor got = conv.Run(x);
        ASSERT_TRUE(got.defined());
        ASSERT_EQ(got.sizes(), want.sizes());
        EXPECT_TRUE(got.is_contiguous(torch::MemoryFormat::ChannelsLast));
        EXPECT_LT(test::MaxAbsDiff(got, relu ? torch::relu(want) : want), 1e-4) << "relu " << relu;
        EXPECT_LT(test::MaxAbsDiff(conv.Run(x), got), 1e-6);  // the plan is reused
    }
    // The residual forms: + acc, then ReLU or not (acc is written in place).
    net::OnednnConv conv(w, b, p.stride, pad, /*relu=*/false);
    const torch::Tensor skip = Nhwc(torch::randn(want.sizes()));
    for (const bool relu_after : {false, true}) {
        torch::Tensor acc = skip.clone(torch::MemoryFormat::ChannelsLast);
        const torch::Tensor got = conv.Run(x, &acc, relu_after);
        ASSERT_TRUE(got.defined());
        EXPECT_EQ(got.data_ptr(), acc.data_ptr());
        const torch::Tensor sum = want + skip;
        EXPECT_LT(test::MaxAbsDiff(got, relu_after ? torch::relu(sum) : sum), 1e-4);
    }
    // bf16: oneDNN's bf16 kernels on weights converted from the fp32 fold.
    if (net::CpuHasAvx512Bf16()) {
        const torch::Tensor got = conv.Run(x.to(torch::kBFloat16));
        ASSERT_TRUE(got.defined());
        EXPECT_EQ(got.scalar_type(), torch::kBFloat16);
        const double scale = want.abs().max().item<double>();
        EXPECT_LT(test::MaxAbsDiff(got, want), 0.02 * scale);
    }
}

INSTANTIATE_TEST_SUITE_P(NetworkLayers, OnednnConvShapes,
                         ::testing::Values(Shape{1, 3, 16, 64, 7, 2},    // visual stem
                                           Shape{2, 1, 16, 80, 3, 1},    // structural input
                                           Shape{2, 16, 16, 80, 3, 1},   //
                                           Shape{2, 16, 24, 80, 3, 2},   // a stage's first block
                                           Shape{2, 16, 24, 80, 1, 2},   // its 1x1 shortcut
                                           Shape{1, 96, 96, 4, 3, 1},    // the smallest maps
                                           Shape{3, 48, 32, 5, 1, 1},    // odd size, 1x1
                                           Shape{1, 24, 40, 7, 3, 2}));  // odd size, stride 2

TEST(OnednnConv, LeavesWhatItCannotTakeToLibtorch) {
    c10::InferenceMode guard;
    net::OnednnConv conv(torch::randn({8, 4, 3, 3}), torch::randn({8}), 1, 1, true);
    EXPECT_FALSE(conv.Run(torch::randn({1, 4, 9, 9})).defined());        // NCHW
    EXPECT_FALSE(conv.Run(Nhwc(torch::randn({1, 5, 9, 9}))).defined());  // channels
    EXPECT_FALSE(conv.Run(Nhwc(torch::randn({1, 4, 9, 9}).to(torch::kDouble))).defined());
    EXPECT_FALSE(conv.Run(torch::randn({4, 9, 9})).defined());
    const torch::Tensor x = Nhwc(torch::randn({1, 4, 9, 9}));
    torch::Tensor wrong = Nhwc(torch::zeros({1, 8, 8, 8}));  // not the output's shape
    EXPECT_FALSE(conv.Run(x, &wrong, true).defined());
    EXPECT_EQ(wrong.abs().sum().item<float>(), 0.f);  // left alone
}

TEST(OnednnConv, RunsFromSeveralThreadsAtOnce) {
    c10::InferenceMode guard;
    const torch::Tensor w = torch::randn({16, 16, 3, 3}), b = torch::randn({16});
    net::OnednnConv conv(w, b, 1, 1, true);
    const torch::Tensor x = Nhwc(torch::randn({2, 16, 20, 20}));
    const torch::Tensor want = conv.Run(x);
    if (!want.defined()) GTEST_SKIP() << "oneDNN has no optimised kernel for this shape here";
    std::vector<std::thread> threads;
    std::atomic<int> bad{0};
    for (int t = 0; t < 4; ++t)
        threads.emplace_back([&] {
            c10::InferenceMode g;
            for (int i = 0; i < 50; ++i)
                if (test::MaxAbsDiff(conv.Run(x), want) > 1e-6) ++bad;
        });
    for (auto& t : threads) t.join();
    EXPECT_EQ(bad.load(), 0);
}

// The shipped preset's network, folded, with the oneDNN convolutions and without them.
TEST(OnednnConv, NetworkGivesTheSameDescriptors) {
    auto config = NetPreset("lite");
    ASSERT_TRUE(config.ok());
    config->structural_turns = 2;
    torch::manual_seed(4);
    net::CoralVlad reference(*config);
    reference->eval();
    net::FoldBatchNorms(*reference);
    net::ConvertFoldedConvs(*reference, torch::kFloat, /*channels_last=*/true, /*onednn=*/false);
    reference->streams.channels_last = true;
    torch::manual_seed(4);
    net::CoralVlad fast(*config);
    fast->eval();
    net::FoldBatchNorms(*fast);
    ASSERT_TRUE(net::SetPrecision(*fast, "fp32", /*channels_last=*/true).ok());
    c10::InferenceMode guard;
    const net::NetInput input = net::RandomInput(*config, 3, /*seed=*/8);
    const torch::Tensor want = reference->forward(input);
    const torch::Tensor got = fast->forward(input);
    EXPECT_GT(net::MinRowCosine(got, want), 0.99999);
    EXPECT_LT(test::MaxAbsDiff(got, want), 1e-4);
}

// An identity block's residual sum runs in b's kernel into a tensor that holds x: x's own memory
// where nothing else holds x (a block inside a stage), else a copy, so that a caller's x is never
// written. Both give the block of libtorch's convolutions.
TEST(OnednnConv, AnIdentityBlockSumsInPlaceOnlyIntoAnInputNoOneElseHolds) {
    torch::manual_seed(6);
    net::BasicBlock reference(32, 32, 1), fast(32, 32, 1);
    torch::NoGradGuard no_grad;
    for (auto& p : fast->named_parameters())
        p.value().copy_(reference->named_parameters()[p.key()]);
    for (auto& b : fast->named_buffers()) b.value().copy_(reference->named_buffers()[b.key()]);
    for (auto* block : {&reference, &fast}) {
        (*block)->eval();
        net::FoldBatchNorms(**block);
    }
    net::ConvertFoldedConvs(*reference, torch::kFloat, /*channels_last=*/true, /*onednn=*/false);
    net::ConvertFoldedConvs(*fast, torch::kFloat, /*channels_last=*/true, /*onednn=*/true);
    c10::InferenceMode guard;
    const torch::Tensor x = Nhwc(torch::randn({2, 32, 12, 12}));
    const torch::Tensor kept = x.clone();
    const torch::Tensor want = reference->forward(x);
    const torch::Tensor held = fast->forward(x);
    EXPECT_TRUE(torch::equal(x, kept)) << "the caller's x was written";
    EXPECT_NE(held.data_ptr(), x.data_ptr());
    EXPECT_LT(test::MaxAbsDiff(held, want), 1e-4);
    torch::Tensor alone = x.clone(torch::MemoryFormat::ChannelsLast);
    const void* memory = alone.data_ptr();
    const torch::Tensor in_place = fast->Forward(std::move(alone));
    EXPECT_EQ(in_place.data_ptr(), memory) << "the sum in x's own memory";
    EXPECT_LT(test::MaxAbsDiff(in_place, want), 1e-4);
    // A stage of two: the second block takes the first one's output alone.
    torch::nn::Sequential stage;
    stage->push_back(reference);
    stage->push_back(fast);
    const torch::Tensor twice = net::RunStage(*stage, x);
    EXPECT_TRUE(torch::equal(x, kept));
    EXPECT_LT(test::MaxAbsDiff(twice, reference->forward(want)), 1e-4);
}

// ModelLoadOptions::warm_batches runs the network at batch sizes 1..N at load: the descriptors
// of a warmed model are those of a cold one, and batches of every size still embed.
TEST(OnednnConv, WarmUpLeavesDescriptorsAlone) {
    const NetConfig config = test::TinyNetConfig();
    const std::string yaml = NetConfigToYamlText(config);
    ModelLoadOptions warm;
    warm.warm_batches = 3;
    auto cold_model = DescriptorModel::CreateUntrained(yaml, 5);
    auto warm_model = DescriptorModel::CreateUntrained(yaml, 5, warm);
    ASSERT_TRUE(cold_model.ok() && warm_model.ok());
    std::vector<PlaceObservation> obs;
    for (uint64_t i = 0; i < 4; ++i) obs.push_back(test::TinyObservation(config, 20 + i));
    std::vector<const PlaceObservation*> batch;
    for (const auto& o : obs) batch.push_back(&o);
    auto a = (*cold_model)->Embed(batch);
    auto b = (*warm_model)->Embed(batch);
    ASSERT_TRUE(a.ok() && b.ok());
    ASSERT_EQ(a->size(), 4u);
    for (size_t i = 0; i < a->size(); ++i)
        for (size_t k = 0; k < (*a)[i].size(); ++k) EXPECT_NEAR((*a)[i][k], (*b)[i][k], 1e-5);
}

}  // namespace
}  // namespace coral
