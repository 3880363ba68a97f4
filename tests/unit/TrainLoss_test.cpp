// Lazy quadruplet loss (Eq. 5) against hand-computed values.
#include <gtest/gtest.h>

#include "tools/train/QuadrupletLoss.hpp"

namespace coral::train {
namespace {

// Rows: 0 anchor, 1-2 positives, 3-4 negatives, 5 neg*. 1-D "descriptors" keep the arithmetic
// readable: squared distances are squared differences.
torch::Tensor Descriptors() {
    return torch::tensor({0.f, 0.3f, 0.5f, 0.6f, 1.0f, 0.9f}).view({6, 1});
}

TEST(TrainLoss, MatchesHandComputedValues) {
    Tuple t{0, {1, 2}, {3, 4}, 5};
    LossConfig c;  // alpha 0.5, beta 0.2, second term over negatives
    c.distance = "squared";
    // d(a,p+) = max(0.09, 0.25) = 0.25; d(a,n) = 0.36, 1.0 -> max(0.5 + 0.25 - 0.36, ...) = 0.39
    // d(n*,n) = (0.9-0.6)^2 = 0.09, (0.9-1.0)^2 = 0.01 -> max(0.2 + 0.25 - 0.01) = 0.44
    EXPECT_NEAR(LazyQuadrupletLoss(Descriptors(), {t}, c).item<float>(), 0.39f + 0.44f, 1e-6);
    c.second_term = "anchor";
    // [0.2 + 0.25 - d(a,n*) = 0.81]+ = 0
    EXPECT_NEAR(LazyQuadrupletLoss(Descriptors(), {t}, c).item<float>(), 0.39f, 1e-6);
    Tuple no_other{0, {1}, {4}, -1};
    c.second_term = "negatives";
    // d(a,p+) = 0.09; [0.5 + 0.09 - 1.0]+ = 0
    EXPECT_NEAR(LazyQuadrupletLoss(Descriptors(), {no_other}, c).item<float>(), 0.f, 1e-6);
    // Mean over tuples.
    EXPECT_NEAR(LazyQuadrupletLoss(Descriptors(), {t, no_other}, c).item<float>(), 0.83f / 2, 1e-6);
}

TEST(TrainLoss, GradientMovesOnlyTheHardestPairs) {
    torch::Tensor d = Descriptors().clone().requires_grad_(true);
    Tuple t{0, {1, 2}, {3, 4}, -1};
    LossConfig c;
    c.distance = "squared";
    LazyQuadrupletLoss(d, {t}, c).backward();
    const torch::Tensor g = d.grad().view({6});
    EXPECT_EQ(g[1].item<float>(), 0.f);  // the nearer positive does not contribute
    EXPECT_NE(g[2].item<float>(), 0.f);  // farthest positive
    EXPECT_NE(g[3].item<float>(), 0.f);  // hardest negative
    EXPECT_EQ(g[4].item<float>(), 0.f);
}

TEST(TrainLoss, EuclideanDistanceMatchesHandComputedValues) {
    Tuple t{0, {1, 2}, {3, 4}, 5};
    LossConfig c;
    c.distance = "euclidean";
    // d(a,p+) = 0.5; d(a,n) = 0.6, 1.0 -> [0.5 + 0.5 - 0.6]+ = 0.4
    // d(n*,n) = 0.3, 0.1 -> [0.2 + 0.5 - 0.1]+ = 0.6
    EXPECT_NEAR(LazyQuadrupletLoss(Descriptors(), {t}, c).item<float>(), 1.0f, 1e-6);
}

TEST(TrainLoss, EuclideanGradientSurvivesNearCollapse) {
    // Descriptors nearly alike (the state training starts from or falls into): the squared
    // distance's gradient 2(a - b) is about as small as the differences, so training stalls at
    // loss alpha + beta; the plain distance still gives gradients of unit size.
    torch::Tensor base = 1e-3f * Descriptors();
    auto grad_norm = [&](const std::string& distance) {
        torch::Tensor d = base.clone().requires_grad_(true);
        LossConfig c;
        c.distance = distance;
        LazyQuadrupletLoss(d, {Tuple{0, {1, 2}, {3, 4}, 5}}, c).backward();
        return d.grad().norm().item<float>();
    };
    EXPECT_LT(grad_norm("squared"), 1e-2f);
    EXPECT_GT(grad_norm("euclidean"), 1.0f);
}

}  // namespace
}  // namespace coral::train
