// The verification threshold a calibration picks (common/eval/PoseEval.hpp), the decision's use
// of it (common/registration/Verification.hpp) and the pose-error histogram of `coral eval --plot`.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "common/eval/ErrorHistogram.hpp"
#include "common/eval/PoseEval.hpp"

namespace coral {
namespace {

// A registered top-1 that passes every gate, with the given score (peak and overlap 1, inlier
// share s).
PoseOutcome Outcome(double score, bool true_place, bool has_true_place = true) {
    PoseOutcome o;
    o.has_true_place = has_true_place;
    o.true_place = true_place;
    o.registered = true;
    o.registration.ok = true;
    o.registration.refine.ok = true;
    o.registration.coarse.response = 1.0;
    o.registration.refine.overlap = 1.0;
    o.registration.refine.inlier_share = score;
    o.registration.refine.translation_conditioning = 0.5;
    return o;
}

TEST(VerificationCalibration, PicksTheLowestScoreThatKeepsThePrecision) {
    std::vector<PoseOutcome> outcomes;
    for (int i = 0; i < 40; ++i) outcomes.push_back(Outcome(0.90 + 0.002 * i, true));
    outcomes.push_back(Outcome(0.85, false, false));  // a street not in the map
    for (int i = 0; i < 10; ++i) outcomes.push_back(Outcome(0.80 + 0.001 * i, true));
    for (int i = 0; i < 5; ++i) outcomes.push_back(Outcome(0.72 + 0.01 * i, false));
    VerificationConfig base;
    base.min_inlier_share = 0.5;
    // 97%: everything down to 0.80 (50 right of 51; at 0.76 50 of 52 is too few); 99%: only the
    // 40 above the false match at 0.85.
    const VerificationCalibration loose = CalibrateVerification(outcomes, base, 0.97);
    EXPECT_TRUE(loose.reached_target);
    EXPECT_DOUBLE_EQ(loose.min_score, 0.80);
    EXPECT_EQ(loose.verified, 51);
    const VerificationCalibration strict = CalibrateVerification(outcomes, base, 0.99);
    EXPECT_TRUE(strict.reached_target);
    EXPECT_DOUBLE_EQ(strict.min_score, 0.90);
    EXPECT_EQ(strict.verified, 40);
    EXPECT_DOUBLE_EQ(strict.precision, 1.0);
    EXPECT_NEAR(strict.recall, 40.0 / 55.0, 1e-12);  // 55 queries have a true place

    // The threshold decides: just below it a registration is not verified.
    VerificationConfig calibrated = base;
    calibrated.min_score = strict.min_score;
    EXPECT_TRUE(Verified(Outcome(0.90, true).registration, calibrated));
    EXPECT_FALSE(Verified(Outcome(0.8999, true).registration, calibrated));
    calibrated.min_score = 1.5;
    EXPECT_FALSE(calibrated.Validate().ok());
}

TEST(VerificationCalibration, FallsBackToMaxF1WhenTheTargetIsNeverReached) {
    std::vector<PoseOutcome> outcomes = {Outcome(0.95, false), Outcome(0.9, true),
                                         Outcome(0.8, true), Outcome(0.7, false)};
    const VerificationCalibration c = CalibrateVerification(outcomes, {}, 0.99);
    EXPECT_FALSE(c.reached_target);
    EXPECT_DOUBLE_EQ(c.min_score, 0.8);  // precision 2/3, recall 2/4: the best F1
    // Nothing registered: no threshold, nothing verified.
    const VerificationCalibration none = CalibrateVerification({}, {}, 0.99);
    EXPECT_FALSE(none.reached_target);
    EXPECT_EQ(none.verified, 0);
}

// The stop rule the server and coral eval share: 0 registers every candidate.
TEST(VerificationStop, StopsOnceEnoughAreVerifiedAndZeroNeverStops) {
    EXPECT_FALSE(EnoughVerified(0, 1));
    EXPECT_TRUE(EnoughVerified(1, 1));
    EXPECT_FALSE(EnoughVerified(1, 2));
    EXPECT_TRUE(EnoughVerified(3, 2));
    EXPECT_FALSE(EnoughVerified(0, 0));
    EXPECT_FALSE(EnoughVerified(5, 0));
}

TEST(PoseSummary, SplitsTheTranslationErrorAlongGravity) {
    std::vector<PoseOutcome> outcomes(3, Outcome(0.9, true));
    const double h[3] = {0.1, 0.2, 0.4}, v[3] = {0.3, 0.0, 0.1};
    for (int i = 0; i < 3; ++i) {
        outcomes[i].horizontal_error_m = h[i];
        outcomes[i].vertical_error_m = v[i];
        outcomes[i].translation_error_m = std::hypot(h[i], v[i]);
    }
    outcomes.push_back(Outcome(0.9, false));  // a wrong top-1 does not count
    outcomes.back().horizontal_error_m = 30.0;
    const PoseSummary s = SummarisePoses(outcomes);
    EXPECT_EQ(s.true_top1, 3);
    EXPECT_DOUBLE_EQ(s.horizontal_median_m, 0.2);
    EXPECT_DOUBLE_EQ(s.vertical_median_m, 0.1);
    EXPECT_NEAR(s.translation_median_m, std::hypot(0.1, 0.3), 1e-12);
}

TEST(ErrorHistogram, DrawsBothPanelsToThePoseFile) {
    EXPECT_EQ(PosePlotPath("out/eval.png"), "out/eval-pose.png");
    EXPECT_EQ(PosePlotPath("eval"), "eval-pose.png");
    const std::string png =
        (std::filesystem::temp_directory_path() / "coral_error_histogram_test.png").string();
    std::vector<ErrorSeries> series(2);
    series[0].label = "same way (3)";
    series[0].translation = {0.1, 0.2, 3.0};  // 3 m lands in the last bin
    series[0].yaw = {0.05, 0.1, 0.2};
    series[1].label = "reversed (1)";
    series[1].translation = {0.3};
    series[1].yaw = {0.4};
    ASSERT_TRUE(PlotErrorHistograms(series, {}, png).ok());
    const cv::Mat img = cv::imread(png);
    ASSERT_FALSE(img.empty());
    EXPECT_EQ(img.cols, ErrorHistogramConfig{}.width_px);
    EXPECT_GT(cv::countNonZero(img.reshape(1) < 128), 1000);  // axes, outlines and text drawn
    std::filesystem::remove(png);
    EXPECT_FALSE(PlotErrorHistograms({}, {}, png).ok());
    ErrorHistogramConfig bad;
    bad.bins = 0;
    EXPECT_FALSE(PlotErrorHistograms(series, bad, png).ok());
}

}  // namespace
}  // namespace coral
