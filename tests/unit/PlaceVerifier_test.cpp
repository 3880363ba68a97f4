// PlaceVerifier (server): the best matches are registered against the query's elevation image;
// the true place is verified with the right relative pose and moves first, a place elsewhere is
// not verified, a place without stored geometry (an older map) stays unverified with identity.
#include "server/PlaceVerifier.hpp"

#include <gtest/gtest.h>

#include "common/registration/PlaceGeometry.hpp"
#include "tests/unit/ElevationTown.hpp"

namespace coral::server {
namespace {

using test::HandMade;
using test::Town;

Place WithGeometry(const ElevationImage& image, const Eigen::Isometry3d& pose) {
    Place p;
    p.descriptor = {1.f};
    p.T_world_lidar = pose;
    p.geometry = *EncodePlaceGeometry(image);
    return p;
}

TEST(PlaceVerifier, VerifiesTheTruePlaceAndMovesItFirst) {
    const testing::Scene town = Town(21), elsewhere = Town(22);
    const Eigen::Isometry3d at = testing::StreetPose(town, 0, 0, 0.4);
    const Eigen::Isometry3d query_pose = testing::StreetPose(town, 3.0, -1.0, 0.4 + M_PI - 0.1);
    PlaceMap map;
    map.descriptor_dim = 1;
    map.places.push_back(WithGeometry(HandMade(elsewhere, at), at));  // 0: another street
    map.places.push_back(WithGeometry(HandMade(town, at), at));       // 1: the true place
    Place old = map.places[1];
    old.geometry.clear();  // 2: the same place from a map without geometry
    map.places.push_back(old);
    map.geometry_window = WindowOf(HandMade(town, at).config);

    std::vector<MatchResult> matches(3);
    for (int i = 0; i < 3; ++i) {
        matches[i].place_id = i;
        matches[i].confidence = 0.2f;
    }
    VerifyConfig config;
    PlaceObservation query;
    query.geometry = HandMade(town, query_pose);  // the map's geometry is mean-sampled
    const float ms =
        VerifyMatches(config, map.geometry_window, PlaceStore(map.places), query, matches);
    EXPECT_GT(ms, 0.f);
    ASSERT_EQ(matches.size(), 3u);
    EXPECT_EQ(matches[0].place_id, 1);
    EXPECT_TRUE(matches[0].verified);
    EXPECT_TRUE(matches[0].accepted);
    EXPECT_GE(matches[0].confidence, 0.95f);
    const Eigen::Isometry3d truth = at.inverse() * query_pose;
    EXPECT_LT((matches[0].T_place_query.translation() - truth.translation()).norm(), 0.3);
    const Eigen::AngleAxisd err(matches[0].T_place_query.linear().transpose() * truth.linear());
    EXPECT_LT(err.angle() * 180 / M_PI, 1.0);
    // The other two keep their order, unverified; the one without geometry keeps identity.
    EXPECT_EQ(matches[1].place_id, 0);
    EXPECT_FALSE(matches[1].verified);
    EXPECT_EQ(matches[2].place_id, 2);
    EXPECT_FALSE(matches[2].verified);
    EXPECT_TRUE(matches[2].T_place_query.isApprox(Eigen::Isometry3d::Identity()));

    // verify_k 0: nothing registered.
    std::vector<MatchResult> plain(1);
    plain[0].place_id = 1;
    config.verify_k = 0;
    VerifyMatches(config, map.geometry_window, PlaceStore(map.places), query, plain);
    EXPECT_FALSE(plain[0].verified);
}

TEST(PlaceVerifier, StopsRegisteringOnceEnoughAreVerified) {
    const testing::Scene town = Town(21), elsewhere = Town(22);
    const Eigen::Isometry3d at = testing::StreetPose(town, 0, 0, 0.4);
    const Eigen::Isometry3d query_pose = testing::StreetPose(town, 2.0, 0.5, 0.45);
    PlaceMap map;
    map.descriptor_dim = 1;
    map.places.push_back(WithGeometry(HandMade(elsewhere, at), at));  // 0: another street
    map.places.push_back(WithGeometry(HandMade(town, at), at));       // 1, 2: the true place
    map.places.push_back(map.places[1]);
    map.geometry_window = WindowOf(HandMade(town, at).config);
    PlaceObservation query;
    query.geometry = HandMade(town, query_pose);
    auto verify = [&](int stop_after) {
        std::vector<MatchResult> matches(3);
        for (int i = 0; i < 3; ++i) matches[i].place_id = i;
        VerifyConfig config;
        config.stop_after_verified = stop_after;
        VerifyMatches(config, map.geometry_window, PlaceStore(map.places), query, matches);
        return matches;
    };
    // The default (1): the first verified match ends the registration; the one after it keeps
    // identity and is not verified, the unverified one before it goes behind the verified.
    std::vector<MatchResult> first = verify(1);
    EXPECT_EQ(first[0].place_id, 1);
    EXPECT_TRUE(first[0].verified);
    EXPECT_FALSE(first[0].T_place_query.isApprox(Eigen::Isometry3d::Identity()));
    EXPECT_EQ(first[1].place_id, 0);
    EXPECT_FALSE(first[1].verified);
    EXPECT_EQ(first[2].place_id, 2);
    EXPECT_FALSE(first[2].verified);
    EXPECT_TRUE(first[2].T_place_query.isApprox(Eigen::Isometry3d::Identity()));
    // 0: every one registered, both true places verified.
    std::vector<MatchResult> all = verify(0);
    EXPECT_TRUE(all[0].verified);
    EXPECT_TRUE(all[1].verified);
    EXPECT_EQ(all[2].place_id, 0);
    EXPECT_FALSE(all[2].verified);
    // 2: both true places, as with 0 here.
    std::vector<MatchResult> two = verify(2);
    EXPECT_TRUE(two[0].verified && two[1].verified);
}

TEST(PlaceVerifier, TheQueryImageIsSampledAsTheMapsGeometry) {
    const testing::Scene town = Town(21);
    const Eigen::Isometry3d at = testing::StreetPose(town, 0, 0, 0.4);
    const Eigen::Isometry3d query_pose = testing::StreetPose(town, 2.0, 0.5, 0.45);
    PlaceMap map;
    map.descriptor_dim = 1;
    map.places.push_back(WithGeometry(HandMade(town, at), at));
    map.geometry_window = WindowOf(HandMade(town, at).config, GeometrySampling::kHighest);
    VerifyConfig config;
    PlaceObservation query;  // a format-2 map: its geometry is the highest-cell image
    query.elevation = HandMade(town, query_pose);
    std::vector<MatchResult> matches(1);
    matches[0].place_id = 0;
    VerifyMatches(config, map.geometry_window, PlaceStore(map.places), query, matches);
    EXPECT_TRUE(matches[0].verified);

    // A mean-sampled map and a query without a geometry image: nothing to register with.
    map.geometry_window.sampling = GeometrySampling::kMean;
    matches[0] = MatchResult{};
    VerifyMatches(config, map.geometry_window, PlaceStore(map.places), query, matches);
    EXPECT_FALSE(matches[0].verified);
    EXPECT_TRUE(matches[0].T_place_query.isApprox(Eigen::Isometry3d::Identity()));
}

}  // namespace
}  // namespace coral::server
