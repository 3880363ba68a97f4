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

bool HeightField::Sample(const Eigen::Vector2d& p, double& out) const {
    const Eigen::Vector2d cr = ToCell(p);
    const int c0 = static_cast<int>(std::floor(cr.x())), r0 = static_cast<int>(std::floor(cr.y()));
    if (c0 < 0 || r0 < 0 || c0 + 1 >= heights_.cols || r0 + 1 >= heights_.rows) return false;
    if (!valid(r0, c0) || !valid(r0, c0 + 1) || !valid(r0 + 1, c0) || !valid(r0 + 1, c0 + 1))
        return false;
    const double a = cr.x() - c0, b = cr.y() - r0;
    out = (1 - a) * (1 - b) * height(r0, c0) + a * (1 - b) * height(r0, c0 + 1) +
          (1 - a) * b * height(r0 + 1, c0) + a * b * height(r0 + 1, c0 + 1);
    return true;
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

bool HeightField::SampleWithGradient(const Eigen::Vector2d& p, double& h,
                                     Eigen::Vector2d& grad) const {
    const Eigen::Vector2d cr = ToCell(p);
    const int c0 = static_cast<int>(std::floor(cr.x())), r0 = static_cast<int>(std::floor(cr.y()));
    const int cols = heights_.cols;
    if (cells_.empty()) return false;
    if (c0 < 0 || r0 < 0 || c0 + 1 >= cols || r0 + 1 >= heights_.rows) return false;
    const Cell* a = &cells_[static_cast<size_t>(r0) * cols + c0];
    const Cell* b = a + cols;
    if (!a[0].ok || !a[1].ok || !b[0].ok || !b[1].ok) return false;
    const float u = static_cast<float>(cr.x() - c0), v = static_cast<float>(cr.y() - r0);
    const float w00 = (1 - u) * (1 - v), w01 = u * (1 - v), w10 = (1 - u) * v, w11 = u * v;
    h = w00 * a[0].h + w01 * a[1].h + w10 * b[0].h + w11 * b[1].h;
    grad = {w00 * a[0].gx + w01 * a[1].gx + w10 * b[0].gx + w11 * b[1].gx,
            w00 * a[0].gy + w01 * a[1].gy + w10 * b[0].gy + w11 * b[1].gy};
    return true;
}

cv::Mat HeightField::ZeroMeanHeights() const {
    const double mean = cv::mean(heights_, valid_)[0];
    cv::Mat out = heights_ - mean;
    out.setTo(0, valid_ == 0);
    return out;
}

}  // namespace coral
