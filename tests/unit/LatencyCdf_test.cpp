// The latency CDF of `coral-client bench --plot`: shares are over the queries sent (so a lost or
// refused query keeps the curve below 1), the PNG holds one curve per series, and a run with
// nothing answered is refused with the reason.
#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "common/eval/LatencyCdf.hpp"
#include "common/eval/PlotDraw.hpp"
#include "tests/unit/PixelCount.hpp"

namespace coral {
namespace {

TEST(LatencyCdf, SharesCountEveryQuerySent) {
    const LatencySamples s{"r0", {10, 20, 20, 40}, 5};  // one of five not served
    const std::vector<double> y = CumulativeShare(s, {5, 10, 20, 39.9, 40, 1000});
    ASSERT_EQ(y.size(), 6u);
    EXPECT_DOUBLE_EQ(y[0], 0.0);
    EXPECT_DOUBLE_EQ(y[1], 0.2);
    EXPECT_DOUBLE_EQ(y[2], 0.6);
    EXPECT_DOUBLE_EQ(y[3], 0.6);
    EXPECT_DOUBLE_EQ(y[4], 0.8);
    EXPECT_DOUBLE_EQ(y[5], 0.8);  // never 1: the fifth query had no reply
    EXPECT_DOUBLE_EQ(CumulativeShare({"none", {}, 0}, {1})[0], 0.0);
}

TEST(LatencyCdf, DrawsOneCurvePerSeries) {
    const std::string png =
        (std::filesystem::temp_directory_path() / "coral_latency_cdf.png").string();
    std::vector<double> fast, slow;
    for (int i = 0; i < 200; ++i) fast.push_back(5 + 0.1 * i), slow.push_back(50 + 5.0 * i);
    ASSERT_TRUE(WriteLatencyCdf({{"all", fast, 200}, {"r1", slow, 250}}, "test", png).ok());
    const cv::Mat img = cv::imread(png);
    ASSERT_FALSE(img.empty());
    for (size_t i = 0; i < 2; ++i)
        EXPECT_GT(testing::PixelsOfColour(img, draw::Colour(i)), 300) << "series " << i;
    std::filesystem::remove(png);
}

TEST(LatencyCdf, RefusesARunWithNothingServed) {
    const std::string png =
        (std::filesystem::temp_directory_path() / "coral_latency_cdf_bad.png").string();
    const Status s = WriteLatencyCdf({{"all", {}, 40}}, "t", png);
    EXPECT_EQ(s.code(), StatusCode::kBadInput);
    EXPECT_NE(s.message().find("no query answered OK"), std::string::npos) << s.message();
    EXPECT_FALSE(std::filesystem::exists(png));
}

}  // namespace
}  // namespace coral
