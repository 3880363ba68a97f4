#pragma once
// Heights of an elevation image (from its grey image: clamped to the window's height range and
// quantised, as map places store it) as a function of window-frame x, y (metres), for registration:
// bilinear samples that exist only where all four surrounding cells are valid, and the
// metric gradient by central differences of those samples.
#include <Eigen/Core>
#include <cmath>
#include <opencv2/core.hpp>
#include <vector>

#include "common/core/FastFloor.hpp"
#include "common/elevation/ElevationImage.hpp"

namespace coral {

class HeightField {
  public:
    // smooth_cells > 0: Gaussian blur of that sigma (cells) over the valid cells first (a
    // normalised convolution, so the border of the valid area is not pulled towards 0).
    // gradients false: no per-cell gradients (SampleWithGradient then always fails); for fields
    // that are only sampled or correlated.
    HeightField(const ElevationImage& image, double smooth_cells = 0.0, bool gradients = true);

    // Height [m] at window-frame (x, y); false where a surrounding cell is invalid or outside.
    bool Sample(const Eigen::Vector2d& p, double& out) const;
    // Height and d height / d(x, y) [m/m], bilinear over per-cell central differences (one
    // lookup of the four surrounding cells; false unless all four have both neighbours).
    bool SampleWithGradient(const Eigen::Vector2d& p, double& out, Eigen::Vector2d& grad) const;
    // The same for n points at once, each first turned and moved: p_i = R(c, s) q_i + t, with
    // R = [c -s; s c]. Writes p_i (px, py) and the sample (h NaN where SampleWithGradient fails),
    // bit for bit what SampleWithGradient gives; branch-free so that the loop vectorises (the
    // refinement's Gauss-Newton passes call it for all query cells of a pass).
    void SampleWithGradients(const double* qx, const double* qy, size_t n, double c, double s,
                             double tx, double ty, double* px, double* py, float* h, float* gx,
                             float* gy) const;

    // Sample for n points at once, each first turned and moved as above: h_i is what Sample
    // gives at p_i, bit for bit, or NaN where it fails (the refinement's overlap and median
    // passes over all query cells).
    void SampleHeights(const double* qx, const double* qy, size_t n, double c, double s, double tx,
                       double ty, double* h) const;

    // Window-frame x, y of cell (r, c) and back to fractional cell coordinates (column, row).
    Eigen::Vector2d CellCentre(int r, int c) const;
    Eigen::Vector2d ToCell(const Eigen::Vector2d& p) const {
        return {col0_ - p.y() / cell_, row0_ - p.x() / cell_};
    }

    int rows() const { return heights_.rows; }
    int cols() const { return heights_.cols; }
    double cell_size_m() const { return cell_; }
    bool valid(int r, int c) const { return valid_.at<uint8_t>(r, c) != 0; }
    float height(int r, int c) const { return heights_.at<float>(r, c); }
    // Mean-free heights with 0 where invalid (for spectra and phase correlation).
    cv::Mat ZeroMeanHeights() const;

  private:
    bool Inside(const Eigen::Vector2d& cr) const;  // fractional (column, row) has 4 neighbours
    void MakeGradients();

    cv::Mat heights_;  // CV_32F, 0 where invalid
    cv::Mat valid_;    // CV_8U 0/1
    // Row-major, for SampleWithGradient(s): height [m] (NaN unless the cell and its four
    // neighbours are valid) and its metric gradient [m/m] (0 there).
    std::vector<float> grad_h_, grad_x_, grad_y_;
    // Row-major heights, NaN where invalid, then cols + 2 NaN (where SampleHeights' loop reads
    // for a point outside), for SampleHeights.
    std::vector<float> sample_h_;
    ElevationImageConfig config_;
    double cell_ = 1.0;
    double row0_ = 0.0, col0_ = 0.0;  // fractional cell (row, column) of the window origin
};

// Inline: the refinement's inner loops call these for every query cell of every iteration.
// The bounds are tested on the fractional cell first (c0 >= 0 and c0 + 1 < cols is x in
// [0, cols - 1)), so that a point far outside (or not finite) never reaches the integer cast.
inline bool HeightField::Inside(const Eigen::Vector2d& cr) const {
    return cr.x() >= 0.0 && cr.y() >= 0.0 && cr.x() < heights_.cols - 1 &&
           cr.y() < heights_.rows - 1;
}

inline bool HeightField::Sample(const Eigen::Vector2d& p, double& out) const {
    const Eigen::Vector2d cr = ToCell(p);
    if (!Inside(cr)) return false;
    const int c0 = FloorTo(cr.x()), r0 = FloorTo(cr.y());
    if (!valid(r0, c0) || !valid(r0, c0 + 1) || !valid(r0 + 1, c0) || !valid(r0 + 1, c0 + 1))
        return false;
    const double a = cr.x() - c0, b = cr.y() - r0;
    out = (1 - a) * (1 - b) * height(r0, c0) + a * (1 - b) * height(r0, c0 + 1) +
          (1 - a) * b * height(r0 + 1, c0) + a * b * height(r0 + 1, c0 + 1);
    return true;
}

inline bool HeightField::SampleWithGradient(const Eigen::Vector2d& p, double& h,
                                            Eigen::Vector2d& grad) const {
    const Eigen::Vector2d cr = ToCell(p);
    if (grad_h_.empty() || !Inside(cr)) return false;
    const int c0 = FloorTo(cr.x()), r0 = FloorTo(cr.y());
    const int cols = heights_.cols;
    const size_t k = static_cast<size_t>(r0) * cols + c0;
    const float* a = &grad_h_[k];
    if (std::isnan(a[0]) || std::isnan(a[1]) || std::isnan(a[cols]) || std::isnan(a[cols + 1]))
        return false;
    const float u = static_cast<float>(cr.x() - c0), v = static_cast<float>(cr.y() - r0);
    const float w00 = (1 - u) * (1 - v), w01 = u * (1 - v), w10 = (1 - u) * v, w11 = u * v;
    const float* x = &grad_x_[k];
    const float* y = &grad_y_[k];
    h = w00 * a[0] + w01 * a[1] + w10 * a[cols] + w11 * a[cols + 1];
    grad = {w00 * x[0] + w01 * x[1] + w10 * x[cols] + w11 * x[cols + 1],
            w00 * y[0] + w01 * y[1] + w10 * y[cols] + w11 * y[cols + 1]};
    return true;
}

}  // namespace coral
