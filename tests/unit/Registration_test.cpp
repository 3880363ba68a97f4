// Registration (common/registration): a known x/y/yaw offset between two robot-centred elevation
// images is recovered, forward and for a reversed pass; hand-made images (heights of an analytic
// town sampled in each window) and simulated ones (LiDAR scans of the test street fused by the
// ObservationBuilder); an unrelated place is told apart by its signals.
#include "common/registration/Registration.hpp"

#include <gtest/gtest.h>

#include <random>

#include "common/elevation/ObservationBuilder.hpp"
#include "common/registration/PlaceGeometry.hpp"
#include "tests/unit/ElevationTown.hpp"
#include "tests/unit/SyntheticStreet.hpp"

namespace coral {
namespace {

using test::HandMade;
using test::kDeg;
using test::Town;

// Ground truth: query window -> place window.
Pose2 Truth(const Eigen::Isometry3d& T_world_place, const Eigen::Isometry3d& T_world_query) {
    const Eigen::Isometry3d T = HeadingFrame(T_world_place).inverse() * HeadingFrame(T_world_query);
    Pose2 p;
    p.yaw_rad = YawOf(T.linear());
    p.t = T.translation().head<2>();
    return p;
}

void ExpectRecovered(const ElevationImage& place, const ElevationImage& query, const Pose2& truth,
                     double max_m, double max_deg) {
    Result<RegistrationResult> r = RegisterElevation(place, query);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    ASSERT_TRUE(r->ok);
    EXPECT_LT((r->pose.t - truth.t).norm(), max_m)
        << "estimate " << r->pose.t.transpose() << " truth " << truth.t.transpose();
    EXPECT_LT(std::abs(WrapAngle(r->pose.yaw_rad - truth.yaw_rad)) / kDeg, max_deg)
        << "estimate " << r->pose.yaw_rad / kDeg << " truth " << truth.yaw_rad / kDeg;
    EXPECT_GT(r->refine.overlap, 0.5);
    EXPECT_GT(r->refine.inlier_share, 0.8);
}

TEST(Registration, RecoversAKnownOffsetOnHandMadeImages) {
    const testing::Scene town = Town(3);
    const Eigen::Isometry3d place = testing::StreetPose(town, 0, 0, 0.3);
    for (const auto& [x, y, yaw] :
         {std::tuple{3.2, -1.7, 0.3 + 8 * kDeg}, std::tuple{-2.4, 1.1, 0.3 - 3 * kDeg},
          std::tuple{1.5, 2.6, 0.3 + M_PI + 5 * kDeg}}) {
        const Eigen::Isometry3d query = testing::StreetPose(town, x, y, yaw);
        SCOPED_TRACE(yaw / kDeg);
        ExpectRecovered(HandMade(town, place), HandMade(town, query), Truth(place, query), 0.15,
                        0.3);
    }
}

TEST(Registration, TheRelativePoseIsTheLidarsOne) {
    const testing::Scene town = Town(4);
    const Eigen::Isometry3d place = testing::StreetPose(town, 0, 0, 0.0);
    const Eigen::Isometry3d query = testing::StreetPose(town, 2.0, -1.0, M_PI - 0.1);
    Result<RegistrationResult> r = RegisterElevation(HandMade(town, place), HandMade(town, query));
    ASSERT_TRUE(r.ok() && r->ok);
    const Eigen::Isometry3d truth = place.inverse() * query;
    EXPECT_LT((r->T_place_query.translation() - truth.translation()).norm(), 0.2);
    const Eigen::AngleAxisd err(r->T_place_query.linear().transpose() * truth.linear());
    EXPECT_LT(err.angle() / kDeg, 0.5);
}

TEST(Registration, RecoversAKnownOffsetOnSimulatedScans) {
    const testing::Scene street = testing::MakeStreet();
    testing::LidarModel lidar;
    lidar.azimuth_steps = 900;
    std::mt19937 rng(7);
    auto observe = [&](const Eigen::Isometry3d& T) {
        ObservationConfig cfg;
        cfg.image.rows = cfg.image.cols = 80;
        cfg.image.cell_size_m = 1.0;
        cfg.image.forward = false;
        cfg.map.size_cells = cfg.MapCellsForWindow();
        ObservationBuilder b{cfg};
        EXPECT_TRUE(b.AddScan(testing::ScanScene(street, T, lidar, rng).cloud, T, 1).ok());
        auto o = b.Build();
        EXPECT_TRUE(o.ok());
        return o->elevation;
    };
    const Eigen::Isometry3d place = testing::StreetPose(street, 30, 0.5, 0.0);
    for (const Eigen::Isometry3d& query :
         {testing::StreetPose(street, 33.0, -0.8, 4 * kDeg),
          testing::StreetPose(street, 28.0, -1.5, M_PI - 3 * kDeg)}) {
        ExpectRecovered(observe(place), observe(query), Truth(place, query), 0.3, 0.5);
    }
}

TEST(Registration, AnUnrelatedPlaceScoresLow) {
    const Eigen::Isometry3d pose = testing::StreetPose(Town(5), 0, 0, 0);
    Result<RegistrationResult> same = RegisterElevation(
        HandMade(Town(5), pose), HandMade(Town(5), testing::StreetPose(Town(5), 2, 1, 0.1)));
    Result<RegistrationResult> other =
        RegisterElevation(HandMade(Town(5), pose), HandMade(Town(6), pose));
    ASSERT_TRUE(same.ok() && other.ok());
    EXPECT_GT(same->refine.inlier_share, 0.8);
    EXPECT_LT(other->refine.inlier_share * other->refine.overlap, 0.6);
}

TEST(PlaceGeometry, StoredGeometryRegistersLikeTheImageItCameFrom) {
    const testing::Scene town = Town(7);
    const Eigen::Isometry3d place = testing::StreetPose(town, 0, 0, 0.2);
    const Eigen::Isometry3d query = testing::StreetPose(town, 2.5, -1.0, 0.2 + M_PI + 0.05);
    const ElevationImage image = HandMade(town, place);
    Result<std::vector<uint8_t>> bytes = EncodePlaceGeometry(image);
    ASSERT_TRUE(bytes.ok()) << bytes.status().ToString();
    EXPECT_LT(bytes->size(), 80u * 80u);  // compressed
    Result<ElevationImage> back = DecodePlaceGeometry(*bytes, WindowOf(image.config), place);
    ASSERT_TRUE(back.ok()) << back.status().ToString();
    EXPECT_EQ(cv::norm(back->grey, image.grey, cv::NORM_INF), 0.0);
    EXPECT_TRUE(back->T_lidar_window.isApprox(image.T_lidar_window));
    for (int r = 0; r < back->grey.rows; ++r)  // heights of the grey levels, NaN without data
        for (int c = 0; c < back->grey.cols; ++c) {
            const uint8_t g = back->grey.at<uint8_t>(r, c);
            const float h = back->height_m.at<float>(r, c);
            EXPECT_EQ(back->valid.at<uint8_t>(r, c) != 0, g != 0);
            if (g) {
                EXPECT_EQ(h, static_cast<float>(back->config.GreyToHeight(g)));
            } else {
                EXPECT_TRUE(std::isnan(h));
            }
        }
    Result<RegistrationResult> a = RegisterElevation(image, HandMade(town, query));
    Result<RegistrationResult> b = RegisterElevation(*back, HandMade(town, query));
    ASSERT_TRUE(a.ok() && b.ok());
    EXPECT_TRUE(a->T_place_query.isApprox(b->T_place_query, 1e-9));

    EXPECT_EQ(DecodePlaceGeometry({}, WindowOf(image.config), place).status().code(),
              StatusCode::kNotFound);
    std::vector<uint8_t> junk(100, 7);
    EXPECT_EQ(DecodePlaceGeometry(junk, WindowOf(image.config), place).status().code(),
              StatusCode::kBadInput);
    // A header declaring another size is refused before decoding.
    std::vector<uint8_t> big = *bytes;
    big[16] = 0x7f;
    Result<ElevationImage> refused = DecodePlaceGeometry(big, WindowOf(image.config), place);
    ASSERT_FALSE(refused.ok());
    EXPECT_NE(refused.status().message().find("window is 80 x 80"), std::string::npos);
}

TEST(Registration, MismatchedWindowsAreRefused) {
    const testing::Scene town = Town(3);
    ElevationImage a = HandMade(town, Eigen::Isometry3d::Identity());
    ElevationImage b = a;
    b.config.cell_size_m = 0.5;
    Result<RegistrationResult> r = RegisterElevation(a, b);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.status().code(), StatusCode::kBadInput);
    ElevationImage empty = a;
    empty.grey = cv::Mat();
    EXPECT_FALSE(RegisterElevation(a, empty).ok());
}

}  // namespace
}  // namespace coral
