#include "common/registration/CoarseRegistration.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "common/core/FastFloor.hpp"
#include "common/registration/PhaseCorrelation.hpp"

namespace coral {
namespace {

// Bilinear taps of the polar grid into a rows x cols periodic spectrum: for polar cell
// (radius k, angle a), four flat indices and weights. Depends only on the geometry, so made once
// per window size and options (thread-local: no lock on the query path).
struct PolarTaps {
    int rows = 0, cols = 0, radii = 0, angles = 0;
    double min_radius = 0, max_share = 0;
    std::vector<int> index;     // 4 per polar cell
    std::vector<float> weight;  // 4 per polar cell
};

const PolarTaps& TapsFor(int rows, int cols, const CoarseOptions& o) {
    thread_local std::vector<PolarTaps> cache;
    for (const PolarTaps& t : cache)
        if (t.rows == rows && t.cols == cols && t.angles == o.angle_bins &&
            t.min_radius == o.min_radius && t.max_share == o.max_radius_share)
            return t;
    PolarTaps t;
    t.rows = rows;
    t.cols = cols;
    t.angles = o.angle_bins;
    t.min_radius = o.min_radius;
    t.max_share = o.max_radius_share;
    const double max_r = o.max_radius_share * std::min(rows, cols);
    t.radii = std::max(1, static_cast<int>(std::floor(max_r - o.min_radius)) + 1);
    auto wrap = [](int i, int n) { return (i % n + n) % n; };
    for (int k = 0; k < t.radii; ++k) {
        const double rho = o.min_radius + k;
        for (int a = 0; a < t.angles; ++a) {
            // Window-frame frequency direction phi: x (rows, downwards negative) and y (columns).
            // x = -(v - v0) s, y = -(u - u0) s: the spectrum's (fu, fv) ~ (fy, fx) up to sign (a
            // magnitude spectrum is symmetric under a sign flip); rho counts column-axis bins.
            const double phi = M_PI * a / t.angles;
            const double fu = rho * std::sin(phi), fv = rho * std::cos(phi) * rows / cols;
            const double u = fu < 0 ? fu + cols : fu, v = fv < 0 ? fv + rows : fv;
            const int u0 = FloorTo(u), v0 = FloorTo(v);
            const double du = u - u0, dv = v - v0;
            const int us[2] = {wrap(u0, cols), wrap(u0 + 1, cols)};
            const int vs[2] = {wrap(v0, rows), wrap(v0 + 1, rows)};
            for (int j = 0; j < 2; ++j)
                for (int i = 0; i < 2; ++i) {
                    t.index.push_back(vs[j] * cols + us[i]);
                    t.weight.push_back(static_cast<float>((i ? du : 1 - du) * (j ? dv : 1 - dv)));
                }
        }
    }
    if (cache.size() >= 4) cache.erase(cache.begin());
    cache.push_back(std::move(t));
    return cache.back();
}

// log(1 + |F|) of the windowed zero-mean heights, sampled on (radius, angle) with angles over
// [0, pi) of the window frame's frequency plane (rows = radii, cols = angles), each radius row
// made zero-mean and the whole unit-norm.
cv::Mat PolarSpectrum(const cv::Mat& spectrum, const CoarseOptions& o) {
    cv::Mat planes[2], mag;
    cv::split(spectrum, planes);
    cv::magnitude(planes[0], planes[1], mag);
    cv::log(mag + 1.0f, mag);
    const PolarTaps& taps = TapsFor(mag.rows, mag.cols, o);
    const float* m = mag.ptr<float>();
    cv::Mat polar(taps.radii, taps.angles, CV_32F);
    const int* idx = taps.index.data();
    const float* w = taps.weight.data();
    for (int k = 0; k < taps.radii; ++k) {
        float* row = polar.ptr<float>(k);
        double sum = 0;
        for (int a = 0; a < taps.angles; ++a, idx += 4, w += 4) {
            row[a] = w[0] * m[idx[0]] + w[1] * m[idx[1]] + w[2] * m[idx[2]] + w[3] * m[idx[3]];
            sum += row[a];
        }
        const float mean = static_cast<float>(sum / taps.angles);
        for (int a = 0; a < taps.angles; ++a) row[a] -= mean;
    }
    const double n = cv::norm(polar);
    if (n > 0) polar /= n;
    return polar;
}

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

// True when the window's origin is its centre, so that a half turn maps cell n to N-1-n.
bool Centred(const HeightField& f) {
    const Eigen::Vector2d c = f.ToCell(Eigen::Vector2d::Zero());
    return std::abs(c.x() - 0.5 * (f.cols() - 1)) < 1e-9 &&
           std::abs(c.y() - 0.5 * (f.rows() - 1)) < 1e-9;
}

}  // namespace

CoarseView::CoarseView(const HeightField& f, const CoarseOptions& o)
    : field(&f),
      zero_mean(f.ZeroMeanHeights()),
      spectrum(WindowedSpectrum(zero_mean)),
      polar(PolarSpectrum(spectrum, o)) {}

cv::Mat TurnedQuery(const CoarseView& place, const CoarseView& query, double yaw_rad) {
    // Place cell (col, row) -> window point p -> R^-1 p in the query window -> query cell: one
    // affine map, so one warpAffine.
    const HeightField& pf = *place.field;
    const HeightField& qf = *query.field;
    const Eigen::Vector2d o = pf.CellCentre(0, 0);
    const double s = pf.cell_size_m();
    Eigen::Matrix3d cell_to_p;  // (col, row, 1) -> (x, y, 1): x = o.x - row s, y = o.y - col s
    cell_to_p << 0, -s, o.x(), -s, 0, o.y(), 0, 0, 1;
    Eigen::Matrix3d rot = Eigen::Matrix3d::Identity();
    const double c = std::cos(yaw_rad), sn = std::sin(yaw_rad);
    rot.topLeftCorner<2, 2>() << c, sn, -sn, c;  // R^-1
    const Eigen::Vector2d q0 = qf.ToCell(Eigen::Vector2d::Zero());
    const double qs = qf.cell_size_m();
    Eigen::Matrix3d q_to_cell;  // (x, y, 1) -> (col, row, 1)
    q_to_cell << 0, -1 / qs, q0.x(), -1 / qs, 0, q0.y(), 0, 0, 1;
    const Eigen::Matrix3d M = q_to_cell * rot * cell_to_p;
    cv::Mat affine =
        (cv::Mat_<double>(2, 3) << M(0, 0), M(0, 1), M(0, 2), M(1, 0), M(1, 1), M(1, 2));
    cv::Mat out;
    cv::warpAffine(query.zero_mean, out, affine, cv::Size(pf.cols(), pf.rows()),
                   cv::INTER_LINEAR | cv::WARP_INVERSE_MAP, cv::BORDER_CONSTANT, cv::Scalar(0));
    return out;
}

std::vector<CoarseCandidate> CoarseRegister(const CoarseView& place, const CoarseView& query,
                                            const CoarseOptions& o) {
    const std::vector<double> corr = AngularCorrelation(place.polar, query.polar);
    const double s = place.field->cell_size_m();
    const bool centred = Centred(*place.field) && Centred(*query.field);
    std::vector<CoarseCandidate> out;
    auto add = [&](double yaw, const PhaseShift& shift, double yaw_score) {
        CoarseCandidate cand;
        cand.pose.yaw_rad = WrapAngle(yaw);
        // place(u) = turned(u - d): x = -(row) s, y = -(col) s.
        cand.pose.t = Eigen::Vector2d(-shift.shift.y * s, -shift.shift.x * s);
        cand.response = shift.response;
        cand.yaw_score = yaw_score;
        out.push_back(cand);
    };
    for (const Peak& peak : CircularPeaks(corr, o.yaw_peaks)) {
        const double yaw = M_PI * peak.bin / o.angle_bins;
        const PhaseShiftPair pair =
            PhaseCorrelate(WindowedSpectrum(TurnedQuery(place, query, yaw)), place.spectrum);
        add(yaw, pair.as_is, peak.value);
        // Turned a further 180 degrees: the reflection through the centre, from the same spectrum.
        add(yaw + M_PI,
            centred ? pair.turned
                    : PhaseCorrelate(WindowedSpectrum(TurnedQuery(place, query, yaw + M_PI)),
                                     place.spectrum)
                          .as_is,
            peak.value);
    }
    std::sort(out.begin(), out.end(), [](const CoarseCandidate& a, const CoarseCandidate& b) {
        return a.response > b.response;
    });
    return out;
}

}  // namespace coral
