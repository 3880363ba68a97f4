#include "common/registration/CoarseRegistration.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

namespace coral {
namespace {

// log(1 + |F|) of the windowed zero-mean heights, sampled on (radius, angle) with angles over
// [0, pi) of the window frame's frequency plane (rows = radii, cols = angles), each radius row
// made zero-mean and the whole unit-norm.
cv::Mat PolarSpectrum(const HeightField& field, const cv::Mat& hann, const CoarseOptions& o) {
    cv::Mat img = field.ZeroMeanHeights().mul(hann), spectrum;
    cv::dft(img, spectrum, cv::DFT_COMPLEX_OUTPUT);
    cv::Mat planes[2], mag;
    cv::split(spectrum, planes);
    cv::magnitude(planes[0], planes[1], mag);
    cv::log(mag + 1.0f, mag);
    const int rows = mag.rows, cols = mag.cols;
    // Frequency (fu, fv) in bins, either sign; bilinear over the periodic spectrum.
    auto at = [&](double fu, double fv) {
        double u = fu < 0 ? fu + cols : fu, v = fv < 0 ? fv + rows : fv;
        const int u0 = static_cast<int>(std::floor(u)), v0 = static_cast<int>(std::floor(v));
        const double a = u - u0, b = v - v0;
        auto m = [&](int uu, int vv) {
            return static_cast<double>(
                mag.at<float>((vv % rows + rows) % rows, (uu % cols + cols) % cols));
        };
        return (1 - a) * (1 - b) * m(u0, v0) + a * (1 - b) * m(u0 + 1, v0) +
               (1 - a) * b * m(u0, v0 + 1) + a * b * m(u0 + 1, v0 + 1);
    };
    const double max_r = o.max_radius_share * std::min(rows, cols);
    const int radii = std::max(1, static_cast<int>(std::floor(max_r - o.min_radius)) + 1);
    cv::Mat polar(radii, o.angle_bins, CV_32F);
    for (int k = 0; k < radii; ++k) {
        const double rho = o.min_radius + k;
        for (int a = 0; a < o.angle_bins; ++a) {
            // Window-frame frequency direction phi: x (rows, downwards negative) and y (columns).
            const double phi = M_PI * a / o.angle_bins;
            const double fx = rho * std::cos(phi), fy = rho * std::sin(phi);
            // x = -(v - v0) s, y = -(u - u0) s: the spectrum's (fu, fv) ~ (fy, fx) up to sign (a
            // magnitude spectrum is symmetric under a sign flip); rho counts column-axis bins.
            polar.at<float>(k, a) = static_cast<float>(at(fy, fx * rows / cols));
        }
        cv::Mat row = polar.row(k);
        row -= cv::mean(row)[0];
    }
    const double n = cv::norm(polar);
    if (n > 0) polar /= n;
    return polar;
}

// Circular correlation c[s] = sum_a p[a + s] q[a] over all radius rows.
std::vector<double> AngularCorrelation(const cv::Mat& p, const cv::Mat& q) {
    cv::Mat fp, fq, prod;
    cv::dft(p, fp, cv::DFT_ROWS | cv::DFT_COMPLEX_OUTPUT);
    cv::dft(q, fq, cv::DFT_ROWS | cv::DFT_COMPLEX_OUTPUT);
    cv::mulSpectrums(fp, fq, prod, cv::DFT_ROWS, true);
    cv::Mat sum;
    cv::reduce(prod, sum, 0, cv::REDUCE_SUM, CV_32FC2);
    cv::Mat corr;
    cv::idft(sum, corr, cv::DFT_REAL_OUTPUT | cv::DFT_SCALE);
    std::vector<double> c(corr.cols);
    for (int s = 0; s < corr.cols; ++s) c[s] = corr.at<float>(0, s) * corr.cols;
    return c;
}

struct Peak {
    double bin;
    double value;
};

// The best local maxima of a circular sequence with parabolic sub-bin positions.
std::vector<Peak> CircularPeaks(const std::vector<double>& c, int count) {
    const int n = static_cast<int>(c.size());
    std::vector<Peak> peaks;
    for (int i = 0; i < n; ++i) {
        const double l = c[(i + n - 1) % n], m = c[i], r = c[(i + 1) % n];
        if (m < l || m <= r) continue;
        const double den = l - 2 * m + r;
        const double off = den < 0 ? 0.5 * (l - r) / den : 0.0;
        peaks.push_back({i + off, m});
    }
    std::sort(peaks.begin(), peaks.end(),
              [](const Peak& a, const Peak& b) { return a.value > b.value; });
    if (static_cast<int>(peaks.size()) > count) peaks.resize(count);
    return peaks;
}

}  // namespace

cv::Mat TurnedQuery(const HeightField& place, const HeightField& query, double yaw_rad) {
    const cv::Mat src = query.ZeroMeanHeights();
    cv::Mat map_x(place.rows(), place.cols(), CV_32F), map_y(place.rows(), place.cols(), CV_32F);
    const double c = std::cos(yaw_rad), s = std::sin(yaw_rad);
    for (int r = 0; r < place.rows(); ++r)
        for (int col = 0; col < place.cols(); ++col) {
            const Eigen::Vector2d p = place.CellCentre(r, col);
            const Eigen::Vector2d q(c * p.x() + s * p.y(), -s * p.x() + c * p.y());  // R^-1 p
            const Eigen::Vector2d cell = query.ToCell(q);
            map_x.at<float>(r, col) = static_cast<float>(cell.x());
            map_y.at<float>(r, col) = static_cast<float>(cell.y());
        }
    cv::Mat out;
    cv::remap(src, out, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));
    return out;
}

std::vector<CoarseCandidate> CoarseRegister(const HeightField& place, const HeightField& query,
                                            const CoarseOptions& o) {
    cv::Mat hann;
    cv::createHanningWindow(hann, cv::Size(place.cols(), place.rows()), CV_32F);
    const cv::Mat sp = PolarSpectrum(place, hann, o), sq = PolarSpectrum(query, hann, o);
    const std::vector<double> corr = AngularCorrelation(sp, sq);
    const cv::Mat target = place.ZeroMeanHeights();
    const double s = place.cell_size_m();
    std::vector<CoarseCandidate> out;
    for (const Peak& peak : CircularPeaks(corr, o.yaw_peaks)) {
        for (int half = 0; half < 2; ++half) {
            const double yaw = WrapAngle(M_PI * peak.bin / o.angle_bins + half * M_PI);
            const cv::Mat turned = TurnedQuery(place, query, yaw);
            double response = 0.0;
            // place(u) = turned(u - d): the place is the turned query shifted by d cells.
            const cv::Point2d d = cv::phaseCorrelate(turned, target, hann, &response);
            CoarseCandidate cand;
            cand.pose.yaw_rad = yaw;
            cand.pose.t = Eigen::Vector2d(-d.y * s, -d.x * s);  // x = -(row) s, y = -(col) s
            cand.response = response;
            cand.yaw_score = peak.value;
            out.push_back(cand);
        }
    }
    std::sort(out.begin(), out.end(), [](const CoarseCandidate& a, const CoarseCandidate& b) {
        return a.response > b.response;
    });
    return out;
}

}  // namespace coral
