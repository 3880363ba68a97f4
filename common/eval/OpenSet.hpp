#pragma once
// Open-set decision: is the best match a revisit at all? Accept a query's top-1 when its
// descriptor distance is at most a threshold; precision = correct accepted / accepted,
// recall = correct accepted / queries that have a true place (loop-closure convention).
// Calibration picks the threshold at a target precision (99%) and fits a logistic map from
// distance to confidence (docs/eval.md):
//   confidence(d) = 1 / (1 + exp(-(confidence_scale * (accept_distance - d) + confidence_offset)))
// fitted by maximum likelihood to P(top-1 correct | d); confidence_offset is the log-odds at
// d = accept_distance.
#include <vector>

#include "common/eval/Recall.hpp"

namespace coral {

struct PrPoint {
    double threshold = 0.0;  // accept top-1 distances <= threshold
    double precision = 1.0;
    double recall = 0.0;
};

struct OpenSetResult {
    std::vector<PrPoint> curve;  // one point per distinct top-1 distance, ascending
    double max_f1 = 0.0;
    double max_f1_threshold = 0.0;
    bool reaches_target = false;  // some threshold reaches target precision with recall > 0
    double target_precision = 0.99;
    double distance_at_target = 0.0;  // largest threshold whose precision >= target
    double recall_at_target = 0.0;
    int num_queries = 0;
    int num_with_positive = 0;
};

OpenSetResult ComputeOpenSet(const std::vector<OpenSetSample>& samples,
                             double target_precision = 0.99);

struct Calibration {
    bool valid = false;
    double accept_distance = 0.0;
    double confidence_scale = 0.0;   // [1 / distance unit], > 0
    double confidence_offset = 0.0;  // log-odds of a correct match at accept_distance
};

// accept_distance = distance at target precision (falls back to the max-F1 threshold when the
// target is never reached); the logistic is fitted over every sample.
Calibration Calibrate(const std::vector<OpenSetSample>& samples, double target_precision = 0.99);

// confidence in 0..1 of a match at this distance (0.5 at accept_distance when offset is 0).
double MatchConfidence(double distance, double accept_distance, double confidence_scale,
                       double confidence_offset = 0.0);

// Reduces the curve to at most max_points for JSON output (keeps both ends).
std::vector<PrPoint> Decimate(const std::vector<PrPoint>& curve, size_t max_points);

}  // namespace coral
