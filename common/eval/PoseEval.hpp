#pragma once
// Relative-pose evaluation (issue 14 item 6): each query's top candidates registered against it
// (common/registration), verified ones ranked first by registration score, and for the new top-1
// the translation and yaw errors against the ground-truth relative pose, success (<= 2 m and
// <= 5 degrees, the LCDNet / BEVPlace++ convention) and the precision and recall of `verified`
// over all queries. Used by `coral eval --verify-k K` as a wrapper around the protocol's RankFn.
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "common/elevation/ElevationImage.hpp"
#include "common/eval/Protocol.hpp"
#include "common/registration/Verification.hpp"

namespace coral {

// One query's top-1 after re-ranking.
struct PoseOutcome {
    std::string direction;        // revisit: "same" / "reverse" (as per_revisit_direction), "none"
    bool has_true_place = false;  // the database holds a place within the radius
    bool true_place = false;      // the top-1 is one
    bool registered = false;
    bool verified = false;
    double translation_error_m = 0.0;  // |t_est - t_true| (3-D) [m]
    double horizontal_error_m = 0.0;   // of its x, y in the place's heading frame [m]
    double vertical_error_m = 0.0;     // |z_est - z_true| [m]
    double yaw_error_deg = 0.0;
    // The top-1's registration, for calibrating the verification (CalibrateVerification).
    RegistrationResult registration;
    double distance = 0.0;  // descriptor distance of the top-1
};

struct PoseSummary {
    int queries = 0;
    int true_top1 = 0;  // top-1 matches that are true places (the error statistics' sample)
    double translation_median_m = 0, translation_p95_m = 0;
    double horizontal_median_m = 0, horizontal_p95_m = 0;  // x, y only
    double vertical_median_m = 0;                          // z only
    double yaw_median_deg = 0, yaw_p95_deg = 0;
    double success_rate = 0;  // of true top-1: <= 2 m and <= 5 deg
    int verified = 0;
    double verified_precision = 0;  // verified top-1 that are true places
    double verified_recall = 0;     // of queries with a true place: verified true top-1
    // The errors of the verified true top-1 only: the poses a SLAM system would take.
    double verified_translation_median_m = 0, verified_translation_p95_m = 0;
    double verified_yaw_median_deg = 0, verified_yaw_p95_deg = 0;
};

PoseSummary SummarisePoses(const std::vector<PoseOutcome>& outcomes);

// The verification threshold a calibration picks (issue 14 item 4): min_score = the least
// registration score (RegistrationScore) at which the top-1 matches that pass the other
// thresholds of `base` are true places at least target_precision of the time, over all queries
// (queries without a true place included, as the verified precision counts them).
struct VerificationCalibration {
    double min_score = 0.0;
    bool reached_target = false;           // false: the max-F1 score instead (target never reached)
    int verified = 0;                      // top-1 matches verified at min_score
    double precision = 0.0, recall = 0.0;  // of them, on the calibration queries
};
VerificationCalibration CalibrateVerification(const std::vector<PoseOutcome>& outcomes,
                                              const VerificationConfig& base,
                                              double target_precision);
nlohmann::json VerificationCalibrationJson(const VerificationCalibration& c);

struct PoseEvalConfig {
    int verify_k = 3;             // candidates registered per query
    int stop_after_verified = 0;  // as the server's key: stop once this many verified (0 = all)
    RegistrationOptions registration;
    VerificationConfig verification;
    double positive_radius_m = 25.0;
};

// Wraps a RankFn: candidates re-ranked by verification, outcomes recorded (thread-safe to call
// from one protocol at a time). `elevation[i]` and `pose[i]` belong to items[i].
class PoseEvaluator {
  public:
    PoseEvaluator(const std::vector<EvalItem>& items, const std::vector<ElevationImage>& elevation,
                  const std::vector<Eigen::Isometry3d>& pose, PoseEvalConfig config);
    RankFn Wrap(RankFn rank);

    // One per (database, query) pair: the protocols rank a query more than once (per pair and
    // per revisit direction); registrations are cached, so each (place, query) is registered once.
    std::vector<PoseOutcome> outcomes() const;
    double ms_per_verification() const { return registrations_ ? ms_ / registrations_ : 0.0; }
    nlohmann::json Json() const;  // overall and per direction (docs/eval.md)

  private:
    const std::vector<EvalItem>& items_;
    const std::vector<ElevationImage>& elevation_;
    const std::vector<Eigen::Isometry3d>& pose_;
    PoseEvalConfig config_;
    struct Registered {
        RegistrationResult reg;
        bool verified = false;
        int tier = 0;  // RankTier
        double score = 0.0;
    };
    const Registered& RegisterPair(int place, int query,
                                   std::unique_ptr<QueryFields>& query_fields);
    std::map<std::pair<int, int>, Registered> cache_;      // (place item, query item)
    std::map<std::pair<int, int>, PoseOutcome> outcomes_;  // (first db item, query item)
    double ms_ = 0.0;
    long registrations_ = 0;
    long candidates_registered_ = 0;  // over the outcomes: what each query's answer cost
};

nlohmann::json PoseSummaryJson(const PoseSummary& s);

}  // namespace coral
