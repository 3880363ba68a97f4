#pragma once
// Geometric verification of a query's best matches (issue 14): each of the first verify_k
// matches whose place stores geometry (map format 2 on) is registered against the query's
// geometry image (common/registration); the match gets T_place_query, `verified` and its
// registration score; verified matches move first, then plausible ones (RankTier), each best
// score first (the rest keep their descriptor order). Places without geometry stay unverified
// with T_place_query = identity.
#include <vector>

#include "common/elevation/Observation.hpp"
#include "common/map/PlaceMap.hpp"
#include "common/map/PlaceStore.hpp"
#include "common/registration/Verification.hpp"
#include "server/Jobs.hpp"

namespace coral::server {

struct VerifyConfig {
    int verify_k = 5;  // 0 = no verification (T_place_query identity, verified false)
    // Registration, in descriptor order, stops once this many are verified; the matches after
    // stay unregistered (identity, not verified). 0 = all verify_k registered.
    int stop_after_verified = 1;
    RegistrationOptions registration;
    VerificationConfig verification;
    double verified_confidence = 0.95;  // a verified match's confidence is at least this
};

// Returns the milliseconds spent (the reply's verify_ms).
// The query's image is the observation's one sampled as the map's geometry (ImageForSampling);
// `window` is the map's geometry window and `places` its places.
float VerifyMatches(const VerifyConfig& config, const GeometryWindow& window,
                    const PlaceStore& places, const PlaceObservation& query,
                    std::vector<MatchResult>& matches);

}  // namespace coral::server
