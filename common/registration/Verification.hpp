#pragma once
// The yes/no on a registration (issue 14 item 4): do the two windows really overlap at the
// estimated pose? From unit-free signals of the refined fit: the share of the query's cells that
// land on the place's, the share of those whose heights agree, how well the fit constrains both
// horizontal directions (a corridor does not), and how far refinement moved from the coarse
// estimate (a wrong coarse peak is dragged far or turned).
#include "common/registration/Registration.hpp"

namespace coral {

struct VerificationConfig {
    double min_overlap = 0.5;          // of the query's valid cells
    double min_inlier_share = 0.7;     // of the overlap, |height residual| <= refine.inlier_m
    double min_conditioning = 0.02;    // smallest / largest eigenvalue of the x/y information
    double max_coarse_shift_m = 3.0;   // refined vs coarse translation
    double max_coarse_turn_deg = 5.0;  // refined vs coarse yaw

    Status Validate() const;
};

// overlap x inlier share (0..1): the ranking key among candidates.
double RegistrationScore(const RegistrationResult& r);

// True only when every signal holds.
bool Verified(const RegistrationResult& r, const VerificationConfig& config);

// The re-ranking order of candidates (a strict weak order for a stable sort): verified ones
// first, by score; unverified ones keep their order among themselves.
inline bool RanksBefore(bool verified_a, double score_a, bool verified_b, double score_b) {
    if (verified_a != verified_b) return verified_a;
    return verified_a && score_a > score_b;
}

}  // namespace coral
