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

PreparedSample Augment(const PreparedSample& s, const AugmentConfig& c, std::mt19937_64& rng) {
    if (!c.enabled) return s;
    std::uniform_real_distribution<double> u(0.0, 1.0);
    PreparedSample out = s;
    if (c.crop_min_scale < 1.0) {
        const double scale = c.crop_min_scale + (1.0 - c.crop_min_scale) * u(rng);
        const double w = scale * s.image_rgb.cols, h = scale * s.image_rgb.rows;
        out = CropSample(s, u(rng) * (s.image_rgb.cols - w), u(rng) * (s.image_rgb.rows - h), w, h);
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
