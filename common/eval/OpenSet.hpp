#pragma once
// Open-set decision: is the best match a revisit at all? Accept a query's top-1 when its
// descriptor distance is at most a threshold; precision = correct accepted / accepted,
// recall = correct accepted / queries that have a true place (loop-closure convention).
// Calibration picks the threshold at a target precision (99%) and maps distance to confidence
// with a logistic fitted by maximum likelihood to whether top-1 matches are correct
// (docs/eval.md):
//   confidence(d) = 1 / (1 + exp(-confidence_scale * (confidence_centre - d)))
// i.e. the estimated probability that a match at distance d is right. Accepted = d <=
// accept_distance (so accepted matches have confidence of about the target precision or more).
// These are the three numbers a model file stores (ModelInfo::accept_distance,
// confidence_scale, confidence_centre).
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
    bool reached_target = false;     // false: accept_distance is the max-F1 threshold instead
    double accept_distance = 0.0;    // descriptor distance
    double confidence_scale = 0.0;   // [1 / distance unit], > 0
    double confidence_centre = 0.0;  // distance of confidence 0.5
    double precision_at_accept = 0.0;
    double recall_at_accept = 0.0;
};

// accept_distance = distance at target precision (falls back to the max-F1 threshold when the
// target is never reached); slope and centre are fitted together over every sample (when
// closer matches are not more often right, the slope is 1e-6 and the centre accept_distance).
Calibration Calibrate(const std::vector<OpenSetSample>& samples, double target_precision = 0.99);

// Confidence in 0..1 of a match at this distance (0.5 at confidence_centre).
double MatchConfidence(double distance, double confidence_centre, double confidence_scale);

// Mean log-likelihood of the samples' correctness under MatchConfidence (what Calibrate maximises).
double CalibrationLogLikelihood(const std::vector<OpenSetSample>& samples, double confidence_centre,
                                double confidence_scale);

// Reduces the curve to at most max_points for JSON output (keeps both ends).
std::vector<PrPoint> Decimate(const std::vector<PrPoint>& curve, size_t max_points);

}  // namespace coral
