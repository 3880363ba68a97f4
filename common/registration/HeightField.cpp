#include "common/registration/HeightField.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "common/core/CpuClones.hpp"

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
    heights_.create(g.rows, g.cols, CV_32F);
    valid_.create(g.rows, g.cols, CV_8U);
    std::array<float, 256> height_of = config_.GreyToHeightTable();
    height_of[0] = 0.f;  // 0 where invalid
    for (int r = 0; r < g.rows; ++r) {
        const uint8_t* grey = g.ptr<uint8_t>(r);
        float* h = heights_.ptr<float>(r);
        uint8_t* ok = valid_.ptr<uint8_t>(r);
        for (int c = 0; c < g.cols; ++c) {
            h[c] = height_of[grey[c]];
            ok[c] = grey[c] != 0;
        }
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
    const size_t cells = static_cast<size_t>(g.rows) * g.cols;
    sample_h_.assign(cells + g.cols + 2, std::numeric_limits<float>::quiet_NaN());
    for (int r = 0; r < g.rows; ++r) {
        const float* h = heights_.ptr<float>(r);
        const uint8_t* ok = valid_.ptr<uint8_t>(r);
        float* out = &sample_h_[static_cast<size_t>(r) * g.cols];
        for (int c = 0; c < g.cols; ++c)
            if (ok[c]) out[c] = h[c];
    }
}

Eigen::Vector2d HeightField::CellCentre(int r, int c) const {
    return WindowCellCentre(config_, r, c);
}

void HeightField::MakeGradients() {
    const int rows = heights_.rows, cols = heights_.cols;
    const size_t n = static_cast<size_t>(rows) * cols;
    grad_h_.assign(n, std::numeric_limits<float>::quiet_NaN());
    grad_x_.assign(n, 0.f);
    grad_y_.assign(n, 0.f);
    // x = -(row) s and y = -(col) s: d/dx = (h[r-1] - h[r+1]) / 2s, d/dy = (h[c-1] - h[c+1]) / 2s.
    for (int r = 1; r + 1 < rows; ++r)
        for (int c = 1; c + 1 < cols; ++c) {
            if (!valid(r, c) || !valid(r - 1, c) || !valid(r + 1, c) || !valid(r, c - 1) ||
                !valid(r, c + 1))
                continue;
            const size_t k = static_cast<size_t>(r) * cols + c;
            grad_h_[k] = height(r, c);
            grad_x_[k] = static_cast<float>((height(r - 1, c) - height(r + 1, c)) / (2 * cell_));
            grad_y_[k] = static_cast<float>((height(r, c - 1) - height(r, c + 1)) / (2 * cell_));
        }
}

