// PhaseCorrelation (common/registration): against a place spectrum made once, the shift and
// response of a turned query and of its reflection through the window centre (the same query
// turned 180 degrees more) equal OpenCV's phaseCorrelate on fresh copies of the two images, and a
// registration leaves the place's view as it was (phaseCorrelate windows its inputs in place).
#include "common/registration/PhaseCorrelation.hpp"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "common/registration/Registration.hpp"
#include "tests/unit/ElevationTown.hpp"

namespace coral {
namespace {

using test::HandMade;
using test::kDeg;

void ExpectSameAsOpenCv(const CoarseView& place, cv::Mat turned, const PhaseShift& ours,
                        double max_cells, double max_response) {
    cv::Mat fixed = place.zero_mean.clone();
    double response = 0.0;
    const cv::Point2d d =
        cv::phaseCorrelate(turned, fixed, HannWindow(fixed.rows, fixed.cols), &response);
    EXPECT_NEAR(ours.shift.x, d.x, max_cells);
    EXPECT_NEAR(ours.shift.y, d.y, max_cells);
    EXPECT_NEAR(ours.response, response, max_response);
}

TEST(PhaseCorrelation, BothHalvesMatchOpenCvOnFreshInputs) {
    const testing::Scene town = test::Town(5);
    const ElevationImage place_image = HandMade(town, testing::StreetPose(town, 0, 0, 0.2));
    const RegistrationOptions o;
    const PlaceFields place(place_image, o);
    for (const auto& [x, y, yaw] :
         {std::tuple{2.7, -1.4, 0.2 + 6 * kDeg}, std::tuple{-3.1, 0.8, 0.2 + M_PI - 4 * kDeg}}) {
        SCOPED_TRACE(yaw / kDeg);
        const QueryFields query(HandMade(town, testing::StreetPose(town, x, y, yaw)), o);
        for (double hypothesis : {yaw - 0.2, yaw - 0.2 + 0.05}) {
            const PhaseShiftPair pair =
                PhaseCorrelate(WindowedSpectrum(TurnedQuery(place.view, query.view, hypothesis)),
                               place.view.spectrum);
            const cv::Mat turned = TurnedQuery(place.view, query.view, hypothesis);
            ExpectSameAsOpenCv(place.view, turned.clone(), pair.as_is, 1e-3, 1e-4);
            // The reflection exactly; the query warped by a further half turn up to warpAffine's
            // 1/32-cell fixed-point sampling, which is not symmetric under the reflection.
            cv::Mat reflected;
            cv::flip(turned, reflected, -1);
            ExpectSameAsOpenCv(place.view, reflected, pair.turned, 1e-3, 1e-4);
            ExpectSameAsOpenCv(place.view, TurnedQuery(place.view, query.view, hypothesis + M_PI),
                               pair.turned, 0.02, 0.003);
        }
    }
}

TEST(PhaseCorrelation, ASpectrumIsNotChangedByUse) {
    const testing::Scene town = test::Town(6);
    const RegistrationOptions o;
    const PlaceFields place(HandMade(town, testing::StreetPose(town, 0, 0, 0.0)), o);
    const QueryFields query(HandMade(town, testing::StreetPose(town, 1.5, 0.5, 0.1)), o);
    const cv::Mat before = place.view.spectrum.clone(), heights = place.view.zero_mean.clone();
    const auto first = CoarseRegister(place.view, query.view, o.coarse);
    const auto second = CoarseRegister(place.view, query.view, o.coarse);
    EXPECT_EQ(cv::norm(before, place.view.spectrum, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(heights, place.view.zero_mean, cv::NORM_INF), 0.0);
    ASSERT_EQ(first.size(), second.size());
    for (size_t i = 0; i < first.size(); ++i) EXPECT_EQ(first[i].response, second[i].response);
}

}  // namespace
}  // namespace coral
