#include "common/eval/LinePlot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>

#include "common/eval/PlotDraw.hpp"

namespace coral {
namespace {

// A round step of about range / 5.
double NiceStep(double range) {
    const double raw = range / 5.0;
    const double p = std::pow(10.0, std::floor(std::log10(raw)));
    for (double m : {1.0, 2.0, 2.5, 5.0, 10.0})
        if (m * p >= raw) return m * p;
    return 10.0 * p;
}

std::string Number(double v) {
    char buf[32];
    if (std::abs(v) >= 100 || v == std::floor(v))
        std::snprintf(buf, sizeof buf, "%.0f", v);
    else
        std::snprintf(buf, sizeof buf, "%.2g", v);
    return buf;
}

}  // namespace

Status WriteLinePlot(const std::vector<double>& x, const std::vector<LineSeries>& series,
                     const LinePlotConfig& c, const std::string& png_path) {
    if (x.empty()) return Status::BadInput("line plot: no x values");
    double ylo = INFINITY, yhi = -INFINITY;
    for (const LineSeries& s : series) {
        if (s.y.size() != x.size())
            return Status::BadInput("line plot: series '" + s.label + "' has " +
                                    std::to_string(s.y.size()) + " values for " +
                                    std::to_string(x.size()) + " x values");
        for (double v : s.y) {
            if (std::isnan(v) || (c.log10_y && v <= 0)) continue;
            ylo = std::min(ylo, v), yhi = std::max(yhi, v);
        }
    }
    for (double v : x)
        if (!std::isfinite(v) || (c.log2_x && v <= 0))
            return Status::BadInput("line plot: x values must be finite (and > 0 on a log axis)");
    if (!std::isfinite(ylo)) return Status::BadInput("line plot: no finite y values");
    auto fx = [&](double v) { return c.log2_x ? std::log2(v) : v; };
    auto fy = [&](double v) { return c.log10_y ? std::log10(v) : v; };
    double xlo = fx(*std::min_element(x.begin(), x.end()));
    double xhi = fx(*std::max_element(x.begin(), x.end()));
    if (xhi <= xlo) xhi = xlo + 1;
    double y0, y1;
    if (c.log10_y) {
        y0 = std::floor(std::log10(ylo)), y1 = std::ceil(std::log10(yhi));
        if (y1 <= y0) y1 = y0 + 1;
    } else {
        y0 = std::min(0.0, ylo);
        const double step = NiceStep(std::max(1e-9, yhi - y0));
        y1 = std::ceil(yhi / step) * step;
        if (y1 <= y0) y1 = y0 + step;
    }
    cv::Mat img(c.height, c.width, CV_8UC3, cv::Scalar(255, 255, 255));
    const cv::Rect plot(100, 60, c.width - 140, c.height - 140);
    // Pixel column of a data x, pixel row of a data y.
    auto col = [&](double xv) {
        return plot.x + static_cast<int>((fx(xv) - xlo) / (xhi - xlo) * plot.width);
    };
    auto row = [&](double yv) {
        return plot.y + plot.height - static_cast<int>((fy(yv) - y0) / (y1 - y0) * plot.height);
    };
    auto px = [&](double xv, double yv) { return cv::Point(col(xv), row(yv)); };
    // Grid: y ticks (decades on a log axis, round steps otherwise), x ticks at the data's x.
    std::vector<double> ticks;
    if (c.log10_y) {
        for (double e = y0; e <= y1 + 1e-9; e += 1) ticks.push_back(std::pow(10.0, e));
    } else {
        const double step = NiceStep(y1 - y0);
        for (double v = y0; v <= y1 + 1e-9; v += step) ticks.push_back(v);
    }
    for (double v : ticks) {
        const int py = row(v);
        cv::line(img, {plot.x, py}, {plot.x + plot.width, py}, {225, 225, 225}, 1);
        draw::Text(img, Number(v), {plot.x - (c.log10_y ? 10 : 45), py + 5}, 0.42);
    }
    for (double xv : c.x_ticks.empty() ? x : c.x_ticks) {
        if (c.log2_x && xv <= 0) continue;
        const int pxv = col(xv);
        if (pxv < plot.x || pxv > plot.x + plot.width) continue;
        cv::line(img, {pxv, plot.y}, {pxv, plot.y + plot.height}, {225, 225, 225}, 1);
        draw::Text(img, Number(xv), {pxv, plot.y + plot.height + 20}, 0.42, true);
    }
    cv::rectangle(img, plot, {0, 0, 0}, 1);
    draw::Text(img, c.title, {c.width / 2, 35}, 0.65, true);
    draw::Text(img, c.x_label, {plot.x + plot.width / 2, plot.y + plot.height + 50}, 0.55, true);
    draw::YLabel(img, c.y_label, plot, 20);
    for (size_t s = 0; s < series.size(); ++s) {
        const cv::Scalar colour = draw::Colour(s);
        bool have = false;
        cv::Point last;
        for (size_t i = 0; i < x.size(); ++i) {
            if (std::isnan(series[s].y[i]) || (c.log10_y && series[s].y[i] <= 0)) {
                have = false;
                continue;
            }
            const cv::Point p = px(x[i], series[s].y[i]);
            if (have) cv::line(img, last, p, colour, 2, cv::LINE_AA);
            if (c.markers) cv::circle(img, p, 4, colour, cv::FILLED, cv::LINE_AA);
            last = p, have = true;
        }
        const int n = static_cast<int>(series.size()), i = static_cast<int>(s);
        const cv::Point at =
            c.legend_bottom_right
                ? cv::Point(plot.x + plot.width - 440, plot.y + plot.height - 12 - 22 * (n - 1 - i))
                : cv::Point(plot.x + 15, plot.y + 22 + 22 * i);
        cv::line(img, at + cv::Point(0, -4), at + cv::Point(30, -4), colour, 2, cv::LINE_AA);
        draw::Text(img, series[s].label, at + cv::Point(36, 0), 0.45);
    }
    return draw::WritePng(img, png_path);
}

}  // namespace coral
