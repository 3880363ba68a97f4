#include "common/registration/HeightField.hpp"

#include <cmath>
#include <opencv2/imgproc.hpp>

namespace coral {

HeightField::HeightField(const ElevationImage& image, double smooth_cells)
    : config_(image.config), cell_(image.config.cell_size_m) {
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
    const cv::Mat& h = g;
    if (smooth_cells > 0) {
        cv::Mat weight, blurred, w;
        valid_.convertTo(weight, CV_32F);
        cv::GaussianBlur(heights_, blurred, cv::Size(), smooth_cells);
        cv::GaussianBlur(weight, w, cv::Size(), smooth_cells);
        for (int r = 0; r < h.rows; ++r)
            for (int c = 0; c < h.cols; ++c)
                if (valid_.at<uint8_t>(r, c))
                    heights_.at<float>(r, c) = blurred.at<float>(r, c) / w.at<float>(r, c);
    }
}

Eigen::Vector2d HeightField::CellCentre(int r, int c) const {
    return WindowCellCentre(config_, r, c);
}

Eigen::Vector2d HeightField::ToCell(const Eigen::Vector2d& p) const {
    // Inverse of WindowCellCentre: x = (x0 - r - 0.5) s, y = (cols/2 - c - 0.5) s.
    const double x0 = config_.forward ? config_.rows : 0.5 * config_.rows;
    const double r = x0 - 0.5 - p.x() / cell_;
    const double c = 0.5 * config_.cols - 0.5 - p.y() / cell_;
    return {c, r};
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

bool HeightField::SampleWithGradient(const Eigen::Vector2d& p, double& h,
                                     Eigen::Vector2d& grad) const {
    const double e = 0.5 * cell_;
    double xp, xm, yp, ym;
    if (!Sample(p, h) || !Sample(p + Eigen::Vector2d(e, 0), xp) ||
        !Sample(p - Eigen::Vector2d(e, 0), xm) || !Sample(p + Eigen::Vector2d(0, e), yp) ||
        !Sample(p - Eigen::Vector2d(0, e), ym))
        return false;
    grad = {(xp - xm) / (2 * e), (yp - ym) / (2 * e)};
    return true;
}

cv::Mat HeightField::ZeroMeanHeights() const {
    const double mean = cv::mean(heights_, valid_)[0];
    cv::Mat out = heights_ - mean;
    out.setTo(0, valid_ == 0);
    return out;
}

}  // namespace coral
