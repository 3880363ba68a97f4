#pragma once
// Recall@N curves drawn to a PNG with OpenCV (axes, ticks, labels, legend).
#include <string>
#include <vector>

#include "common/core/Status.hpp"

namespace coral {

struct RecallCurve {
    std::string label;
    std::vector<double> recall_at_n;  // [0] = recall@1
    bool dashed = false;
};

struct PlotConfig {
    int width_px = 900;
    int height_px = 600;
    std::string title = "Recall@N";
};

Status PlotRecallCurves(const std::vector<RecallCurve>& curves, const PlotConfig& config,
                        const std::string& png_path);

}  // namespace coral
