#include "common/eval/OpenSet.hpp"

#include <algorithm>
#include <cmath>

namespace coral {

OpenSetResult ComputeOpenSet(const std::vector<OpenSetSample>& samples, double target_precision) {
    OpenSetResult r;
    r.target_precision = target_precision;
    r.num_queries = static_cast<int>(samples.size());
    for (const auto& s : samples) r.num_with_positive += s.has_positive;
    std::vector<OpenSetSample> sorted = samples;
    std::sort(sorted.begin(), sorted.end(), [](const OpenSetSample& a, const OpenSetSample& b) {
        return a.top1_distance < b.top1_distance;
    });
    int tp = 0, accepted = 0;
    for (size_t i = 0; i < sorted.size(); ++i) {
        ++accepted;
        tp += sorted[i].top1_correct;
        // Equal distances are accepted together: one curve point per distinct threshold.
        if (i + 1 < sorted.size() && sorted[i + 1].top1_distance == sorted[i].top1_distance)
            continue;
        PrPoint p;
        p.threshold = sorted[i].top1_distance;
        p.precision = double(tp) / accepted;
        p.recall = r.num_with_positive > 0 ? double(tp) / r.num_with_positive : 0.0;
        r.curve.push_back(p);
        const double f1 =
            p.precision + p.recall > 0 ? 2 * p.precision * p.recall / (p.precision + p.recall) : 0;
        if (f1 > r.max_f1) {
            r.max_f1 = f1;
            r.max_f1_threshold = p.threshold;
        }
        if (p.precision >= target_precision && p.recall > 0) {
            r.reaches_target = true;
            r.distance_at_target = p.threshold;
            r.recall_at_target = p.recall;
        }
    }
    return r;
}

namespace {

double Sigmoid(double z) { return 1.0 / (1.0 + std::exp(-z)); }

struct Logistic {
    double slope = 1e-6, centre = 0.0;
};

// Maximum likelihood P(correct | d) = sigmoid(k (c - d)) over slope k and centre c, by Newton's
// method on the concave log-likelihood in (a, b) = (k (c - m) / sd, -k sd) with distances
// standardised (m, sd); a small ridge keeps perfectly separable data finite. When closer matches
// are not more often right (k <= 0) the slope is 1e-6 and the centre `fallback`.
Logistic FitLogistic(const std::vector<OpenSetSample>& s, double fallback) {
    Logistic out;
    out.centre = fallback;
    if (s.size() < 2) return out;
    double m = 0, sd = 0;
    for (const auto& x : s) m += x.top1_distance;
    m /= s.size();
    for (const auto& x : s) sd += (x.top1_distance - m) * (x.top1_distance - m);
    sd = std::sqrt(sd / s.size());
    if (!(sd > 1e-12)) return out;
    const double ridge = 1e-4 * s.size();
    double a = 0, b = 0;  // P = sigmoid(a + b z), z = (d - m) / sd
    for (int it = 0; it < 100; ++it) {
        double ga = -ridge * a, gb = -ridge * b, haa = -ridge, hab = 0, hbb = -ridge;
        for (const auto& x : s) {
            const double z = (x.top1_distance - m) / sd;
            const double p = Sigmoid(a + b * z);
            const double r = (x.top1_correct ? 1.0 : 0.0) - p;
            const double w = p * (1 - p);
            ga += r;
            gb += r * z;
            haa -= w;
            hab -= w * z;
            hbb -= w * z * z;
        }
        const double det = haa * hbb - hab * hab;
        if (!(det > 0)) break;
        const double da = -(hbb * ga - hab * gb) / det;
        const double db = -(haa * gb - hab * ga) / det;
        a += da;
        b += db;
        if (std::abs(da) + std::abs(db) < 1e-10) break;
    }
    if (!(b < 0)) return out;
    out.slope = std::max(-b / sd, 1e-6);
    out.centre = m - a * sd / b;
    return out;
}

}  // namespace

Calibration Calibrate(const std::vector<OpenSetSample>& samples, double target_precision) {
    Calibration c;
    const OpenSetResult r = ComputeOpenSet(samples, target_precision);
    if (samples.size() < 2 || r.max_f1 <= 0) return c;
    c.reached_target = r.reaches_target;
    c.accept_distance = r.reaches_target ? r.distance_at_target : r.max_f1_threshold;
    for (const PrPoint& p : r.curve)
        if (p.threshold == c.accept_distance) {
            c.precision_at_accept = p.precision;
            c.recall_at_accept = p.recall;
        }
    const Logistic fit = FitLogistic(samples, c.accept_distance);
    c.confidence_scale = fit.slope;
    c.confidence_centre = fit.centre;
    c.valid = c.accept_distance > 0 && c.confidence_scale > 0;
    return c;
}

double MatchConfidence(double distance, double confidence_centre, double confidence_scale) {
    return Sigmoid(confidence_scale * (confidence_centre - distance));
}

double CalibrationLogLikelihood(const std::vector<OpenSetSample>& samples, double confidence_centre,
                                double confidence_scale) {
    double ll = 0;
    for (const auto& x : samples) {
        const double p = MatchConfidence(x.top1_distance, confidence_centre, confidence_scale);
        ll += std::log(std::max(x.top1_correct ? p : 1 - p, 1e-300));
    }
    return samples.empty() ? 0 : ll / samples.size();
}

std::vector<PrPoint> Decimate(const std::vector<PrPoint>& curve, size_t max_points) {
    if (curve.size() <= max_points || max_points < 2) return curve;
    std::vector<PrPoint> out;
    for (size_t i = 0; i < max_points; ++i)
        out.push_back(curve[i * (curve.size() - 1) / (max_points - 1)]);
    return out;
}

}  // namespace coral
