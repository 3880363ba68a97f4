#include "common/registration/Verification.hpp"

#include <algorithm>
#include <cmath>

namespace coral {

Status VerificationConfig::Validate() const {
    auto share = [](double v) { return v >= 0.0 && v <= 1.0; };
    if (!share(min_overlap) || !share(min_inlier_share) || !share(min_conditioning) ||
        !share(min_score))
        return Status::BadInput(
            "verification: min_overlap, min_inlier_share, min_conditioning and min_score must be "
            "in [0, 1]");
    if (!(max_coarse_shift_m > 0) || !(max_coarse_turn_deg > 0))
        return Status::BadInput(
            "verification: max_coarse_shift_m and max_coarse_turn_deg must be > 0");
    return Status::Ok();
}

double RegistrationScore(const RegistrationResult& r) {
    return r.ok ? std::clamp(r.coarse.response, 0.0, 1.0) * r.refine.overlap * r.refine.inlier_share
                : 0.0;
}

bool Verified(const RegistrationResult& r, const VerificationConfig& c) {
    return r.ok && r.refine.overlap >= c.min_overlap &&
           r.refine.inlier_share >= c.min_inlier_share &&
           r.refine.translation_conditioning >= c.min_conditioning &&
           r.coarse_shift_m <= c.max_coarse_shift_m &&
           r.coarse_turn_rad <= c.max_coarse_turn_deg * M_PI / 180.0 &&
           RegistrationScore(r) >= c.min_score;
}

int RankTier(const RegistrationResult& r, const VerificationConfig& c) {
    if (Verified(r, c)) return 2;
    VerificationConfig gates = c;
    gates.min_score = 0.0;
    return Verified(r, gates) ? 1 : 0;
}

}  // namespace coral
