#include "common/eval/ErrorHistogram.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>

#include "common/eval/PlotDraw.hpp"

namespace coral {
namespace {

// Shares per bin over [0, max]; the last bin also holds everything beyond.
std::vector<double> Shares(const std::vector<double>& v, double max, int bins) {
    std::vector<double> h(bins, 0.0);
    if (v.empty()) return h;
    for (double x : v) {
        const int b = std::clamp(static_cast<int>(x / max * bins), 0, bins - 1);
        h[b] += 1.0;
    }
    for (double& x : h) x /= static_cast<double>(v.size());
    return h;
}

double Median(std::vector<double> v) {
    if (v.empty()) return 0.0;
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
}

void Panel(cv::Mat& img, const cv::Rect& plot, const std::vector<ErrorSeries>& series, bool yaw,
           const ErrorHistogramConfig& c) {
    const double max = yaw ? c.max_yaw_deg : c.max_translation_m;
    std::vector<std::vector<double>> shares;
    double top = 0.0;
    for (const ErrorSeries& s : series) {
        shares.push_back(Shares(yaw ? s.yaw : s.translation, max, c.bins));
        for (double x : shares.back()) top = std::max(top, x);
    }
    top = std::max(0.05, std::ceil(top * 20.0) / 20.0);  // a round 5% step above the highest
    auto px = [&](double x, double y) {
        return cv::Point(plot.x + static_cast<int>(x / max * plot.width),
                         plot.y + plot.height - static_cast<int>(y / top * plot.height));
    };
    for (int i = 0; i <= 5; ++i) {  // grid and ticks
        const double y = top * i / 5, x = max * i / 5;
        cv::line(img, px(0, y), px(max, y), {225, 225, 225}, 1);
        cv::line(img, px(x, 0), px(x, top), {225, 225, 225}, 1);
        char buf[16];
        std::snprintf(buf, sizeof(buf), "%.0f%%", 100 * y);
        draw::Text(img, buf, px(0, y) + cv::Point(-45, 5), 0.42);
        std::snprintf(buf, sizeof(buf), "%.1f", x);
        draw::Text(img, buf, px(x, 0) + cv::Point(0, 20), 0.42, true);
    }
    cv::rectangle(img, plot, {0, 0, 0}, 1);
    draw::Text(img, yaw ? "yaw error [deg]" : "translation error [m]",
               {plot.x + plot.width / 2, plot.y + plot.height + 45}, 0.55, true);
    draw::YLabel(img, "share of true top-1", plot, plot.x - 80);
    for (size_t s = 0; s < series.size(); ++s) {  // step outlines
        const cv::Scalar colour = draw::Colour(s);
        cv::Point last = px(0, 0);
        for (int b = 0; b < c.bins; ++b) {
            const cv::Point a = px(max * b / c.bins, shares[s][b]);
            const cv::Point e = px(max * (b + 1) / c.bins, shares[s][b]);
            cv::line(img, last, a, colour, 2, cv::LINE_AA);
            cv::line(img, a, e, colour, 2, cv::LINE_AA);
            last = e;
        }
        cv::line(img, last, px(max, 0), colour, 2, cv::LINE_AA);
        const std::vector<double>& v = yaw ? series[s].yaw : series[s].translation;
        char buf[96];
        std::snprintf(buf, sizeof(buf), "%s: median %.2f", series[s].label.c_str(), Median(v));
        const cv::Point at(plot.x + plot.width - 330, plot.y + 22 + 22 * static_cast<int>(s));
        cv::line(img, at + cv::Point(0, -4), at + cv::Point(30, -4), colour, 2, cv::LINE_AA);
        draw::Text(img, buf, at + cv::Point(36, 0), 0.45);
    }
}

}  // namespace

Status PlotErrorHistograms(const std::vector<ErrorSeries>& series, const ErrorHistogramConfig& c,
                           const std::string& png_path) {
    if (series.empty()) return Status::BadInput("no pose errors to plot");
    if (c.bins < 1 || !(c.max_translation_m > 0) || !(c.max_yaw_deg > 0))
        return Status::BadInput("error histogram needs bins >= 1 and positive ranges");
    cv::Mat img(c.height_px, c.width_px, CV_8UC3, cv::Scalar(255, 255, 255));
    const int top = 50, bottom = 75, left = 110, gap = 120;
    const int w = (c.width_px - 2 * left - gap + 80) / 2;
    Panel(img, cv::Rect(left, top, w, c.height_px - top - bottom), series, false, c);
    Panel(img, cv::Rect(left + w + gap, top, w, c.height_px - top - bottom), series, true, c);
    draw::Text(img, c.title, {c.width_px / 2, 32}, 0.7, true, 2);
    return draw::WritePng(img, png_path);
}

std::string PosePlotPath(const std::string& plot_path) {
    const std::string ext = ".png";
    if (plot_path.size() >= ext.size() &&
        plot_path.compare(plot_path.size() - ext.size(), ext.size(), ext) == 0)
        return plot_path.substr(0, plot_path.size() - ext.size()) + "-pose.png";
    return plot_path + "-pose.png";
}

}  // namespace coral
