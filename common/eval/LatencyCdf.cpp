#include "common/eval/LatencyCdf.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "common/eval/LinePlot.hpp"

namespace coral {
double NearestRankPercentile(std::vector<double> v, double q) {
    if (v.empty()) return 0.0;
    std::sort(v.begin(), v.end());
    const size_t rank = static_cast<size_t>(std::ceil(q * static_cast<double>(v.size())));
    return v[std::clamp<size_t>(rank, 1, v.size()) - 1];
}

std::vector<double> CumulativeShare(const LatencySamples& s, const std::vector<double>& x_ms) {
    std::vector<double> sorted;
    for (double v : s.latency_ms)
        if (std::isfinite(v)) sorted.push_back(v);
    std::sort(sorted.begin(), sorted.end());
    std::vector<double> y;
    const double sent = static_cast<double>(std::max(s.sent, sorted.size()));
    for (double x : x_ms) {
        const auto within = std::upper_bound(sorted.begin(), sorted.end(), x) - sorted.begin();
        y.push_back(sent > 0 ? static_cast<double>(within) / sent : 0.0);
    }
    return y;
}

Status WriteLatencyCdf(const std::vector<LatencySamples>& series, const std::string& title,
                       const std::string& png_path) {
    double lo = INFINITY, hi = 0;
    for (const LatencySamples& s : series)
        for (double v : s.latency_ms)
            if (std::isfinite(v) && v > 0) lo = std::min(lo, v), hi = std::max(hi, v);
    if (!std::isfinite(lo)) return Status::BadInput("latency plot: no query answered OK to draw");
    lo = std::pow(10.0, std::floor(std::log10(lo) * 4) / 4);  // a little room on both sides
    hi = std::max(hi * 1.05, lo * 2);
    std::vector<double> x;
    const int steps = 300;
    for (int i = 0; i <= steps; ++i) x.push_back(lo * std::pow(hi / lo, double(i) / steps));
    LinePlotConfig c;
    c.title = title;
    c.x_label = "end-to-end latency [ms], log scale";
    c.y_label = "share of queries answered OK";
    c.log2_x = true;
    c.markers = false;
    c.legend_bottom_right = true;
    for (double decade = std::pow(10.0, std::floor(std::log10(lo))); decade <= hi; decade *= 10)
        for (double m : {1.0, 2.0, 5.0})
            if (m * decade >= lo && m * decade <= hi) c.x_ticks.push_back(m * decade);
    std::vector<LineSeries> lines;
    for (const LatencySamples& s : series) {
        char label[160];
        const size_t lost = s.sent > s.latency_ms.size() ? s.sent - s.latency_ms.size() : 0;
        std::snprintf(label, sizeof label, "%s: p50 %.1f, p99 %.1f ms, %zu of %zu not served",
                      s.label.c_str(), NearestRankPercentile(s.latency_ms, 0.5),
                      NearestRankPercentile(s.latency_ms, 0.99), lost, s.sent);
        lines.push_back({label, CumulativeShare(s, x)});
    }
    return WriteLinePlot(x, lines, c, png_path);
}

}  // namespace coral
