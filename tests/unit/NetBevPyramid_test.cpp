// The fused groups' camera features in one pass (common/net/BevPyramid.hpp, issue 15): the same
// values, bit for bit, as the projection, turns, stacking and masked pooling done as tensor
// operations, at every level, for every turn count and both stream types, and the same
// descriptors from the whole network either way.
#include <gtest/gtest.h>

#include <ATen/Parallel.h>

#include "common/net/BenchInput.hpp"
#include "common/net/BevGather.hpp"
#include "common/net/BevPyramid.hpp"
#include "common/net/CoralVlad.hpp"
#include "common/net/Precision.hpp"
#include "tests/unit/NetTestUtil.hpp"

namespace coral {
namespace {

struct Inputs {
    torch::Tensor visual, grid, mask;
};

// Samples on a 32 x 32 grid: some cells outside the image, some not finite, a third masked.
// Two samples of five channels by default; one sample of many channels is split across
// libtorch's threads (the server's batch 1).
Inputs RandomInputs(uint64_t seed, int64_t batch = 2, int64_t channels = 5) {
    torch::manual_seed(seed);
    Inputs in;
    in.visual =
        torch::randn({batch, channels, 12, 10}).contiguous(torch::MemoryFormat::ChannelsLast);
    in.grid = torch::rand({batch, 32, 32, 2}) * 2.4 - 1.2;
    in.grid[0][3][4][0] = std::numeric_limits<float>::quiet_NaN();
    in.grid[batch - 1][7][1][1] = std::numeric_limits<float>::infinity();
    in.mask = (torch::rand({batch, 1, 32, 32}) < 0.67).to(torch::kFloat);
    return in;
}

// CoralVladImpl's generic path: gather, turned copies stacked, MaskedPyramid, stream type.
torch::Tensor Generic(const Inputs& in, int turns, int64_t size, torch::ScalarType dtype) {
    const torch::Tensor bev = net::GatherToBev(in.visual, in.grid, in.mask, true);
    std::vector<torch::Tensor> b, m;
    for (int t = 0; t < turns; ++t) {
        const int64_t k = t * 4 / turns;
        b.push_back(k == 0 ? bev : torch::rot90(bev, k, {2, 3}));
        m.push_back(k == 0 ? in.mask : torch::rot90(in.mask, k, {2, 3}));
    }
    net::MaskedPyramid pyramid(torch::cat(b, 0), torch::cat(m, 0));
    torch::Tensor level;
    for (int64_t n = 16; n >= size; n /= 2) level = pyramid.At(n, n);  // as the groups ask
    return level.to(dtype).contiguous(torch::MemoryFormat::ChannelsLast);
}

void ExpectSameBitsAsTheTensorOperations(const Inputs& in, int turns, torch::ScalarType dtype) {
    torch::NoGradGuard guard;
    const net::BevPyramid pyramid(in.visual, in.grid, in.mask, turns, 4, dtype);
    for (int64_t n : {16, 8, 4, 2}) {
        const torch::Tensor want = Generic(in, turns, n, dtype);
        const torch::Tensor got = pyramid.At(n, n);
        ASSERT_TRUE(got.defined()) << n;
        ASSERT_EQ(got.sizes(), want.sizes()) << n;
        EXPECT_EQ(got.scalar_type(), dtype);
        EXPECT_TRUE(got.is_contiguous(torch::MemoryFormat::ChannelsLast)) << n;
        EXPECT_TRUE(torch::equal(got, want))
            << "size " << n << ": largest difference " << test::MaxAbsDiff(got, want);
    }
    EXPECT_FALSE(pyramid.At(32, 32).defined());  // the full grid is not a level
    EXPECT_FALSE(pyramid.At(1, 1).defined());    // below the depth asked for
}

class BevPyramidTest : public ::testing::TestWithParam<std::tuple<int, torch::ScalarType>> {};

TEST_P(BevPyramidTest, SameBitsAsTheTensorOperationsAtEveryLevel) {
    const auto [turns, dtype] = GetParam();
    ExpectSameBitsAsTheTensorOperations(RandomInputs(3), turns, dtype);
    // One sample on two threads: its gather and levels split between them.
    const int threads = at::get_num_threads();
    at::set_num_threads(2);
    ExpectSameBitsAsTheTensorOperations(RandomInputs(5, 1, 128), turns, dtype);
    at::set_num_threads(threads);
}

INSTANTIATE_TEST_SUITE_P(TurnsAndTypes, BevPyramidTest,
                         ::testing::Combine(::testing::Values(1, 2, 4),
                                            ::testing::Values(torch::kFloat, torch::kBFloat16)),
                         [](const auto& info) {
                             return "turns" + std::to_string(std::get<0>(info.param)) +
                                    (std::get<1>(info.param) == torch::kFloat ? "_fp32" : "_bf16");
                         });

TEST(BevPyramid, ServesExactHalvingsOnly) {
    EXPECT_TRUE(net::BevPyramid::Serves(80, 80, 4, 2));  // the lite preset
    EXPECT_TRUE(net::BevPyramid::Serves(48, 32, 4, 2));
    EXPECT_TRUE(net::BevPyramid::Serves(40, 40, 3, 4));
    EXPECT_FALSE(net::BevPyramid::Serves(40, 40, 4, 1));  // 40 / 16 is not whole
    EXPECT_FALSE(net::BevPyramid::Serves(48, 32, 4, 4));  // quarter turns need a square
    EXPECT_FALSE(net::BevPyramid::Serves(80, 80, 4, 3));
    EXPECT_FALSE(net::BevPyramid::Serves(80, 80, 0, 1));  // nothing fused
}

TEST(BevPyramid, RefusesMismatchedShapes) {
    const Inputs in = RandomInputs(4);
    torch::NoGradGuard guard;
    EXPECT_THROW(net::BevPyramid(in.visual, in.grid, in.mask.narrow(0, 0, 1), 2, 4, torch::kFloat),
                 c10::Error);
    EXPECT_THROW(net::BevPyramid(in.visual, in.grid, in.mask, 2, 6, torch::kFloat), c10::Error);
    EXPECT_THROW(net::BevPyramid(in.visual, in.grid, in.mask, 2, 4, torch::kHalf), c10::Error);
}

// The whole network as the server runs it (folded, NHWC, oneDNN): the same descriptors with the
// pyramid as without.
void ExpectSameDescriptors(FusionVariant variant, int turns, const std::string& precision) {
    NetConfig c = test::TinyNetConfig(variant);
    c.structural_turns = turns;
    ASSERT_TRUE(Validate(c).ok());
    torch::manual_seed(21);
    net::CoralVlad model(c);
    model->eval();
    net::FoldBatchNorms(*model);
    ASSERT_TRUE(net::SetPrecision(*model, precision, /*channels_last=*/true).ok());
    c10::InferenceMode guard;
    const net::NetInput in = net::RandomInput(c, 3, 7);
    model->bev_pyramid = false;
    const torch::Tensor want = model->forward(in);
    model->bev_pyramid = true;
    const torch::Tensor got = model->forward(in);
    EXPECT_TRUE(torch::equal(got, want))
        << ToString(variant) << " turns " << turns << " " << precision << ": largest difference "
        << test::MaxAbsDiff(got, want);
}

TEST(BevPyramid, SameDescriptorsFromTheWholeNetwork) {
    for (FusionVariant v : {FusionVariant::kConFour, FusionVariant::kSumFour,
                            FusionVariant::kConFirst, FusionVariant::kSumFirst})
        for (int turns : {1, 2, 4}) ExpectSameDescriptors(v, turns, "fp32");
}

TEST(BevPyramid, SameDescriptorsInBf16) {
    if (!net::CpuHasAvx512Bf16())
        GTEST_SKIP() << "this CPU has no AVX512-BF16: no bf16 streams to run";
    for (int turns : {1, 2}) ExpectSameDescriptors(FusionVariant::kConFour, turns, "bf16");
}

}  // namespace
}  // namespace coral
