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

// Logistic regression P(correct | d) = sigmoid(a + b d) by Newton's method (2 parameters), with a
// tiny ridge so that perfectly separable data stays finite.
void FitLogistic(const std::vector<OpenSetSample>& s, double& a, double& b) {
    double mean = 0, var = 0;
    for (const auto& x : s) mean += x.top1_distance;
    mean /= std::max<size_t>(s.size(), 1);
    for (const auto& x : s) var += (x.top1_distance - mean) * (x.top1_distance - mean);
    const double sd = std::sqrt(var / std::max<size_t>(s.size(), 1)) + 1e-12;
    // Fit on standardised distances z = (d - mean) / sd, then map back.
    double a0 = 0, b0 = 0;
    const double ridge = 1e-3;
    for (int it = 0; it < 50; ++it) {
        double g0 = -ridge * a0, g1 = -ridge * b0, h00 = ridge, h01 = 0, h11 = ridge;
        for (const auto& x : s) {
            const double z = (x.top1_distance - mean) / sd;
            const double p = Sigmoid(a0 + b0 * z);
            const double e = (x.top1_correct ? 1.0 : 0.0) - p;
            const double w = p * (1 - p);
            g0 += e;
            g1 += e * z;
            h00 += w;
            h01 += w * z;
            h11 += w * z * z;
        }
        const double det = h00 * h11 - h01 * h01;
        if (std::abs(det) < 1e-18) break;
        const double da = (h11 * g0 - h01 * g1) / det, db = (h00 * g1 - h01 * g0) / det;
        a0 += da;
        b0 += db;
        if (std::abs(da) + std::abs(db) < 1e-9) break;
    }
    b = b0 / sd;
    a = a0 - b0 * mean / sd;
}

}  // namespace

Calibration Calibrate(const std::vector<OpenSetSample>& samples, double target_precision) {
    Calibration c;
    const OpenSetResult r = ComputeOpenSet(samples, target_precision);
    if (samples.size() < 2 || r.max_f1 <= 0) return c;
    c.accept_distance = r.reaches_target ? r.distance_at_target : r.max_f1_threshold;
    double a = 0, b = 0;
    FitLogistic(samples, a, b);
    if (!(b < 0)) {
        // Confidence does not fall with distance (degenerate data): a steep step at the threshold.
        c.confidence_scale = 10.0 / std::max(c.accept_distance, 1e-6);
        c.confidence_offset = 0.0;
    } else {
        c.confidence_scale = -b;
        c.confidence_offset = a + b * c.accept_distance;
    }
    c.valid = c.accept_distance > 0;
    return c;
}

double MatchConfidence(double distance, double accept_distance, double confidence_scale,
                       double confidence_offset) {
    return Sigmoid(confidence_scale * (accept_distance - distance) + confidence_offset);
}

std::vector<PrPoint> Decimate(const std::vector<PrPoint>& curve, size_t max_points) {
    if (curve.size() <= max_points || max_points < 2) return curve;
    std::vector<PrPoint> out;
    for (size_t i = 0; i < max_points; ++i)
        out.push_back(curve[i * (curve.size() - 1) / (max_points - 1)]);
    return out;
}

}  // namespace coral
