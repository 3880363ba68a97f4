#include "common/registration/HeightField.hpp"

#include <cmath>
#include <opencv2/imgproc.hpp>

namespace coral {

HeightField::HeightField(const ElevationImage& image, double smooth_cells, bool gradients)
    : config_(image.config),
      cell_(image.config.cell_size_m),
      // Inverse of WindowCellCentre: x = (x0 - r - 0.5) s, y = (cols/2 - c - 0.5) s.
      row0_((image.config.forward ? image.config.rows : 0.5 * image.config.rows) - 0.5),
      col0_(0.5 * image.config.cols - 0.5) {
    // From the grey image (0 = no data), what a map stores for each place: heights clamped to
    // the window's range and quantised alike on both sides of a registration.
    const cv::Mat& g = image.grey;
    heights_ = cv::Mat::zeros(g.rows, g.cols, CV_32F);
    valid_ = cv::Mat::zeros(g.rows, g.cols, CV_8U);
    for (int r = 0; r < g.rows; ++r)
        for (int c = 0; c < g.cols; ++c) {
            const uint8_t v = g.at<uint8_t>(r, c);
            if (v == 0) continue;
            heights_.at<float>(r, c) = static_cast<float>(config_.GreyToHeight(v));
            valid_.at<uint8_t>(r, c) = 1;
        }
    if (smooth_cells > 0) {
        cv::Mat weight, blurred, w;
        valid_.convertTo(weight, CV_32F);
        cv::GaussianBlur(heights_, blurred, cv::Size(), smooth_cells);
        cv::GaussianBlur(weight, w, cv::Size(), smooth_cells);
        for (int r = 0; r < g.rows; ++r)
            for (int c = 0; c < g.cols; ++c)
                if (valid_.at<uint8_t>(r, c))
                    heights_.at<float>(r, c) = blurred.at<float>(r, c) / w.at<float>(r, c);
    }
    if (gradients) MakeGradients();
}

Eigen::Vector2d HeightField::CellCentre(int r, int c) const {
    return WindowCellCentre(config_, r, c);
}

void HeightField::MakeGradients() {
    const int rows = heights_.rows, cols = heights_.cols;
    cells_.assign(static_cast<size_t>(rows) * cols, Cell{});
    // x = -(row) s and y = -(col) s: d/dx = (h[r-1] - h[r+1]) / 2s, d/dy = (h[c-1] - h[c+1]) / 2s.
    for (int r = 1; r + 1 < rows; ++r)
        for (int c = 1; c + 1 < cols; ++c) {
            if (!valid(r, c) || !valid(r - 1, c) || !valid(r + 1, c) || !valid(r, c - 1) ||
                !valid(r, c + 1))
                continue;
            Cell& cell = cells_[static_cast<size_t>(r) * cols + c];
            cell.h = height(r, c);
            cell.gx = static_cast<float>((height(r - 1, c) - height(r + 1, c)) / (2 * cell_));
            cell.gy = static_cast<float>((height(r, c - 1) - height(r, c + 1)) / (2 * cell_));
            cell.ok = true;
        }
}

cv::Mat HeightField::ZeroMeanHeights() const {
    const double mean = cv::mean(heights_, valid_)[0];
    cv::Mat out = heights_ - mean;
    out.setTo(0, valid_ == 0);
    return out;
}

}  // namespace coral
