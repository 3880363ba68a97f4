// model_precision int8 (issue 15): the per-call range of a convolution's input (Int8Range),
// oneDNN's int8 convolutions against libtorch's fp32 conv2d on the network's shapes with their
// fused ReLU and residual sums, and a whole network at int8 against fp32.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <optional>
#include <vector>

#include "common/net/BenchInput.hpp"
#include "common/net/CoralVlad.hpp"
#include "common/net/NetConfig.hpp"
#include "common/net/Precision.hpp"
#include "common/net/onednn/Int8Range.hpp"
#include "common/net/onednn/OnednnConv.hpp"
#include "tests/unit/NetTestUtil.hpp"

namespace coral {
namespace {
namespace F = torch::nn::functional;

net::Int8Range RangeOf(const std::vector<float>& values) {
    const torch::Tensor t = torch::tensor(values).to(torch::kBFloat16).contiguous();
    return net::Bf16Int8Range(static_cast<const uint16_t*>(t.data_ptr()), values.size());
}

// The largest magnitude fits the levels at the step, and would not at half the step.
void ExpectFits(const std::vector<float>& values, bool is_signed) {
    const net::Int8Range r = RangeOf(values);
    ASSERT_TRUE(r.usable);
    EXPECT_EQ(r.is_signed, is_signed);
    double top = 0;
    for (float v : values) top = std::max(top, std::abs(static_cast<double>(c10::BFloat16(v))));
    const double levels = is_signed ? 127 : 255;
    EXPECT_LE(top, levels * std::ldexp(1.0, r.exponent)) << r.exponent;
    EXPECT_GT(top, levels * std::ldexp(1.0, r.exponent - 1)) << r.exponent;
}

TEST(Int8Range, PicksTheSmallestPowerOfTwoStepThatHoldsTheInput) {
    ExpectFits({0.f, 0.5f, 1.f, 0.25f}, false);
    ExpectFits({0.f, 3.7f, 100.f}, false);
    ExpectFits({1e-6f, 2e-6f}, false);
    ExpectFits({-1.f, 0.3f}, true);
    ExpectFits({0.2f, -250.f, 7.f}, true);
    ExpectFits({255.f}, false);  // exactly 255 levels of step 1
    EXPECT_EQ(RangeOf({255.f}).exponent, 0);
    EXPECT_EQ(RangeOf({127.f, -1.f}).exponent, 0);
}

TEST(Int8Range, ZerosInfinitiesNansAndExtremeSteps) {
    const net::Int8Range zeros = RangeOf({0.f, 0.f, -0.f});
    EXPECT_TRUE(zeros.usable);
    EXPECT_FALSE(zeros.is_signed);  // -0 is not below zero (oneDNN's ReLU writes it)
    EXPECT_FALSE(RangeOf({0.f, 0.f}).is_signed);
    EXPECT_EQ(zeros.exponent, 0);
    EXPECT_FALSE(RangeOf({1.f, std::numeric_limits<float>::infinity()}).usable);
    EXPECT_FALSE(RangeOf({-std::numeric_limits<float>::infinity()}).usable);
    EXPECT_FALSE(RangeOf({std::nanf(""), 1.f}).usable);
    EXPECT_TRUE(RangeOf({}).usable);
    // Steps whose inverse (or product with a weight step) would leave the normal floats.
    EXPECT_FALSE(RangeOf({1e-35f}).usable);
    EXPECT_FALSE(RangeOf({1e35f, -2.f}).usable);
    EXPECT_TRUE(RangeOf({1e-25f}).usable);
}

bool Int8Runs() { return net::CpuHasAvx512Bf16() && net::CpuHasAvx512Vnni(); }

torch::Tensor Nhwc(const torch::Tensor& t) {
    return t.contiguous(torch::MemoryFormat::ChannelsLast);
}

struct Shape {
    int64_t batch, in, out, size, kernel, stride;
};

class Int8ConvShapes : public ::testing::TestWithParam<Shape> {};

// Within 3% of the output's range of fp32 (an 8-bit input at a step below twice the ideal one,
// 8-bit weights per channel, bf16 output), for inputs that are all >= 0 (after a ReLU: u8) and
// signed ones (s8), plain, with the ReLU and with the residual sum.
TEST_P(Int8ConvShapes, FollowsFp32) {
    if (!Int8Runs()) GTEST_SKIP() << "this CPU has no AVX512-VNNI and AVX512-BF16";
    const Shape p = GetParam();
    torch::manual_seed(p.in * 31 + p.out + p.kernel);
    c10::InferenceMode guard;
    const torch::Tensor w = torch::randn({p.out, p.in, p.kernel, p.kernel}) * 0.2;
    const torch::Tensor b = torch::randn({p.out}) * 0.5;
    const int64_t pad = p.kernel / 2;
    for (const bool is_signed : {false, true}) {
        torch::Tensor x = torch::randn({p.batch, p.in, p.size, p.size}) * 3.0;
        if (!is_signed) x = torch::relu(x);
        x = Nhwc(x.to(torch::kBFloat16).to(torch::kFloat));  // the values bf16 can hold
        const torch::Tensor want = F::conv2d(
            x.contiguous(), w, F::Conv2dFuncOptions().bias(b).stride(p.stride).padding(pad));
        const double scale = want.abs().max().item<double>();
        net::OnednnConv conv(w, b, p.stride, pad, /*relu=*/true, /*int8=*/true);
        const torch::Tensor xb =
            x.to(torch::kBFloat16).contiguous(torch::MemoryFormat::ChannelsLast);
        const std::string kernel = conv.KernelFor(xb);
        if (kernel.empty()) GTEST_SKIP() << "oneDNN has no kernel for this shape here";
        EXPECT_NE(kernel.find("vnni"), std::string::npos) << kernel;
        const torch::Tensor got = conv.Run(xb);
        ASSERT_TRUE(got.defined());
        EXPECT_EQ(got.scalar_type(), torch::kBFloat16);
        EXPECT_TRUE(got.is_contiguous(torch::MemoryFormat::ChannelsLast));
        EXPECT_LT(test::MaxAbsDiff(got.to(torch::kFloat), torch::relu(want)), 0.03 * scale)
            << "signed " << is_signed;
        // The residual sum (acc in place), without and with the ReLU after it.
        const torch::Tensor skip = Nhwc(torch::randn(want.sizes()) * scale);
        for (const bool relu_after : {false, true}) {
            torch::Tensor acc =
                skip.to(torch::kBFloat16).contiguous(torch::MemoryFormat::ChannelsLast);
            const torch::Tensor sum = want + acc.to(torch::kFloat);
            const torch::Tensor out = conv.Run(xb, &acc, relu_after);
            ASSERT_TRUE(out.defined());
            EXPECT_EQ(out.data_ptr(), acc.data_ptr());
            EXPECT_LT(test::MaxAbsDiff(out.to(torch::kFloat), relu_after ? torch::relu(sum) : sum),
                      0.04 * scale)
                << "signed " << is_signed << " relu_after " << relu_after;
        }
        // fp32 inputs stay fp32.
        const torch::Tensor full = conv.Run(x);
        ASSERT_TRUE(full.defined());
        EXPECT_LT(test::MaxAbsDiff(full, torch::relu(want)), 1e-4);
    }
}

INSTANTIATE_TEST_SUITE_P(NetworkLayers, Int8ConvShapes,
                         ::testing::Values(Shape{1, 3, 16, 64, 7, 2},   // visual stem
                                           Shape{2, 1, 16, 40, 3, 1},   // structural input
                                           Shape{2, 16, 24, 40, 3, 2},  // a stage's first block
                                           Shape{2, 16, 24, 40, 1, 2},  // its 1x1 shortcut
                                           Shape{1, 96, 96, 4, 3, 1},   // the smallest maps
                                           Shape{1, 64, 64, 20, 3, 1}));

// An input with an infinity runs at bf16 (what bf16 gives), not at a step it has no range for.
TEST(Int8Conv, AnInfiniteInputRunsInBf16) {
    if (!Int8Runs()) GTEST_SKIP() << "this CPU has no AVX512-VNNI and AVX512-BF16";
    c10::InferenceMode guard;
    const torch::Tensor w = torch::randn({8, 8, 3, 3}), b = torch::randn({8});
    torch::Tensor x = torch::rand({1, 8, 12, 12});
    x[0][3][5][5] = std::numeric_limits<float>::infinity();
    x = x.to(torch::kBFloat16).contiguous(torch::MemoryFormat::ChannelsLast);
    const torch::Tensor bf16 = net::OnednnConv(w, b, 1, 1, false).Run(x);
    net::OnednnConv int8(w, b, 1, 1, false, /*int8=*/true);
    const torch::Tensor got = int8.Run(x);
    ASSERT_TRUE(got.defined() && bf16.defined());
    EXPECT_TRUE(torch::equal(got.isinf(), bf16.isinf()));
    EXPECT_TRUE(torch::equal(got.nan_to_num(0, 0, 0), bf16.nan_to_num(0, 0, 0)));
    EXPECT_EQ(int8.KernelFor(x).find("vnni"), std::string::npos);
}

// A residual block's first convolution and its shortcut read one quantized copy of their input:
// the same output bits as each quantizing it itself.
TEST(Int8Conv, AQuantizedInputServesEveryConvolutionOfIt) {
    if (!Int8Runs()) GTEST_SKIP() << "this CPU has no AVX512-VNNI and AVX512-BF16";
    c10::InferenceMode guard;
    torch::manual_seed(21);
    const torch::Tensor x = (torch::randn({2, 16, 20, 20}) * 3)
                                .to(torch::kBFloat16)
                                .contiguous(torch::MemoryFormat::ChannelsLast);
    const net::OnednnConv a(torch::randn({24, 16, 3, 3}), torch::randn({24}), 2, 1, true, true);
    const net::OnednnConv shortcut(torch::randn({24, 16, 1, 1}), torch::randn({24}), 2, 0, false,
                                   true);
    const std::optional<net::OnednnConv::Quantized> q = a.Quantize(x);
    ASSERT_TRUE(q.has_value());
    EXPECT_TRUE(q->range.is_signed);
    for (const net::OnednnConv* conv : {&a, &shortcut}) {
        const torch::Tensor own = conv->Run(x);
        const torch::Tensor shared = conv->Run(x, nullptr, false, &*q);
        ASSERT_TRUE(own.defined() && shared.defined());
        EXPECT_TRUE(torch::equal(own, shared));
    }
    // Nothing to share where the convolution would not run x in int8.
    EXPECT_FALSE(a.Quantize(x.to(torch::kFloat).contiguous(torch::MemoryFormat::ChannelsLast)));
    EXPECT_FALSE(
        net::OnednnConv(torch::randn({24, 16, 3, 3}), torch::randn({24}), 2, 1, true).Quantize(x));
}

// The lite network (rotation pooling on) at int8 against fp32, and which layers run in int8.
TEST(Int8Network, DescriptorsFollowFp32) {
    if (!Int8Runs()) GTEST_SKIP() << "this CPU has no AVX512-VNNI and AVX512-BF16";
    auto config = NetPreset("lite");
    ASSERT_TRUE(config.ok());
    config->structural_turns = 2;
    torch::manual_seed(6);
    net::CoralVlad model(*config);
    model->eval();
    net::FoldBatchNorms(*model);
    EXPECT_FALSE(net::SetPrecision(*model, "int8", /*channels_last=*/false).ok());
    EXPECT_FALSE(net::SetPrecision(*model, "int8", true, /*onednn=*/false).ok());
    ASSERT_TRUE(net::SetPrecision(*model, "int8", /*channels_last=*/true).ok());
    // The layers on the raw signals stay bf16: the visual stem and the structural stream's first
    // group; every other convolution runs in int8.
    EXPECT_FALSE(model->visual->stem->onednn->int8());
    for (const auto& m : model->structural->groups[0]->modules(/*include_self=*/false)) {
        if (auto* cb = dynamic_cast<net::ConvBnImpl*>(m.get())) {
            EXPECT_FALSE(cb->onednn->int8());
        }
    }
    int int8_convs = 0, convs = 0;
    for (const auto& m : model->modules())
        if (auto* cb = dynamic_cast<net::ConvBnImpl*>(m.get())) {
            ++convs;
            int8_convs += cb->onednn->int8() ? 1 : 0;
        }
    EXPECT_EQ(int8_convs, convs - 1 - config->structural_convs[0]);
    EXPECT_GE(net::PrecisionAgreement(*model), 0.99);
    ASSERT_TRUE(net::SetPrecision(*model, "fp32", /*channels_last=*/true).ok());
    EXPECT_EQ(net::PrecisionAgreement(*model), 1.0);
}

TEST(Int8Network, UnknownPrecisionIsNamed) {
    auto config = NetPreset("lite");
    ASSERT_TRUE(config.ok());
    net::CoralVlad model(*config);
    model->eval();
    net::FoldBatchNorms(*model);
    const Status s = net::SetPrecision(*model, "int4", true);
    EXPECT_FALSE(s.ok());
    EXPECT_NE(s.message().find("int4"), std::string::npos);
    EXPECT_NE(s.message().find("int8"), std::string::npos);
}

}  // namespace
}  // namespace coral
