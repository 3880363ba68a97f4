// Inference-only rewrites of the network keep its output: batch norms folded into the
// convolutions give the descriptors of the plain eval-mode network, and training drops the fold;
// the MLP of a few rows as matrix-vector products gives the Sequential's output, and at the low
// precisions the MLP's bf16 layers on oneDNN follow it.
#include <gtest/gtest.h>

#include "common/net/BenchInput.hpp"
#include "common/net/CoralVlad.hpp"
#include "common/net/Precision.hpp"
#include "tests/unit/NetTestUtil.hpp"

namespace coral {
namespace {

// Batch norms with statistics and affine parameters far from the identity, so that a wrong fold
// shows.
void RandomiseBatchNorms(torch::nn::Module& module) {
    torch::NoGradGuard no_grad;
    for (const auto& m : module.modules())
        if (auto* cb = dynamic_cast<net::ConvBnImpl*>(m.get())) {
            const int64_t n = cb->bn->running_mean.size(0);
            cb->bn->running_mean.copy_(torch::randn({n}));
            cb->bn->running_var.copy_(torch::rand({n}) * 3.0 + 0.2);
            cb->bn->weight.copy_(torch::randn({n}));
            cb->bn->bias.copy_(torch::randn({n}));
        }
}

TEST(NetFoldBatchNorms, SameDescriptorsAsTheUnfoldedNetwork) {
    for (FusionVariant v :
         {FusionVariant::kConFour, FusionVariant::kEleOnly, FusionVariant::kVisOnly}) {
        torch::manual_seed(3);
        NetConfig config = test::TinyNetConfig(v);
        config.structural_turns = v == FusionVariant::kConFour ? 2 : 1;
        net::CoralVlad model(config);
        RandomiseBatchNorms(*model);
        model->eval();
        const net::NetInput in = net::RandomInput(config, 3, 5);
        c10::InferenceMode guard;
        const torch::Tensor plain = model->forward(in);
        net::FoldBatchNorms(*model);
        const torch::Tensor folded = model->forward(in);
        EXPECT_LT((plain - folded).abs().max().item<float>(), 2e-5) << ToString(v);
        EXPECT_GT(plain.abs().sum().item<float>(), 0.f);
    }
}

TEST(NetFoldBatchNorms, TrainingDropsTheFold) {
    torch::manual_seed(4);
    const NetConfig config = test::TinyNetConfig();
    net::CoralVlad model(config);
    RandomiseBatchNorms(*model);
    model->eval();
    net::FoldBatchNorms(*model);
    model->train();
    for (const auto& m : model->modules())
        if (auto* cb = dynamic_cast<net::ConvBnImpl*>(m.get())) {
            EXPECT_FALSE(cb->folded_weight.defined());
        }
    // New statistics while training: eval mode must use them, not the old fold.
    RandomiseBatchNorms(*model);
    model->eval();
    const net::NetInput in = net::RandomInput(config, 2, 6);
    torch::NoGradGuard no_grad;
    const torch::Tensor plain = model->forward(in);
    net::FoldBatchNorms(*model);
    EXPECT_LT((plain - model->forward(in)).abs().max().item<float>(), 2e-5);
}

TEST(NetFoldBatchNorms, RefusesATrainingNetwork) {
    net::CoralVlad model(test::TinyNetConfig());
    model->train();
    EXPECT_THROW(net::FoldBatchNorms(*model), c10::Error);
}

// CoralVladImpl::Mlp: up to kMlpRowsAsVectors rows through addmv per layer and row, as the
// Sequential's addmm up to the summation order; more rows, and training, through the Sequential.
TEST(NetMlp, FewRowsAsMatrixVectorProducts) {
    const int64_t few = net::CoralVladImpl::kMlpRowsAsVectors;
    for (int hidden : {16, 0}) {  // Linear, ReLU, Linear; a single Linear
        NetConfig c = test::TinyNetConfig();
        c.mlp_hidden = hidden;
        torch::manual_seed(5);
        net::CoralVlad model(c);
        model->eval();
        {
            torch::NoGradGuard no_grad;  // non-zero biases, so that a dropped bias shows
            for (auto& p : model->mlp->named_parameters())
                if (p.key().find("bias") != std::string::npos) p.value().normal_();
        }
        c10::InferenceMode guard;
        const torch::Tensor v =
            torch::randn({few + 1, c.netvlad_clusters * c.structural_fpn_channels});
        const torch::Tensor want = model->mlp->forward(v);
        for (int64_t n = 1; n <= few; ++n) {
            const torch::Tensor got = model->Mlp(v.narrow(0, 0, n));
            ASSERT_EQ(got.sizes(), (std::vector<int64_t>{n, c.descriptor_dim}));
            EXPECT_LT(test::MaxAbsDiff(got, want.narrow(0, 0, n)), 1e-5) << hidden << " " << n;
        }
        EXPECT_TRUE(torch::equal(model->Mlp(v), want));  // more rows: the Sequential
    }
}

// bf16 weights and inputs, fp32 sums: within 1% of the output's range of the fp32 layers, with
// each bias and the ReLU between the layers, at one row and at many; fp32 and training drop it.
TEST(NetMlp, LowPrecisionLayersFollowFp32) {
    if (!net::CpuHasAvx512Bf16()) GTEST_SKIP() << "this CPU has no AVX512-BF16";
    for (int hidden : {16, 0}) {
        NetConfig c = test::TinyNetConfig();
        c.mlp_hidden = hidden;
        torch::manual_seed(7);
        net::CoralVlad model(c);
        model->eval();
        {
            torch::NoGradGuard no_grad;
            for (auto& p : model->mlp->named_parameters())
                if (p.key().find("bias") != std::string::npos) p.value().normal_();
        }
        net::FoldBatchNorms(*model);
        ASSERT_TRUE(net::SetPrecision(*model, "bf16", /*channels_last=*/true).ok());
        ASSERT_EQ(model->low_mlp.size(), hidden > 0 ? 2u : 1u);
        c10::InferenceMode guard;
        const torch::Tensor v = torch::randn({9, c.netvlad_clusters * c.structural_fpn_channels});
        const torch::Tensor want = model->mlp->forward(v);
        const double range = want.abs().max().item<double>();
        for (int64_t n : {1, 9}) {
            const torch::Tensor got = model->Mlp(v.narrow(0, 0, n));
            ASSERT_EQ(got.sizes(), (std::vector<int64_t>{n, c.descriptor_dim}));
            EXPECT_LT(test::MaxAbsDiff(got, want.narrow(0, 0, n)), 0.01 * range) << hidden;
            EXPECT_GT(test::MaxAbsDiff(got, want.narrow(0, 0, n)), 0.0) << "bf16 did run";
        }
        ASSERT_TRUE(net::SetPrecision(*model, "fp32", /*channels_last=*/true).ok());
        EXPECT_TRUE(model->low_mlp.empty());
    }
    net::CoralVlad model(test::TinyNetConfig());
    model->eval();
    net::FoldBatchNorms(*model);
    ASSERT_TRUE(net::SetPrecision(*model, "bf16", /*channels_last=*/true).ok());
    EXPECT_FALSE(model->low_mlp.empty());
    model->train();
    EXPECT_TRUE(model->low_mlp.empty());
}

}  // namespace
}  // namespace coral