namespace {

// HeightField::SampleWithGradients' loop: the operations of Rigid, ToCell and
// SampleWithGradient in their order (no contraction: -ffp-contract=off), so that every clone
// gives SampleWithGradient's numbers. Branch-free, so that it vectorises: the bounds are tested
// on the fractional cell (c0 >= 0 and c0 + 1 < cols is col in [0, cols - 1)), where truncation
// is FloorTo; a point outside reads cell 0, which is on the border and so always NaN, as is
// every sum with a NaN term. Restrict parameters: GCC vectorises it only with them.
struct Window {
    double col0, row0, cell;
    int cols, rows;
};

CORAL_CPU_CLONES void SampleGradientLoop(const double* __restrict qx, const double* __restrict qy,
                                         size_t n, double c, double s, double tx, double ty,
                                         const Window w, const float* __restrict H,
                                         const float* __restrict X, const float* __restrict Y,
                                         double* __restrict px, double* __restrict py,
                                         float* __restrict h, float* __restrict gx,
                                         float* __restrict gy) {
    const int cols = w.cols;
    const double col_end = w.cols - 1, row_end = w.rows - 1;
    for (size_t i = 0; i < n; ++i) {
        const double x = c * qx[i] - s * qy[i] + tx;
        const double y = s * qx[i] + c * qy[i] + ty;
        px[i] = x;
        py[i] = y;
        const double col_f = w.col0 - y / w.cell, row_f = w.row0 - x / w.cell;
        const int in = (col_f >= 0.0) & (row_f >= 0.0) & (col_f < col_end) & (row_f < row_end);
        const double col = in * col_f, row = in * row_f;  // a select, written so that it vectorises
        const int c0 = static_cast<int>(col), r0 = static_cast<int>(row);
        const int k = r0 * cols + c0;
        const float u = static_cast<float>(col - c0), v = static_cast<float>(row - r0);
        const float w00 = (1 - u) * (1 - v), w01 = u * (1 - v), w10 = (1 - u) * v, w11 = u * v;
        h[i] = w00 * H[k] + w01 * H[k + 1] + w10 * H[k + cols] + w11 * H[k + cols + 1];
        gx[i] = w00 * X[k] + w01 * X[k + 1] + w10 * X[k + cols] + w11 * X[k + cols + 1];
        gy[i] = w00 * Y[k] + w01 * Y[k + 1] + w10 * Y[k + cols] + w11 * Y[k + cols + 1];
    }
}

// What the batch loops take: a translation within 1e12 m and a rotation's cosine and sine, all
// finite, so that every product in them stays finite, which their selects rely on (the query
// cells are window cells, a few hundred metres at most).
bool BatchPoseOk(double c, double s, double tx, double ty) {
    return std::abs(tx) < 1e12 && std::abs(ty) < 1e12 && std::abs(c) <= 1.0 && std::abs(s) <= 1.0;
}

// HeightField::SampleHeights' loop: Rigid, ToCell and Sample in their order, in doubles. A point
// outside reads the NaN block after the cells (its index chosen by integer arithmetic, which
// vectorises), as does every sum with an invalid cell.
CORAL_CPU_CLONES void SampleHeightLoop(const double* __restrict qx, const double* __restrict qy,
                                       size_t n, double c, double s, double tx, double ty,
                                       const Window w, const float* __restrict H,
                                       double* __restrict h) {
    const int cols = w.cols, outside = w.rows * w.cols;
    const double col_end = w.cols - 1, row_end = w.rows - 1;
    for (size_t i = 0; i < n; ++i) {
        const double x = c * qx[i] - s * qy[i] + tx;
        const double y = s * qx[i] + c * qy[i] + ty;
        const double col_f = w.col0 - y / w.cell, row_f = w.row0 - x / w.cell;
        const int in = (col_f >= 0.0) & (row_f >= 0.0) & (col_f < col_end) & (row_f < row_end);
        const double col = in * col_f, row = in * row_f;
        const int c0 = static_cast<int>(col), r0 = static_cast<int>(row);
        const int k = in * (r0 * cols + c0) + (1 - in) * outside;
        const double a = col - c0, b = row - r0;
        h[i] = (1 - a) * (1 - b) * H[k] + a * (1 - b) * H[k + 1] + (1 - a) * b * H[k + cols] +
               a * b * H[k + cols + 1];
    }
}

}  // namespace

void HeightField::SampleHeights(const double* qx, const double* qy, size_t n, double c, double s,
                                double tx, double ty, double* h) const {
    if (!BatchPoseOk(c, s, tx, ty)) {  // point by point, as Sample
        for (size_t i = 0; i < n; ++i) {
            const Eigen::Vector2d p(c * qx[i] - s * qy[i] + tx, s * qx[i] + c * qy[i] + ty);
            if (!Sample(p, h[i])) h[i] = std::numeric_limits<double>::quiet_NaN();
        }
        return;
    }
    SampleHeightLoop(qx, qy, n, c, s, tx, ty, {col0_, row0_, cell_, heights_.cols, heights_.rows},
                     sample_h_.data(), h);
}

void HeightField::SampleWithGradients(const double* qx, const double* qy, size_t n, double c,
                                      double s, double tx, double ty, double* px, double* py,
                                      float* h, float* gx, float* gy) const {
    // A pose the loop cannot take samples nothing.
    if (grad_h_.empty() || !BatchPoseOk(c, s, tx, ty)) {
        for (size_t i = 0; i < n; ++i) {
            px[i] = c * qx[i] - s * qy[i] + tx;
            py[i] = s * qx[i] + c * qy[i] + ty;
            h[i] = std::numeric_limits<float>::quiet_NaN();
        }
        return;
    }
    SampleGradientLoop(qx, qy, n, c, s, tx, ty, {col0_, row0_, cell_, heights_.cols, heights_.rows},
                       grad_h_.data(), grad_x_.data(), grad_y_.data(), px, py, h, gx, gy);
}

cv::Mat HeightField::ZeroMeanHeights() const {
    const double mean = cv::mean(heights_, valid_)[0];
    cv::Mat out = heights_ - mean;
    out.setTo(0, valid_ == 0);
    return out;
}

}  // namespace coral
