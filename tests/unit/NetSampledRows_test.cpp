// The visual stream's last convolution at the rows the projection layer reads only (issue 15):
// TappedRows names every row GatherToBev reads, OnednnConv::RunRows computes a band's rows as
// Run does (zeros elsewhere), and a network's descriptors are those of the whole map.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "common/net/BenchInput.hpp"
#include "common/net/BevGather.hpp"
#include "common/net/CoralVlad.hpp"
#include "common/net/NetConfig.hpp"
#include "common/net/Precision.hpp"
#include "common/net/onednn/OnednnConv.hpp"
#include "tests/unit/NetTestUtil.hpp"

namespace coral {
namespace {

torch::Tensor Nhwc(const torch::Tensor& t) {
    return t.contiguous(torch::MemoryFormat::ChannelsLast);
}

// RunRows against Run, sample by sample: the band's rows (widened to kRowAlign) as Run's, the
// rest zero.
void ExpectBandsOfRun(const net::OnednnConv& conv, const torch::Tensor& x,
                      const std::vector<net::RowBand>& bands, double tolerance) {
    const torch::Tensor whole = conv.Run(x);
    const torch::Tensor got = conv.RunRows(x, bands);
    ASSERT_TRUE(whole.defined());
    ASSERT_TRUE(got.defined());
    ASSERT_EQ(got.sizes(), whole.sizes());
    EXPECT_TRUE(got.is_contiguous(torch::MemoryFormat::ChannelsLast));
    const int64_t height = x.size(2), align = net::OnednnConv::kRowAlign;
    for (size_t b = 0; b < bands.size(); ++b) {
        const int64_t r0 = std::min(height, bands[b].begin / align * align);
        const int64_t r1 = bands[b].end <= bands[b].begin
                               ? r0
                               : std::min(height, (bands[b].end + align - 1) / align * align);
        const torch::Tensor g = got[static_cast<int64_t>(b)], w = whole[static_cast<int64_t>(b)];
        if (r1 > r0) {
            EXPECT_LT(test::MaxAbsDiff(g.narrow(1, r0, r1 - r0), w.narrow(1, r0, r1 - r0)),
                      tolerance)
                << "sample " << b << " rows " << r0 << " - " << r1;
        }
        EXPECT_EQ(g.narrow(1, 0, r0).count_nonzero().item<int64_t>(), 0) << "sample " << b;
        EXPECT_EQ(g.narrow(1, r1, height - r1).count_nonzero().item<int64_t>(), 0)
            << "sample " << b;
    }
}

// Bands at the top edge, inside, at the bottom edge, empty (not at row 0) and whole, one per
// sample.
std::vector<net::RowBand> EdgeBands() { return {{0, 5}, {19, 29}, {50, 56}, {13, 13}, {0, 56}}; }

TEST(OnednnConvRows, BandsEqualTheWholeMapsRows) {
    torch::manual_seed(11);
    c10::InferenceMode guard;
    const torch::Tensor w = torch::randn({24, 16, 3, 3}) * 0.2;
    const torch::Tensor b = torch::randn({24});
    const torch::Tensor x = Nhwc(torch::randn({5, 16, 56, 40}));
    for (const bool relu : {false, true}) {
        const net::OnednnConv conv(w, b, 1, 1, relu);
        if (conv.KernelFor(x).empty()) GTEST_SKIP() << "oneDNN has no kernel for this shape";
        ExpectBandsOfRun(conv, x, EdgeBands(), 1e-4);
    }
    if (net::CpuHasAvx512Bf16()) {
        const net::OnednnConv conv(w, b, 1, 1, true);
        ExpectBandsOfRun(conv, x.to(torch::kBFloat16), EdgeBands(), 0.05);
    }
    if (net::CpuHasAvx512Bf16() && net::CpuHasAvx512Vnni()) {
        // int8: a band is quantized at its own input's step, which may be finer than the map's.
        const net::OnednnConv conv(w, b, 1, 1, true, /*int8=*/true);
        const torch::Tensor xb = x.to(torch::kBFloat16);
        const double scale = conv.Run(xb).abs().max().item<double>();
        ExpectBandsOfRun(conv, xb, EdgeBands(), 0.03 * scale);
    }
}

TEST(OnednnConvRows, Kernels5x5AndBandsOfOneSample) {
    torch::manual_seed(12);
    c10::InferenceMode guard;
    const torch::Tensor w = torch::randn({8, 8, 5, 5}) * 0.2;
    const torch::Tensor b = torch::randn({8});
    const net::OnednnConv conv(w, b, 1, 2, false);
    const torch::Tensor x = Nhwc(torch::randn({1, 8, 30, 17}));
    if (conv.KernelFor(x).empty()) GTEST_SKIP() << "oneDNN has no kernel for this shape";
    for (const net::RowBand band :
         {net::RowBand{0, 1}, net::RowBand{9, 10}, net::RowBand{23, 30}, net::RowBand{-4, 100}})
        ExpectBandsOfRun(conv, x, {band}, 1e-4);
}

TEST(OnednnConvRows, RefusesStridesAndBandsOfAnotherBatch) {
    c10::InferenceMode guard;
    const torch::Tensor w = torch::randn({8, 8, 3, 3});
    const torch::Tensor b = torch::zeros({8});
    const torch::Tensor x = Nhwc(torch::randn({2, 8, 16, 16}));
    EXPECT_FALSE(net::OnednnConv(w, b, 2, 1, false).RunRows(x, {{0, 4}, {0, 4}}).defined());
    EXPECT_FALSE(net::OnednnConv(w, b, 1, 1, false).RunRows(x, {{0, 4}}).defined());
    EXPECT_FALSE(
        net::OnednnConv(w, b, 1, 1, false).RunRows(x.contiguous(), {{0, 4}, {0, 4}}).defined());
}

// A grid whose cells look at rows of normalised y in [y0, y1] (a camera's band), every third
// cell masked; one sample per (y0, y1), the last one's cells all masked.
void BandGrid(const std::vector<std::pair<float, float>>& spans, int64_t rows, int64_t cols,
              torch::Tensor& grid, torch::Tensor& mask) {
    const int64_t batch = static_cast<int64_t>(spans.size()) + 1;
    grid = torch::rand({batch, rows, cols, 2}) * 2.0 - 1.0;
    mask = (torch::rand({batch, 1, rows, cols}) < 0.67).to(torch::kFloat);
    for (size_t b = 0; b < spans.size(); ++b) {
        const auto [y0, y1] = spans[b];
        grid[static_cast<int64_t>(b)].select(2, 1).uniform_(y0, y1);
    }
    mask[batch - 1].zero_();
}

TEST(TappedRows, CoverEveryRowTheGatherReads) {
    torch::manual_seed(13);
    c10::InferenceMode guard;
    const int64_t height = 28, width = 24;
    torch::Tensor grid, mask;
    BandGrid({{-0.3f, 0.4f}, {-1.2f, -0.9f}, {0.95f, 1.05f}, {-1.f, 1.f}}, 20, 20, grid, mask);
    // Not finite and far outside coordinates read nothing.
    grid[0][0][0][1] = std::numeric_limits<float>::quiet_NaN();
    grid[0][0][1][1] = 1e30f;
    const std::vector<net::RowBand> rows = net::TappedRows(grid, mask, height, width);
    ASSERT_EQ(rows.size(), 5u);
    // y in [-0.3, 0.4] reads pixel rows about 9.3 - 19.1 of 28.
    EXPECT_GE(rows[0].begin, 8);
    EXPECT_LE(rows[0].end, 21);
    EXPECT_LT(rows[0].begin, rows[0].end);
    EXPECT_EQ(rows[1].begin, 0);  // above the map: only its first row, and only partly
    EXPECT_LE(rows[1].end, 2);
    EXPECT_EQ(rows[2].end, height);
    EXPECT_EQ(rows[3].begin, 0);
    EXPECT_EQ(rows[3].end, height);
    EXPECT_EQ(rows[4].begin, rows[4].end);  // all masked
    // The gather of a map that is NaN outside the rows equals that of the whole map.
    const torch::Tensor visual = torch::randn({5, 6, height, width});
    const torch::Tensor want = net::GatherToBev(visual, grid, mask, true);
    torch::Tensor poisoned = visual.clone();
    for (int64_t b = 0; b < 5; ++b) {
        const net::RowBand r = rows[static_cast<size_t>(b)];
        poisoned[b].narrow(1, 0, r.begin).fill_(std::numeric_limits<float>::quiet_NaN());
        poisoned[b].narrow(1, r.end, height - r.end).fill_(std::numeric_limits<float>::quiet_NaN());
    }
    const torch::Tensor got = net::GatherToBev(poisoned, grid, mask, true);
    EXPECT_TRUE(torch::equal(got, want));
    EXPECT_THROW(net::TappedRows(grid, mask.narrow(0, 0, 2), height, width), c10::Error);
}

// The warm-up's camera inputs (TorchDescriptorModel): cells below row y_top only.
TEST(SampledRows, CameraBandInputsReadTheImageBelowTheirTop) {
    auto config = NetPreset("lite");
    ASSERT_TRUE(config.ok());
    const int64_t height = config->image_height / 2, width = config->image_width / 2;
    for (const float top : {0.5f, 0.f, -0.75f}) {
        const net::NetInput in = net::CameraBandInput(*config, 2, 3, top);
        EXPECT_GE(in.grid.select(3, 1).min().item<float>(), top);
        EXPECT_LE(in.grid.select(3, 1).max().item<float>(), 1.f);
        for (const net::RowBand& band : net::TappedRows(in.grid, in.mask, height, width)) {
            EXPECT_GE(band.begin, static_cast<int64_t>((top + 1.f) / 2.f * height) - 1) << top;
            EXPECT_EQ(band.end, height) << top;
        }
    }
}

// The lite network with a camera that sees a band of its image: the same descriptors with the
// last visual convolution at the sampled rows as with the whole map, at every precision.
TEST(SampledRows, DescriptorsEqualThoseOfTheWholeMap) {
    auto config = NetPreset("lite");
    ASSERT_TRUE(config.ok());
    torch::manual_seed(14);
    net::CoralVlad model(*config);
    model->eval();
    net::FoldBatchNorms(*model);
    c10::InferenceMode guard;
    net::NetInput in = net::RandomInput(*config, 3, 5);
    BandGrid({{0.1f, 0.7f}, {-0.5f, 0.2f}}, config->elevation_rows, config->elevation_cols, in.grid,
             in.mask);
    const int64_t visual_rows = config->image_height / 2;  // the FPN's output: stage 1's size
    const std::vector<net::RowBand> rows =
        net::TappedRows(in.grid, in.mask, visual_rows, config->image_width / 2);
    // The test's premise: sample 1 reads a band that leaves rows of whole blocks out.
    const int64_t align = net::OnednnConv::kRowAlign;
    const int64_t band_end = (rows[1].end + align - 1) / align * align;
    ASSERT_LT(band_end, visual_rows);
    std::vector<std::pair<std::string, double>> precisions = {{"fp32", 1e-5}};
    if (net::CpuHasAvx512Bf16()) precisions.push_back({"bf16", 2e-3});
    if (net::CpuHasAvx512Bf16() && net::CpuHasAvx512Vnni()) precisions.push_back({"int8", 0.02});
    for (const auto& [precision, tolerance] : precisions) {
        ASSERT_TRUE(net::SetPrecision(*model, precision, /*channels_last=*/true).ok());
        model->sampled_rows = false;
        const torch::Tensor whole = model->forward(in);
        model->sampled_rows = true;
        const torch::Tensor banded = model->forward(in);
        EXPECT_LT(test::MaxAbsDiff(banded, whole), tolerance) << precision;
        // The band really is computed alone: the visual stream's rows outside it are zero.
        const torch::Tensor v = model->visual->forward(model->ToStream(in.image),
                                                       [&](int64_t, int64_t) { return rows; });
        EXPECT_EQ(v[1].narrow(1, band_end, visual_rows - band_end).count_nonzero().item<int64_t>(),
                  0)
            << precision;
    }
}

}  // namespace
}  // namespace coral
