// The MLP's layers on int8 weights (issue 15, `model_precision: int8`): Int8Linear's integer sums
// are exact, so the layer is the fp32 layer of its quantized weights and inputs; each row is the
// same bits alone and in a batch; a row it cannot quantize goes back to the caller.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>

#include "common/net/CoralVlad.hpp"
#include "common/net/Int8Linear.hpp"
#include "common/net/Precision.hpp"
#include "tests/unit/NetTestUtil.hpp"

namespace coral {
namespace {

namespace F = torch::nn::functional;

bool HasVnni() { return net::CpuHasAvx512Vnni(); }

// The layer in double on the given weights.
torch::Tensor Reference(const torch::Tensor& x, const torch::Tensor& w, const torch::Tensor& b,
                        bool relu) {
    torch::Tensor y =
        torch::matmul(x.to(torch::kDouble), w.to(torch::kDouble).t()) + b.to(torch::kDouble);
    return relu ? torch::relu(y) : y;
}

// Weights and inputs already on their steps (each weight row an integer multiple of its step with
// one at 127 steps, each input row integers with one at 32767): nothing is rounded, and the
// output is the exact sum but for the last float multiply. 70 outputs and 37 inputs: both
// padded in the kernel's layout.
TEST(Int8Linear, SumsAreExactOnWeightsAndInputsOnTheirSteps) {
    if (!HasVnni()) GTEST_SKIP() << "this CPU has no AVX512-VNNI";
    torch::manual_seed(3);
    const int64_t n = 70, k = 37;
    torch::Tensor q = torch::randint(-127, 128, {n, k}).to(torch::kFloat);
    q.select(1, 5).fill_(127);
    const torch::Tensor steps = torch::rand({n, 1}) * 0.1 + 0.001;
    const torch::Tensor w = q * steps;
    const torch::Tensor bias = torch::randn({n});
    torch::Tensor x = torch::randint(-32767, 32768, {4, k}).to(torch::kFloat);
    x.select(1, 0).fill_(-32767);
    const net::Int8Linear layer(w, bias, /*relu=*/false);
    const torch::Tensor dequantized = layer.DequantizedWeight();
    ASSERT_EQ(dequantized.sizes(), w.sizes());
    EXPECT_LT(test::MaxAbsDiff(dequantized, w), 1e-6);
    const torch::Tensor got = layer.Run(x);
    ASSERT_TRUE(got.defined());
    ASSERT_EQ(got.sizes(), (std::vector<int64_t>{4, n}));
    const torch::Tensor want = Reference(x, dequantized, bias, false);
    const double range = want.abs().max().item<double>();
    EXPECT_LT((got.to(torch::kDouble) - want).abs().max().item<double>(), 1e-6 * range);
}

// Random weights and inputs: within the weights' rounding of the fp32 layer, over 2,050 inputs
// (more than one of the kernel's chunks), with the ReLU and a bias.
TEST(Int8Linear, FollowsTheFp32LayerWithinItsRounding) {
    if (!HasVnni()) GTEST_SKIP() << "this CPU has no AVX512-VNNI";
    torch::manual_seed(4);
    const torch::Tensor w = torch::randn({300, 2050}) * 0.02;
    const torch::Tensor bias = torch::randn({300}) * 0.1;
    const torch::Tensor x = torch::randn({3, 2050});
    const net::Int8Linear layer(w, bias, /*relu=*/true);
    const torch::Tensor got = layer.Run(x);
    ASSERT_TRUE(got.defined());
    const torch::Tensor want = torch::relu(F::linear(x, w, bias));
    const double range = want.abs().max().item<double>();
    const double diff = test::MaxAbsDiff(got, want);
    EXPECT_LT(diff, 0.01 * range);
    EXPECT_GT(diff, 0.0) << "the weights were rounded";
    EXPECT_GT(net::MinRowCosine(got, want), 0.9999);
    EXPECT_EQ(got.min().item<float>(), 0.f) << "the ReLU";
    // The 16-bit inputs add next to nothing to the weights' rounding.
    const torch::Tensor exact = Reference(x, layer.DequantizedWeight(), bias, true);
    EXPECT_LT((got.to(torch::kDouble) - exact).abs().max().item<double>(), 2e-4 * range);
}

TEST(Int8Linear, ARowIsTheSameBitsAloneAndInABatch) {
    if (!HasVnni()) GTEST_SKIP() << "this CPU has no AVX512-VNNI";
    torch::manual_seed(5);
    const net::Int8Linear layer(torch::randn({129, 1030}), torch::randn({129}), false);
    torch::Tensor x = torch::randn({6, 1030});
    x[2].mul_(1000.f);  // another step
    x[4].zero_();       // the bias alone
    const torch::Tensor batch = layer.Run(x);
    ASSERT_TRUE(batch.defined());
    for (int64_t b = 0; b < 6; ++b) {
        const torch::Tensor alone = layer.Run(x.narrow(0, b, 1));
        ASSERT_TRUE(alone.defined());
        EXPECT_TRUE(torch::equal(alone[0], batch[b])) << b;
    }
}

TEST(Int8Linear, LeavesWhatItCannotRunToTheCaller) {
    if (!HasVnni()) GTEST_SKIP() << "this CPU has no AVX512-VNNI";
    const net::Int8Linear layer(torch::randn({8, 20}), torch::Tensor(), true);
    torch::Tensor x = torch::randn({2, 20});
    EXPECT_TRUE(layer.Run(x).defined());
    x[1][19] = std::numeric_limits<float>::quiet_NaN();
    EXPECT_FALSE(layer.Run(x).defined());
    x[1][19] = std::numeric_limits<float>::infinity();
    EXPECT_FALSE(layer.Run(x).defined());
    EXPECT_FALSE(layer.Run(torch::randn({2, 21})).defined());
    EXPECT_FALSE(layer.Run(torch::randn({20})).defined());
    EXPECT_FALSE(layer.Run(torch::randn({2, 20}).to(torch::kDouble)).defined());
    EXPECT_FALSE(layer.Run(torch::randn({2, 20}, torch::requires_grad())).defined());
    EXPECT_THROW(
        net::Int8Linear(torch::randn({2, net::Int8Linear::kMaxInputs + 1}), torch::Tensor(), false),
        c10::Error);
}

// SetPrecision int8 runs the MLP on Int8Linear, bf16 on oneDNN; both follow fp32.
TEST(Int8Linear, IsTheMlpOfInt8) {
    if (!net::CpuHasAvx512Bf16() || !HasVnni()) GTEST_SKIP() << "no AVX512-BF16 / VNNI";
    NetConfig c = test::TinyNetConfig();
    torch::manual_seed(8);
    net::CoralVlad model(c);
    model->eval();
    net::FoldBatchNorms(*model);
    c10::InferenceMode guard;
    const torch::Tensor v = torch::randn({3, c.netvlad_clusters * c.structural_fpn_channels});
    const torch::Tensor want = model->mlp->forward(v);
    const double range = want.abs().max().item<double>();
    for (const char* precision : {"int8", "bf16"}) {
        ASSERT_TRUE(net::SetPrecision(*model, precision, /*channels_last=*/true).ok());
        ASSERT_EQ(model->low_mlp.size(), 2u);
        for (const auto& layer : model->low_mlp)
            EXPECT_EQ(dynamic_cast<const net::Int8Linear*>(layer.get()) != nullptr,
                      std::string(precision) == "int8");
        const torch::Tensor got = model->Mlp(v);
        EXPECT_LT(test::MaxAbsDiff(got, want), 0.01 * range) << precision;
        EXPECT_GT(test::MaxAbsDiff(got, want), 0.0) << precision;
    }
}

}  // namespace
}  // namespace coral
