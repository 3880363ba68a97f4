#include "common/registration/PhaseCorrelation.hpp"

#include <cfloat>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <vector>

namespace coral {
namespace {

// The peak of a periodic correlation surface with its 5 x 5 weighted centroid, as a signed
// position (|shift| <= half the side) and the window's sum / (rows cols).
PhaseShift PeakOf(const cv::Mat& c) {
    cv::Point loc;
    cv::minMaxLoc(c, nullptr, nullptr, nullptr, &loc);
    const int rows = c.rows, cols = c.cols;
    double sum = 0, sx = 0, sy = 0;
    for (int dy = -2; dy <= 2; ++dy) {
        const float* row = c.ptr<float>((loc.y + dy + rows) % rows);
        for (int dx = -2; dx <= 2; ++dx) {
            const double v = row[(loc.x + dx + cols) % cols];
            sum += v;
            sx += v * dx;
            sy += v * dy;
        }
    }
    auto sign = [](int i, int n) { return i >= (n + 1) / 2 ? i - n : i; };
    PhaseShift p;
    p.shift = cv::Point2d(sign(loc.x, cols), sign(loc.y, rows));
    if (sum != 0) p.shift += cv::Point2d(sx / sum, sy / sum);
    p.response = sum / (static_cast<double>(rows) * cols);
    return p;
}

}  // namespace

const cv::Mat& HannWindow(int rows, int cols) {
    thread_local std::vector<cv::Mat> cache;
    for (const cv::Mat& h : cache)
        if (h.rows == rows && h.cols == cols) return h;
    cv::Mat h;
    cv::createHanningWindow(h, cv::Size(cols, rows), CV_32F);
    if (cache.size() >= 4) cache.erase(cache.begin());
    cache.push_back(h);
    return cache.back();
}

cv::Mat WindowedSpectrum(const cv::Mat& image) {
    cv::Mat windowed = image.mul(HannWindow(image.rows, image.cols)), spectrum;
    cv::dft(windowed, spectrum, cv::DFT_COMPLEX_OUTPUT);
    return spectrum;
}

PhaseShiftPair PhaseCorrelate(const cv::Mat& query, const cv::Mat& place) {
    CV_Assert(query.type() == CV_32FC2 && place.type() == CV_32FC2 && query.size() == place.size());
    // Q conj(P) for the query as it is; for its reflection q'(n) = q(N-1-n) the spectrum is
    // e^{2 pi i k/N} conj(Q), so Q' conj(P) = e^{2 pi i k/N} conj(Q P): the correlation of the
    // reflection is g(-n-1) with g the inverse of Q P (per axis). Both normalised by |Q||P|.
    cv::Mat direct(query.size(), CV_32FC2), mirrored(query.size(), CV_32FC2);
    const int n = query.rows * query.cols;
    const cv::Vec2f* q = query.ptr<cv::Vec2f>();
    const cv::Vec2f* p = place.ptr<cv::Vec2f>();
    cv::Vec2f* d = direct.ptr<cv::Vec2f>();
    cv::Vec2f* m = mirrored.ptr<cv::Vec2f>();
    for (int i = 0; i < n; ++i) {
        const float a = q[i][0], b = q[i][1], c = p[i][0], e = p[i][1];
        const float mag = std::sqrt((a * a + b * b) * (c * c + e * e));
        const float s = mag / (mag * mag + FLT_EPSILON);
        d[i] = {(a * c + b * e) * s, (b * c - a * e) * s};
        m[i] = {(a * c - b * e) * s, (a * e + b * c) * s};
    }
    cv::Mat cd, cm;
    cv::idft(direct, cd, cv::DFT_REAL_OUTPUT);
    cv::idft(mirrored, cm, cv::DFT_REAL_OUTPUT);
    PhaseShiftPair out;
    // The peak of Q conj(P) sits at -d (OpenCV's convention: place(u) = query(u - d)).
    out.as_is = PeakOf(cd);
    out.as_is.shift = -out.as_is.shift;
    // The reflection's peak n* = -g_peak - 1, so d = g_peak + 1.
    out.turned = PeakOf(cm);
    out.turned.shift += cv::Point2d(1, 1);
    return out;
}

}  // namespace coral
