#pragma once
// The yes/no on a registration (issue 14 item 4): do the two windows really overlap at the
// estimated pose? From unit-free signals of the fit: the share of the query's cells that land on
// the place's, the share of those whose heights agree, the sharpness of the coarse
// phase-correlation peak, how well the fit constrains both horizontal directions (a corridor does
// not), and how far refinement moved from the coarse estimate (a wrong coarse peak is dragged far
// or turned). Their product score is what the calibration thresholds.
#include "common/registration/Registration.hpp"

namespace coral {

struct VerificationConfig {
    double min_overlap = 0.5;          // of the query's valid cells
    double min_inlier_share = 0.7;     // of the overlap, |height residual| <= refine.inlier_m
    double min_conditioning = 0.02;    // smallest / largest eigenvalue of the x/y information
    double max_coarse_shift_m = 1.25;  // refined vs coarse translation
    double max_coarse_turn_deg = 5.0;  // refined vs coarse yaw
    // Least RegistrationScore; 0 = not used. Calibrated by
    // `coral eval --calibrate --verify-k K` (CalibrateVerification) into the model file.
    double min_score = 0.0;

    Status Validate() const;
};

// Phase-correlation peak x overlap x inlier share (0..1), 0 when not registered: the ranking
// key among verified candidates and the calibrated signal. On the kitti-protocol tours of
// docs/eval.md it keeps recall 0.87 at verified precision 0.995 where overlap x inlier share
// alone keeps 0.51.
double RegistrationScore(const RegistrationResult& r);

// True only when every signal holds.
bool Verified(const RegistrationResult& r, const VerificationConfig& config);

// A candidate's re-ranking tier: 2 verified, 1 plausible (every threshold but min_score holds:
// the registration converged where it should, but the calibrated score is not reached), 0 not
// registered or failing a threshold.
int RankTier(const RegistrationResult& r, const VerificationConfig& config);

// The re-ranking order of candidates (a strict weak order for a stable sort): higher tiers
// first, by score within tiers 2 and 1; tier-0 candidates keep their order among themselves.
// Ranking plausible registrations above the rest lifts true places the descriptor ranked second
// without claiming them: only tier 2 is `verified`.
inline bool RanksBefore(int tier_a, double score_a, int tier_b, double score_b) {
    if (tier_a != tier_b) return tier_a > tier_b;
    return tier_a > 0 && score_a > score_b;
}

// The stop rule of re-ranking by registration, shared by the server
// (verification.stop_after_verified) and `coral eval --stop-after-verified` so that the two
// cannot drift apart: candidates are registered in descriptor order until this many are
// verified; 0 registers all verify_k.
inline bool EnoughVerified(int verified, int stop_after_verified) {
    return stop_after_verified > 0 && verified >= stop_after_verified;
}

}  // namespace coral
