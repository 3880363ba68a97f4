#include "server/PlaceVerifier.hpp"

#include <algorithm>
#include <chrono>

#include "common/registration/PlaceGeometry.hpp"

namespace coral::server {

float VerifyMatches(const VerifyConfig& config, const GeometryWindow& window,
                    const PlaceStore& places, const PlaceObservation& observation,
                    std::vector<MatchResult>& matches) {
    const auto start = std::chrono::steady_clock::now();
    const size_t n = std::min(matches.size(), static_cast<size_t>(std::max(config.verify_k, 0)));
    const ElevationImage* query = ImageForSampling(observation, window.sampling);
    if (n == 0 || !query || !CheckRegistrable(*query, "query").ok()) return 0.f;
    const QueryFields query_fields(*query, config.registration);  // once for all candidates
    std::vector<std::pair<int, MatchResult>> ranked(n);           // (RankTier, match)
    int verified = 0;
    for (size_t i = 0; i < n; ++i) {
        ranked[i].second = matches[i];
        if (EnoughVerified(verified, config.stop_after_verified)) continue;
        MatchResult& m = ranked[i].second;
        if (m.place_id < 0 || m.place_id >= static_cast<int>(places.size())) continue;
        const Place& place = places[m.place_id];
        Result<ElevationImage> stored =
            DecodePlaceGeometry(place.geometry, window, place.T_world_lidar);
        if (!stored.ok()) continue;  // no geometry (an older map) or another window: unverified
        const PlaceFields place_fields(*stored, config.registration);
        Result<RegistrationResult> r =
            RegisterElevation(place_fields, query_fields, config.registration);
        if (!r.ok() || !r->ok) continue;
        m.T_place_query = r->T_place_query;
        m.registration_score = static_cast<float>(RegistrationScore(*r));
        ranked[i].first = RankTier(*r, config.verification);
        m.verified = ranked[i].first == 2;
        if (m.verified) {
            ++verified;
            m.confidence = std::max(m.confidence, static_cast<float>(config.verified_confidence));
            m.accepted = true;
        }
    }
    std::stable_sort(ranked.begin(), ranked.end(), [](const auto& a, const auto& b) {
        return RanksBefore(a.first, a.second.registration_score, b.first,
                           b.second.registration_score);
    });
    for (size_t i = 0; i < n; ++i) matches[i] = std::move(ranked[i].second);
    return std::chrono::duration<float, std::milli>(std::chrono::steady_clock::now() - start)
        .count();
}

}  // namespace coral::server
