#pragma once
// Line plots of a few series over one x axis (a log2 axis for counts such as robots or map sizes),
// for benchmark sweeps: `coral plot` draws them from a CSV (scripts/bench-service's summary).
#include <string>
#include <vector>

#include "common/core/Status.hpp"

namespace coral {

struct LineSeries {
    std::string label;
    std::vector<double> y;  // one per x; NaN leaves a gap
};

struct LinePlotConfig {
    std::string title, x_label, y_label;
    bool log2_x = false;               // x values > 0 spaced by their log2 (1, 2, 4, 8, 16 evenly)
    bool log10_y = false;              // values <= 0 are then left out (gaps)
    bool markers = true;               // a dot at every point (off for dense curves such as a CDF)
    bool legend_bottom_right = false;  // where rising curves (a CDF) leave room; else top left
    std::vector<double> x_ticks;       // labelled x grid lines; empty = one at every x value
    int width = 900, height = 560;
};

// BAD_INPUT when x is empty, a series' length differs from x's, an x is not finite (or <= 0 on a
// log axis) or no y value can be drawn.
Status WriteLinePlot(const std::vector<double>& x, const std::vector<LineSeries>& series,
                     const LinePlotConfig& config, const std::string& png_path);

}  // namespace coral
