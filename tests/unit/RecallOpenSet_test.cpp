// Open-set precision-recall, max F1, distance at 99% precision, calibration, recall plot.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <random>

#include "common/eval/OpenSet.hpp"
#include "common/eval/RecallPlot.hpp"

using namespace coral;

namespace {

// Distances 0.1 .. 0.5; correct, correct, wrong, correct, wrong (the last has no true place).
// Curve: t=0.1 P 1 R .25; 0.2 P 1 R .5; 0.3 P 2/3 R .5; 0.4 P 3/4 R .75; 0.5 P 3/5 R .75.
TEST(OpenSet, HandComputedCurve) {
    const std::vector<OpenSetSample> s = {{0.3f, false, true},
                                          {0.1f, true, true},
                                          {0.5f, false, false},
                                          {0.2f, true, true},
                                          {0.4f, true, true}};
    const OpenSetResult r = ComputeOpenSet(s);
    EXPECT_EQ(r.num_queries, 5);
    EXPECT_EQ(r.num_with_positive, 4);
    ASSERT_EQ(r.curve.size(), 5u);
    EXPECT_NEAR(r.curve[2].precision, 2.0 / 3, 1e-12);
    EXPECT_NEAR(r.curve[2].recall, 0.5, 1e-12);
    EXPECT_NEAR(r.curve[4].precision, 0.6, 1e-12);
    EXPECT_NEAR(r.max_f1, 0.75, 1e-12);
    EXPECT_NEAR(r.max_f1_threshold, 0.4, 1e-6);
    EXPECT_TRUE(r.reaches_target);
    EXPECT_NEAR(r.distance_at_target, 0.2, 1e-6);
    EXPECT_NEAR(r.recall_at_target, 0.5, 1e-12);
}

TEST(OpenSet, TiesShareOnePoint) {
    const std::vector<OpenSetSample> s = {
        {0.2f, true, true}, {0.2f, false, true}, {0.3f, true, true}};
    const OpenSetResult r = ComputeOpenSet(s);
    ASSERT_EQ(r.curve.size(), 2u);
    EXPECT_DOUBLE_EQ(r.curve[0].precision, 0.5);
    EXPECT_FALSE(r.reaches_target);
}

// 20,000 top-1 matches at distances uniform in 0..1, each right with probability p_correct(d).
template <typename P>
std::vector<OpenSetSample> DrawMatches(uint32_t seed, P p_correct) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(0.f, 1.f);
    std::vector<OpenSetSample> s;
    for (int i = 0; i < 20000; ++i) {
        const float d = u(rng);
        s.push_back({d, u(rng) < p_correct(d), true});
    }
    return s;
}

// P(correct | d) = sigmoid(10 (0.5 - d)): the fit recovers slope 10 and centre 0.5.
TEST(OpenSet, CalibrationFitsSlopeAndCentreByMaximumLikelihood) {
    const std::vector<OpenSetSample> s =
        DrawMatches(3, [](double d) { return 1.0 / (1.0 + std::exp(-(5.0 - 10.0 * d))); });
    const Calibration c = Calibrate(s);
    ASSERT_TRUE(c.valid);
    const OpenSetResult r = ComputeOpenSet(s);
    EXPECT_EQ(c.reached_target, r.reaches_target);
    EXPECT_DOUBLE_EQ(c.accept_distance,
                     r.reaches_target ? r.distance_at_target : r.max_f1_threshold);
    EXPECT_GE(c.precision_at_accept, r.reaches_target ? 0.99 : 0.0);
    // The generating logistic, and a maximum: nudging either parameter lowers the likelihood.
    EXPECT_NEAR(c.confidence_scale, 10.0, 0.6);
    EXPECT_NEAR(c.confidence_centre, 0.5, 0.02);
    const double best = CalibrationLogLikelihood(s, c.confidence_centre, c.confidence_scale);
    EXPECT_GT(best, CalibrationLogLikelihood(s, c.confidence_centre, c.confidence_scale * 1.05));
    EXPECT_GT(best, CalibrationLogLikelihood(s, c.confidence_centre, c.confidence_scale * 0.95));
    EXPECT_GT(best, CalibrationLogLikelihood(s, c.confidence_centre + 0.01, c.confidence_scale));
    EXPECT_GT(best, CalibrationLogLikelihood(s, c.confidence_centre - 0.01, c.confidence_scale));
    EXPECT_DOUBLE_EQ(MatchConfidence(c.confidence_centre, c.confidence_centre, c.confidence_scale),
                     0.5);
    // Only the nearest matches reach 99% precision here (P(correct | 0) = 0.993), and their
    // confidence says so: about 0.99 at the accept distance, not 0.5.
    EXPECT_LT(c.accept_distance, 0.2);
    EXPECT_GT(MatchConfidence(c.accept_distance, c.confidence_centre, c.confidence_scale), 0.95);
    EXPECT_LT(MatchConfidence(0.9, c.confidence_centre, c.confidence_scale), 0.05);
}

