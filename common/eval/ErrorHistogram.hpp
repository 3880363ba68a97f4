#pragma once
// Relative-pose error histograms (issue 14, `coral eval --verify-k K --plot P` writes them to
// P's name with -pose before .png): translation and yaw errors of the top-1 matches that are true
// places, one outline per revisit direction, counts as shares of that direction's matches.
#include <string>
#include <vector>

#include "common/core/Status.hpp"

namespace coral {

struct ErrorSeries {
    std::string label;                // e.g. "same way (798)"
    std::vector<double> translation;  // [m]
    std::vector<double> yaw;          // [deg]
};

struct ErrorHistogramConfig {
    int width_px = 1100;
    int height_px = 480;
    std::string title = "Relative-pose errors";
    double max_translation_m = 1.5;  // larger errors go into the last bin
    double max_yaw_deg = 1.5;
    int bins = 30;
};

Status PlotErrorHistograms(const std::vector<ErrorSeries>& series,
                           const ErrorHistogramConfig& config, const std::string& png_path);

// "a/b.png" -> "a/b-pose.png" (a name without .png gets "-pose.png" appended).
std::string PosePlotPath(const std::string& plot_path);

}  // namespace coral
