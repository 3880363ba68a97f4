#include "common/eval/RecallPlot.hpp"

#include "common/eval/PlotDraw.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>

namespace coral {
namespace {

using draw::Text;

void DashedLine(cv::Mat& img, cv::Point2d a, cv::Point2d b, const cv::Scalar& c, int thickness) {
    const double len = cv::norm(b - a);
    const int pieces = std::max(1, static_cast<int>(len / 8));
    for (int i = 0; i < pieces; i += 2) {
        const cv::Point2d p = a + (b - a) * (double(i) / pieces);
        const cv::Point2d q = a + (b - a) * (std::min(i + 1.0, double(pieces)) / pieces);
        cv::line(img, p, q, c, thickness, cv::LINE_AA);
    }
}

}  // namespace

Status PlotRecallCurves(const std::vector<RecallCurve>& curves, const PlotConfig& config,
                        const std::string& png_path) {
    if (curves.empty()) return Status::BadInput("no curves to plot");
    size_t max_n = 0;
    double lowest = 1.0;
    for (const auto& c : curves) {
        max_n = std::max(max_n, c.recall_at_n.size());
        for (double v : c.recall_at_n) lowest = std::min(lowest, v);
    }
    if (max_n == 0) return Status::BadInput("curves hold no values");
    // y axis from a round value below the lowest recall up to 1.
    const double y0 = std::max(0.0, std::floor(lowest * 10.0 - 1e-9) / 10.0);
    cv::Mat img(config.height_px, config.width_px, CV_8UC3, cv::Scalar(255, 255, 255));
    const int left = 95, right = 30, top = 50, bottom = 70;
    const cv::Rect plot(left, top, config.width_px - left - right, config.height_px - top - bottom);
    const auto to_px = [&](double n, double r) {
        const double x = max_n > 1 ? (n - 1) / double(max_n - 1) : 0.5;
        return cv::Point2d(plot.x + x * plot.width,
                           plot.y + (1.0 - (r - y0) / (1.0 - y0 + 1e-12)) * plot.height);
    };
    // Grid and ticks at round recall values.
    const double tick = 1.0 - y0 <= 0.5 ? 0.05 : 0.1;
    const int ticks = static_cast<int>(std::lround((1.0 - y0) / tick));
    for (int i = 0; i <= ticks; ++i) {
        const double r = y0 + tick * i;
        const cv::Point2d p = to_px(1, r);
        cv::line(img, {plot.x, int(p.y)}, {plot.x + plot.width, int(p.y)}, {225, 225, 225}, 1);
        char buf[16];
        std::snprintf(buf, sizeof(buf), "%.2f", r);
        Text(img, buf, {plot.x - 45, int(p.y) + 5}, 0.45);
    }
    for (size_t n = 1; n <= max_n; ++n) {
        if (n != 1 && n % 5 != 0 && n != max_n) continue;
        const cv::Point2d p = to_px(double(n), y0);
        cv::line(img, {int(p.x), plot.y}, {int(p.x), plot.y + plot.height}, {225, 225, 225}, 1);
        Text(img, std::to_string(n), {int(p.x), plot.y + plot.height + 20}, 0.45, true);
    }
    cv::rectangle(img, plot, {0, 0, 0}, 1);
    Text(img, "N (number of top database candidates)",
         {plot.x + plot.width / 2, config.height_px - 20}, 0.55, true);
    Text(img, config.title, {config.width_px / 2, 32}, 0.7, true, 2);
    draw::YLabel(img, "Recall@N", plot);
    // Curves with markers.
    for (size_t c = 0; c < curves.size(); ++c) {
        const cv::Scalar colour = draw::Colour(c);
        const auto& v = curves[c].recall_at_n;
        for (size_t i = 0; i < v.size(); ++i) {
            const cv::Point2d p = to_px(double(i + 1), v[i]);
            if (i > 0) {
                const cv::Point2d q = to_px(double(i), v[i - 1]);
                if (curves[c].dashed)
                    DashedLine(img, q, p, colour, 2);
                else
                    cv::line(img, q, p, colour, 2, cv::LINE_AA);
            }
            cv::circle(img, p, 3, colour, cv::FILLED, cv::LINE_AA);
        }
    }
    // Legend in the lower right corner of the plot area.
    const int row_h = 22, legend_w = 380;
    const int legend_h = row_h * static_cast<int>(curves.size()) + 10;
    const cv::Rect box(plot.x + plot.width - legend_w - 10, plot.y + plot.height - legend_h - 10,
                       legend_w, legend_h);
    cv::rectangle(img, box, {255, 255, 255}, cv::FILLED);
    cv::rectangle(img, box, {120, 120, 120}, 1);
    for (size_t c = 0; c < curves.size(); ++c) {
        const cv::Scalar colour = draw::Colour(c);
        const int y = box.y + 16 + row_h * static_cast<int>(c);
        const cv::Point2d a(box.x + 10, y - 4), b(box.x + 45, y - 4);
        if (curves[c].dashed)
            DashedLine(img, a, b, colour, 2);
        else
            cv::line(img, a, b, colour, 2, cv::LINE_AA);
        char buf[32];
        std::snprintf(buf, sizeof(buf), "  (recall@1 = %.3f)",
                      curves[c].recall_at_n.empty() ? 0.0 : curves[c].recall_at_n[0]);
        Text(img, curves[c].label + buf, {box.x + 52, y}, 0.45);
    }
    return draw::WritePng(img, png_path);
}

}  // namespace coral
