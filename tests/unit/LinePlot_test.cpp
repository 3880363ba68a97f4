// Line plots of benchmark sweeps: the lines are drawn in their colours where the data put them,
// and bad series are refused with the reason.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "common/eval/LinePlot.hpp"
#include "common/eval/PlotDraw.hpp"
#include "tests/unit/PixelCount.hpp"

namespace coral {
namespace {

using testing::PixelsOfColour;

TEST(LinePlot, DrawsEachSeriesInItsColour) {
    const std::string png =
        (std::filesystem::temp_directory_path() / "coral_line_plot_test.png").string();
    LinePlotConfig c;
    c.title = "latency against robots";
    c.x_label = "robots";
    c.log2_x = true;
    c.log10_y = true;
    const std::vector<double> x{1, 2, 4, 8, 16};
    // The second series has a gap and a zero (left out on a log axis).
    ASSERT_TRUE(
        WriteLinePlot(x, {{"p50", {8, 9, 12, 30, 200}}, {"p99", {20, NAN, 0, 90, 900}}}, c, png)
            .ok());
    const cv::Mat img = cv::imread(png);
    ASSERT_FALSE(img.empty());
    EXPECT_EQ(img.cols, c.width);
    EXPECT_GT(PixelsOfColour(img, draw::Colour(0)), 200);
    EXPECT_GT(PixelsOfColour(img, draw::Colour(1)), 50);
    // The right half holds the lines from x = 4 on: the first series' colour is there too.
    EXPECT_GT(
        PixelsOfColour(img(cv::Rect(img.cols / 2, 0, img.cols / 2, img.rows)), draw::Colour(0)),
        50);
    std::filesystem::remove(png);
}

TEST(LinePlot, RefusesMismatchedOrEmptySeries) {
    const std::string png =
        (std::filesystem::temp_directory_path() / "coral_line_plot_bad.png").string();
    Status s = WriteLinePlot({1, 2}, {{"a", {1, 2, 3}}}, {}, png);
    EXPECT_EQ(s.code(), StatusCode::kBadInput);
    EXPECT_NE(s.message().find("'a' has 3 values for 2"), std::string::npos) << s.message();
    EXPECT_EQ(WriteLinePlot({}, {}, {}, png).code(), StatusCode::kBadInput);
    LinePlotConfig log;
    log.log2_x = true;
    EXPECT_EQ(WriteLinePlot({0, 1}, {{"a", {1, 2}}}, log, png).code(), StatusCode::kBadInput);
    EXPECT_EQ(WriteLinePlot({1, 2}, {{"a", {NAN, NAN}}}, {}, png).code(), StatusCode::kBadInput);
    EXPECT_FALSE(std::filesystem::exists(png));
}

}  // namespace
}  // namespace coral
