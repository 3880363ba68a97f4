// The map overview PNG: places in their runs' colours where their poses put them, hits and
// misses as lines in their colours, and bad input refused with the reason.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "common/eval/MapOverview.hpp"
#include "common/eval/PlotDraw.hpp"
#include "tests/unit/PixelCount.hpp"

namespace coral {
namespace {

using testing::PixelsOfColour;

PlaceMap TwoRuns() {
    PlaceMap map;
    for (int i = 0; i < 50; ++i) {
        Place p;
        p.run = i < 25 ? "00" : "01";
        p.T_world_lidar.translation() = Eigen::Vector3d(4.0 * (i % 25), i < 25 ? 0 : 60, 0);
        map.places.push_back(p);
    }
    return map;
}

TEST(MapOverview, DrawsPlacesByRunAndQueriesByOutcome) {
    const std::string png =
        (std::filesystem::temp_directory_path() / "coral_map_view.png").string();
    std::vector<QueryLine> q;
    for (int i = 0; i < 10; ++i) {
        QueryLine l;
        l.query_xy = {8.0 * i, 2};
        l.answered = i != 9;
        l.hit = i < 6;
        l.match_xy = l.hit ? Eigen::Vector2d(8.0 * i, 0) : Eigen::Vector2d(8.0 * i, 60);
        q.push_back(l);
    }
    ASSERT_TRUE(WriteMapOverview(TwoRuns(), q, {"test", 600}, png).ok());
    const cv::Mat img = cv::imread(png);
    ASSERT_FALSE(img.empty());
    EXPECT_GT(PixelsOfColour(img, draw::Colour(0)), 200);  // run 00's dots
    EXPECT_GT(PixelsOfColour(img, draw::Colour(1)), 200);  // run 01's dots
    EXPECT_GT(PixelsOfColour(img, {40, 40, 220}), 300);    // three misses, each a line across 58 m
    EXPECT_GT(PixelsOfColour(img, {60, 170, 40}), 20);     // six short hit lines
    // Run 01 (y = 60 m) is drawn above run 00 (north up): its colour's mean row is smaller.
    auto mean_row = [&](const cv::Scalar& bgr) {
        double sum = 0, n = 0;
        for (int r = 0; r < img.rows; ++r)
            for (int c = 0; c < img.cols - 230; ++c) {  // the legend on the right left out
                const cv::Vec3b p = img.at<cv::Vec3b>(r, c);
                if (p[0] == bgr[0] && p[1] == bgr[1] && p[2] == bgr[2]) sum += r, ++n;
            }
        return sum / std::max(1.0, n);
    };
    EXPECT_LT(mean_row(draw::Colour(1)), mean_row(draw::Colour(0)));
    std::filesystem::remove(png);
}

TEST(MapOverview, RefusesEmptyMapsAndNonFinitePositions) {
    const std::string png =
        (std::filesystem::temp_directory_path() / "coral_map_view_bad.png").string();
    Status s = WriteMapOverview(PlaceMap{}, {}, {}, png);
    EXPECT_EQ(s.code(), StatusCode::kBadInput);
    EXPECT_NE(s.message().find("no place"), std::string::npos) << s.message();
    QueryLine bad;
    bad.query_xy = {NAN, 0};
    s = WriteMapOverview(TwoRuns(), {bad}, {}, png);
    EXPECT_EQ(s.code(), StatusCode::kBadInput);
    EXPECT_NE(s.message().find("non-finite"), std::string::npos) << s.message();
    EXPECT_FALSE(std::filesystem::exists(png));
}

}  // namespace
}  // namespace coral
