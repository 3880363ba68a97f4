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

// Maximum likelihood slope k of P(correct | d) = sigmoid(k (t - d)), by Newton's method on the
// concave 1-D log-likelihood; a tiny ridge keeps perfectly separable data finite.
double FitSlope(const std::vector<OpenSetSample>& s, double t) {
    double spread = 0;
    for (const auto& x : s) spread += std::abs(x.top1_distance - t);
    spread = std::max(spread / std::max<size_t>(s.size(), 1), 1e-9);
    const double ridge = 1e-4 * spread * spread * s.size();
    double k = 1.0 / spread;
    for (int it = 0; it < 100; ++it) {
        double g = -ridge * k, h = -ridge;
        for (const auto& x : s) {
            const double u = t - x.top1_distance;
            const double p = Sigmoid(k * u);
            g += ((x.top1_correct ? 1.0 : 0.0) - p) * u;
            h -= p * (1 - p) * u * u;
        }
        if (h >= 0) break;
        const double step = -g / h;
        k = std::max(k + step, 1e-6);
        if (std::abs(step) < 1e-9 * std::max(1.0, k)) break;
    }
    return k;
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
    c.confidence_scale = FitSlope(samples, c.accept_distance);
    c.valid = c.accept_distance > 0 && c.confidence_scale > 0;
    return c;
}

double MatchConfidence(double distance, double accept_distance, double confidence_scale) {
    return Sigmoid(confidence_scale * (accept_distance - distance));
}

double CalibrationLogLikelihood(const std::vector<OpenSetSample>& samples, double accept_distance,
                                double confidence_scale) {
    double ll = 0;
    for (const auto& x : samples) {
        const double p = MatchConfidence(x.top1_distance, accept_distance, confidence_scale);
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
