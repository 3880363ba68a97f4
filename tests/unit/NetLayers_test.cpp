// The projection layer against hand-computed bilinear samples; NetVLAD against a direct
// computation on a tiny input.
#include <gtest/gtest.h>

#include <cmath>

#include "common/net/Layers.hpp"

namespace coral {
namespace {

TEST(NetProjection, EqualsHandComputedBilinearSample) {
    // One channel, 2 rows x 3 columns: v(r, c) = 10 r + c.
    torch::Tensor visual = torch::tensor({0.f, 1.f, 2.f, 10.f, 11.f, 12.f}).view({1, 1, 2, 3});
    // Four BEV cells (1 x 4 grid): centre, off-centre, masked, outside the image.
    torch::Tensor grid =
        torch::tensor({0.f, 0.f, -0.5f, 0.25f, 0.f, 0.f, -2.f, -2.f}).view({1, 1, 4, 2});
    torch::Tensor mask = torch::tensor({1.f, 1.f, 0.f, 1.f}).view({1, 1, 1, 4});
    torch::Tensor out = net::ProjectToBev(visual, grid, mask);
    ASSERT_EQ(out.sizes(), (std::vector<int64_t>{1, 1, 1, 4}));
    // (0, 0) -> pixel x = ((0 + 1) * 3 - 1) / 2 = 1, y = ((0 + 1) * 2 - 1) / 2 = 0.5:
    // halfway between v(0,1) = 1 and v(1,1) = 11.
    EXPECT_NEAR(out[0][0][0][0].item<float>(), 6.0f, 1e-5);
    // (-0.5, 0.25) -> x = 0.25, y = 0.75: 0.75*0.25*v00 + 0.25*0.25*v01 + 0.75*0.75*v10 +
    // 0.25*0.75*v11
    const float expected =
        0.75f * 0.25f * 0.f + 0.25f * 0.25f * 1.f + 0.75f * 0.75f * 10.f + 0.25f * 0.75f * 11.f;
    EXPECT_NEAR(out[0][0][0][1].item<float>(), expected, 1e-5);
    EXPECT_EQ(out[0][0][0][2].item<float>(), 0.f);  // masked although it samples a valid pixel
    EXPECT_EQ(out[0][0][0][3].item<float>(), 0.f);  // outside the image (zeros padding)
}

TEST(NetProjection, GradientsReachTheVisualFeatures) {
    torch::Tensor visual = torch::rand({1, 2, 4, 4}, torch::requires_grad());
    torch::Tensor grid = torch::zeros({1, 2, 2, 2});
    torch::Tensor mask = torch::ones({1, 1, 2, 2});
    net::ProjectToBev(visual, grid, mask).sum().backward();
    EXPECT_GT(visual.grad().abs().sum().item<float>(), 0.f);
}

TEST(NetMaskedPool, IgnoresMaskedCells) {
    torch::Tensor bev = torch::tensor({4.f, 0.f, 0.f, 0.f}).view({1, 1, 2, 2});
    torch::Tensor mask = torch::tensor({1.f, 0.f, 0.f, 0.f}).view({1, 1, 2, 2});
    EXPECT_NEAR(net::MaskedPool(bev, mask, 1, 1).item<float>(), 4.f,
                1e-5);  // a plain mean would give 1
}

TEST(NetMaskedPyramid, EqualsMaskedPoolAtEverySize) {
    torch::manual_seed(2);
    const torch::Tensor mask = (torch::rand({2, 1, 80, 80}) < 0.4).to(torch::kFloat);
    const torch::Tensor bev = torch::randn({2, 3, 80, 80}) * mask;
    net::MaskedPyramid pyramid(bev, mask);
    // The structural stream's sizes (each halving the one before), then sizes that do not halve.
    for (int64_t n : {80, 40, 20, 10, 5, 5, 30, 12, 6}) {
        const torch::Tensor want = net::MaskedPool(bev, mask, n, n);
        const torch::Tensor got = pyramid.At(n, n);
        ASSERT_EQ(got.sizes(), want.sizes()) << n;
        EXPECT_LT((got - want).abs().max().item<float>(), 1e-5) << n;
    }
}

TEST(NetVlad, MatchesDirectComputation) {
    const int D = 3, K = 2, N = 2;
    torch::manual_seed(11);
    net::NetVlad vlad(D, K);
    torch::Tensor x = torch::randn({1, D, 1, N});
    torch::Tensor out;
    {
        torch::NoGradGuard g;
        out = vlad->forward(x);
    }
    ASSERT_EQ(out.sizes(), (std::vector<int64_t>{1, K * D}));
    auto w = vlad->assign->weight.view({K, D});
    auto b = vlad->assign->bias;
    auto c = vlad->centroids;
    double V[K][D] = {};
    for (int n = 0; n < N; ++n) {
        double xn[D], norm = 0;
        for (int d = 0; d < D; ++d) {
            xn[d] = x[0][d][0][n].item<double>();
            norm += xn[d] * xn[d];
        }
        for (double& v : xn) v /= std::sqrt(norm);
        double logit[K], denom = 0;
        for (int k = 0; k < K; ++k) {
            logit[k] = b[k].item<double>();
            for (int d = 0; d < D; ++d) logit[k] += w[k][d].item<double>() * xn[d];
            denom += std::exp(logit[k]);
        }
        for (int k = 0; k < K; ++k) {
            const double a = std::exp(logit[k]) / denom;
            for (int d = 0; d < D; ++d) V[k][d] += a * (xn[d] - c[k][d].item<double>());
        }
    }
    double total = 0;
    for (auto& row : V) {
        double n = 0;
        for (double v : row) n += v * v;
        for (double& v : row) v /= std::sqrt(n);
        for (double v : row) total += v * v;
    }
    for (int k = 0; k < K; ++k)
        for (int d = 0; d < D; ++d)
            EXPECT_NEAR(out[0][k * D + d].item<double>(), V[k][d] / std::sqrt(total), 1e-5);
}

}  // namespace
}  // namespace coral
