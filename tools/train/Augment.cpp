#include "tools/train/Augment.hpp"

#include <opencv2/imgproc.hpp>

#include <cmath>

namespace coral::train {

PreparedSample CropSample(const PreparedSample& s, double x0, double y0, double w, double h) {
    PreparedSample out = s;
    out.image_rgb = cv::Mat();  // cv::Mat copies share pixels: never write into the cached sample
    const int W = s.image_rgb.cols, H = s.image_rgb.rows;
    // Crop, then resize back: output pixel centre c' samples c = x0 + s c' + (s - 1) / 2.
    const double sx_ = w / W, sy_ = h / H;
    cv::Mat A = (cv::Mat_<double>(2, 3) << 1.0 / sx_, 0, -(x0 + 0.5 * sx_ - 0.5) / sx_, 0,
                 1.0 / sy_, -(y0 + 0.5 * sy_ - 0.5) / sy_);
    cv::warpAffine(s.image_rgb, out.image_rgb, A, s.image_rgb.size(), cv::INTER_LINEAR,
                   cv::BORDER_REPLICATE);
    // Normalised coordinates (align_corners = false): x = 2u / W - 1 at pixel edge u.
    const double ax = 2.0 * x0 / W - 1.0, sx = w / W;
    const double ay = 2.0 * y0 / H - 1.0, sy = h / H;
    for (size_t c = 0; c < s.mask.size(); ++c) {
        float& gx = out.grid_xy[2 * c];
        float& gy = out.grid_xy[2 * c + 1];
        gx = static_cast<float>((gx - ax) / sx - 1.0);
        gy = static_cast<float>((gy - ay) / sy - 1.0);
        if (out.mask[c] && (std::abs(gx) > 1.f || std::abs(gy) > 1.f)) out.mask[c] = 0;
        if (!out.mask[c]) gx = gy = -2.f;
    }
    return out;
}

PreparedSample RotateStructure(const PreparedSample& s, double yaw_rad) {
    const int rows = s.elevation.rows, cols = s.elevation.cols;
    PreparedSample out = s;
    // A new buffer (assigning a MatExpr would write into the pixels shared with the cached sample).
    out.elevation = cv::Mat(rows, cols, CV_8UC1, cv::Scalar(0));
    const double cs = std::cos(yaw_rad), sn = std::sin(yaw_rad);
    const double r0 = 0.5 * rows, c0 = 0.5 * cols;
    for (int r = 0; r < rows; ++r) {
        for (int c = 0; c < cols; ++c) {
            // Inverse rotation of the output cell centre gives the source cell.
            const double dr = r + 0.5 - r0, dc = c + 0.5 - c0;
            const int sr = static_cast<int>(std::floor(r0 + cs * dr - sn * dc));
            const int sc = static_cast<int>(std::floor(c0 + sn * dr + cs * dc));
            const size_t o = static_cast<size_t>(r) * cols + c;
            if (sr < 0 || sr >= rows || sc < 0 || sc >= cols) {
                out.mask[o] = 0;
                out.grid_xy[2 * o] = out.grid_xy[2 * o + 1] = -2.f;
                continue;
            }
            const size_t i = static_cast<size_t>(sr) * cols + sc;
            out.elevation.at<uint8_t>(r, c) = s.elevation.at<uint8_t>(sr, sc);
            out.mask[o] = s.mask[i];
            out.grid_xy[2 * o] = s.grid_xy[2 * i];
            out.grid_xy[2 * o + 1] = s.grid_xy[2 * i + 1];
        }
    }
    return out;
}

PreparedSample Augment(const PreparedSample& s, const AugmentConfig& c, std::mt19937_64& rng) {
    if (!c.enabled) return s;
    std::uniform_real_distribution<double> u(0.0, 1.0);
    PreparedSample out = s;
    if (c.yaw_deg > 0) out = RotateStructure(s, (2 * u(rng) - 1) * c.yaw_deg * M_PI / 180.0);
    if (c.crop_min_scale < 1.0) {
        const double scale = c.crop_min_scale + (1.0 - c.crop_min_scale) * u(rng);
        const double w = scale * s.image_rgb.cols, h = scale * s.image_rgb.rows;
        out =
            CropSample(out, u(rng) * (s.image_rgb.cols - w), u(rng) * (s.image_rgb.rows - h), w, h);
    }
    const double brightness = 1.0 + c.brightness * (2 * u(rng) - 1);
    const double contrast = 1.0 + c.contrast * (2 * u(rng) - 1);
    const double saturation = 1.0 + c.saturation * (2 * u(rng) - 1);
    cv::Mat f;
    out.image_rgb.convertTo(f, CV_32FC3, brightness);
    cv::Mat grey;
    cv::cvtColor(f, grey, cv::COLOR_RGB2GRAY);
    const double mean = cv::mean(grey)[0];
    cv::Mat grey3;
    cv::cvtColor(grey, grey3, cv::COLOR_GRAY2RGB);
    f = grey3 + saturation * (f - grey3);               // saturation about the grey image
    f = mean + contrast * (f - cv::Scalar::all(mean));  // contrast about the mean
    cv::Mat jittered;
    f.convertTo(jittered, CV_8UC3);
    out.image_rgb = jittered;  // a new buffer: the cached sample stays untouched
    return out;
}

}  // namespace coral::train
