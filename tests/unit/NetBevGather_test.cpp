// GatherToBev (the inference projection) against ProjectToBev (libtorch's grid_sample times the
// mask) on random features, grids reaching past the image, masked cells and both layouts.
#include <gtest/gtest.h>

#include <limits>

#include "common/net/BevGather.hpp"
#include "common/net/Layers.hpp"
#include "tests/unit/NetTestUtil.hpp"

namespace coral {
namespace {

struct Case {
    torch::Tensor visual, grid, mask;
};

Case RandomCase(int64_t batch, int64_t channels, int64_t height, int64_t width, int64_t rows,
                int64_t cols, uint64_t seed) {
    torch::manual_seed(seed);
    Case c;
    c.visual = torch::randn({batch, channels, height, width});
    // Past [-1, 1] on every side, so that taps fall outside the image (zeros padding).
    c.grid = torch::rand({batch, rows, cols, 2}) * 2.6 - 1.3;
    c.mask = (torch::rand({batch, 1, rows, cols}) < 0.7).to(torch::kFloat);
    return c;
}

TEST(NetBevGather, EqualsGridSampleTimesTheMask) {
    for (const bool channels_last : {false, true}) {
        const Case c = RandomCase(3, 32, 17, 23, 40, 30, 7);
        const torch::Tensor want = net::ProjectToBev(c.visual, c.grid, c.mask);
        const torch::Tensor got = net::GatherToBev(c.visual, c.grid, c.mask, channels_last);
        ASSERT_EQ(got.sizes(), want.sizes());
        EXPECT_EQ(got.is_contiguous(torch::MemoryFormat::ChannelsLast), channels_last);
        EXPECT_EQ(got.scalar_type(), torch::kFloat);
        EXPECT_LT(test::MaxAbsDiff(got, want), 1e-5) << "channels_last " << channels_last;
        // Some cells sample the image and some do not: the comparison above is not all zeros.
        EXPECT_GT(want.abs().sum().item<double>(), 0.0);
        EXPECT_GT((want == 0).sum().item<int64_t>(), 0);
    }
}

TEST(NetBevGather, TakesNhwcAndBf16Features) {
    const Case c = RandomCase(2, 8, 9, 12, 16, 16, 3);
    const torch::Tensor want = net::ProjectToBev(c.visual, c.grid, c.mask);
    const torch::Tensor nhwc = c.visual.contiguous(torch::MemoryFormat::ChannelsLast);
    EXPECT_LT(test::MaxAbsDiff(net::GatherToBev(nhwc, c.grid, c.mask, true), want), 1e-5);
    const torch::Tensor bf16 = c.visual.to(torch::kBFloat16);
    const torch::Tensor want_bf16 = net::ProjectToBev(bf16, c.grid, c.mask);  // fp32 of bf16
    EXPECT_LT(test::MaxAbsDiff(net::GatherToBev(bf16, c.grid, c.mask, true), want_bf16), 1e-5);
    // Read as bf16, converted value by value: the bits of gathering the fp32 copy.
    for (const auto format : {torch::MemoryFormat::Contiguous, torch::MemoryFormat::ChannelsLast})
        EXPECT_TRUE(torch::equal(net::GatherToBev(bf16.contiguous(format), c.grid, c.mask, true),
                                 net::GatherToBev(bf16.to(torch::kFloat), c.grid, c.mask, true)));
}

TEST(NetBevGather, FractionalMaskScalesTheSample) {
    const Case c = RandomCase(1, 4, 6, 6, 5, 5, 11);
    const torch::Tensor mask = torch::rand({1, 1, 5, 5});
    EXPECT_LT(test::MaxAbsDiff(net::GatherToBev(c.visual, c.grid, mask, false),
                               net::ProjectToBev(c.visual, c.grid, mask)),
              1e-5);
}

TEST(NetBevGather, NonFiniteAndHugeCoordinatesGiveZero) {
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const float inf = std::numeric_limits<float>::infinity();
    torch::Tensor visual = torch::ones({1, 3, 4, 4});
    torch::Tensor grid =
        torch::tensor({nan, 0.f, 0.f, inf, -inf, 0.f, 1e30f, -1e30f, 0.f, 0.f}).view({1, 1, 5, 2});
    torch::Tensor mask = torch::ones({1, 1, 1, 5});
    const torch::Tensor out = net::GatherToBev(visual, grid, mask, true);
    for (int k = 0; k < 4; ++k)
        EXPECT_EQ(out.select(3, k).abs().sum().item<float>(), 0.f) << "cell " << k;
    EXPECT_NEAR(out.select(3, 4).sum().item<float>(), 3.f, 1e-6);  // the centre: all ones
}

TEST(NetBevGather, RefusesMismatchedShapes) {
    const Case c = RandomCase(2, 4, 6, 6, 5, 5, 1);
    EXPECT_THROW(net::GatherToBev(c.visual, c.grid.narrow(0, 0, 1), c.mask, true), c10::Error);
    EXPECT_THROW(net::GatherToBev(c.visual, c.grid, c.mask.narrow(2, 0, 4), true), c10::Error);
    EXPECT_THROW(net::GatherToBev(c.visual.flatten(2), c.grid, c.mask, true), c10::Error);
}

}  // namespace
}  // namespace coral
