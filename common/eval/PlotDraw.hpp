#pragma once
// Drawing helpers shared by the report plots (RecallPlot, ErrorHistogram): a colour table, text
// and PNG writing with OpenCV.
#include <opencv2/core.hpp>
#include <string>

#include "common/core/Status.hpp"

namespace coral::draw {

// Colour i (BGR) of a fixed palette, cycling.
cv::Scalar Colour(size_t i);

// Black text at `at` (its baseline's left end, or centre when `centre`); OpenCV's Hershey fonts
// have no '@', so it is written as " at ".
void Text(cv::Mat& img, std::string s, cv::Point at, double scale, bool centre = false,
          int thickness = 1);

// A label rotated by 90 degrees, centred on the left edge of `plot` (a y-axis title).
void YLabel(cv::Mat& img, const std::string& s, const cv::Rect& plot, int x = 6);

Status WritePng(const cv::Mat& img, const std::string& png_path);

}  // namespace coral::draw
