#include "common/elevation/Overlay.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <string>

namespace coral {

cv::Mat DrawProjectionOverlay(const PlaceObservation& obs) {
    if (obs.image.empty()) return {};
    cv::Mat img = obs.image.clone();
    const auto& g = obs.projection;
    const auto& cfg = obs.elevation.config;
    cv::Mat lut(1, 256, CV_8UC1);
    for (int i = 0; i < 256; ++i) lut.at<uint8_t>(0, i) = static_cast<uint8_t>(i);
    cv::Mat colours;
    cv::applyColorMap(lut, colours, cv::COLORMAP_TURBO);
    const int radius = std::max(1, img.cols / 400);
    for (int r = 0; r < g.rows; ++r) {
        for (int c = 0; c < g.cols; ++c) {
            const size_t i = static_cast<size_t>(r) * g.cols + c;
            if (!g.mask[i]) continue;
            // Inverse of x = (2u + 1) / W - 1 (align_corners = false).
            const double u = ((g.grid_xy[2 * i] + 1.0) * img.cols - 1.0) / 2.0;
            const double v = ((g.grid_xy[2 * i + 1] + 1.0) * img.rows - 1.0) / 2.0;
            const int grey = cfg.HeightToGrey(obs.elevation.height_m.at<float>(r, c));
            const cv::Vec3b col = colours.at<cv::Vec3b>(0, grey);
            cv::circle(
                img, cv::Point(static_cast<int>(std::lround(u)), static_cast<int>(std::lround(v))),
                radius, cv::Scalar(col[0], col[1], col[2]), cv::FILLED);
        }
    }
    const std::string label = std::to_string(g.NumValid()) + " cells projected (colour = height " +
                              std::to_string(cfg.min_height_m).substr(0, 4) + ".." +
                              std::to_string(cfg.max_height_m).substr(0, 3) + " m)";
    cv::putText(img, label, cv::Point(8, 18), cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0),
                3);
    cv::putText(img, label, cv::Point(8, 18), cv::FONT_HERSHEY_SIMPLEX, 0.5,
                cv::Scalar(255, 255, 255), 1);
    return img;
}

}  // namespace coral