// Matches that stay mostly right far beyond the 99%-precision distance (the any-heading model's
// case): a logistic centred on the accept distance degenerated to a flat 0.5; the fitted centre
// lies where half the matches are right.
TEST(OpenSet, CentreIsFittedFarFromTheAcceptDistance) {
    const std::vector<OpenSetSample> s = DrawMatches(
        4, [](double d) { return d < 0.1 ? 1.0 : 0.95 / (1.0 + std::exp(-(8.0 - 10.0 * d))); });
    const Calibration c = Calibrate(s);
    ASSERT_TRUE(c.valid);
    EXPECT_LT(c.accept_distance, 0.3);
    EXPECT_GT(c.confidence_centre, 0.7);
    EXPECT_GT(c.confidence_scale, 3.0);
    EXPECT_GT(MatchConfidence(0.2, c.confidence_centre, c.confidence_scale), 0.8);
    EXPECT_LT(MatchConfidence(1.0, c.confidence_centre, c.confidence_scale), 0.5);
}

// Distance that says nothing (right and wrong alike at every distance): flat, slope at its floor.
TEST(OpenSet, UninformativeDistanceGivesTheFloorSlope) {
    std::vector<OpenSetSample> s;
    for (int i = 0; i < 200; ++i) s.push_back({0.2f + 0.003f * i, i % 2 == 0, true});
    for (int i = 0; i < 200; ++i) s.push_back({0.2f + 0.003f * i, i % 2 == 1, true});
    const Calibration c = Calibrate(s);
    EXPECT_NEAR(MatchConfidence(0.25, c.confidence_centre, c.confidence_scale), 0.5, 0.05);
    EXPECT_NEAR(MatchConfidence(0.75, c.confidence_centre, c.confidence_scale), 0.5, 0.05);
}

TEST(OpenSet, SeparableDataGivesAThresholdBetweenClasses) {
    std::vector<OpenSetSample> s;
    for (int i = 0; i < 100; ++i) s.push_back({0.2f + 0.003f * i, true, true});    // 0.2 .. 0.5
    for (int i = 0; i < 100; ++i) s.push_back({0.6f + 0.005f * i, false, false});  // 0.6 .. 1.1
    const Calibration c = Calibrate(s);
    ASSERT_TRUE(c.valid);
    // At 0.6 the first wrong match is accepted: 100 / 101 is still >= 99% precision.
    EXPECT_NEAR(c.accept_distance, 0.6, 1e-6);
    EXPECT_GT(MatchConfidence(0.3, c.confidence_centre, c.confidence_scale), 0.9);
    EXPECT_LT(MatchConfidence(0.8, c.confidence_centre, c.confidence_scale), 0.1);
    EXPECT_GT(c.confidence_centre, 0.5);  // between the classes
    EXPECT_LT(c.confidence_centre, 0.6);
    EXPECT_EQ(ComputeOpenSet(s).max_f1, 1.0);
}

TEST(RecallPlot, WritesAPng) {
    const auto dir =
        std::filesystem::temp_directory_path() / ("coral_plot_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    const std::string png = (dir / "recall.png").string();
    std::vector<double> a, b;
    for (int n = 1; n <= 25; ++n) {
        a.push_back(1.0 - 0.3 / n);
        b.push_back(0.5 + 0.02 * n);
    }
    ASSERT_TRUE(
        PlotRecallCurves({{"coral", a, false}, {"scancontext", b, true}}, PlotConfig{}, png).ok());
    const cv::Mat img = cv::imread(png);
    EXPECT_EQ(img.cols, 900);
    EXPECT_EQ(img.rows, 600);
    EXPECT_FALSE(PlotRecallCurves({}, PlotConfig{}, png).ok());
    EXPECT_FALSE(
        PlotRecallCurves({{"x", a, false}}, PlotConfig{}, (dir / "no/such/dir.png").string()).ok());
    std::filesystem::remove_all(dir);
}

}  // namespace
