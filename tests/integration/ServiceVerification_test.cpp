// The server's geometric verification end to end (issue 14): coral::server::Server and
// coral::Client in one process over DDS loopback, a map whose places store their geometry (map
// format 2), and an observation source that gives each scan pose the elevation image of a
// hand-made town there. A query turned by 175 degrees and a few metres off a place gets
// T_place_query within 0.5 m / 1 degree of the truth and verified = true; a query in a street the
// map does not hold (another town) gets its nearest place unverified. DDS domain 67.
#include <gtest/gtest.h>

#include <filesystem>

#include "client/Client.hpp"
#include "common/registration/PlaceGeometry.hpp"
#include "server/Server.hpp"
#include "tests/integration/InProcessDoubles.hpp"
#include "tests/unit/ElevationTown.hpp"
#include "tests/unit/ServerDoubles.hpp"

namespace coral {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
constexpr int kDomain = 67;
constexpr double kUnmappedY = 500.0;  // queries beyond this see another town

const coral::testing::Scene& MappedTown() {
    static const coral::testing::Scene town = test::Town(41);
    return town;
}
const coral::testing::Scene& OtherTown() {
    static const coral::testing::Scene town = test::Town(42);
    return town;
}

// The elevation image a robot would build at a pose: of the mapped town, or beyond kUnmappedY of
// the other town (sampled as if it lay where the mapped one is).
ElevationImage ImageAt(const Eigen::Isometry3d& T_world_lidar) {
    if (T_world_lidar.translation().y() < kUnmappedY)
        return test::HandMade(MappedTown(), T_world_lidar);
    Eigen::Isometry3d shifted = T_world_lidar;
    shifted.translation().y() -= kUnmappedY;
    ElevationImage e = test::HandMade(OtherTown(), shifted);
    return e;
}

// The pose-only double, with the town's elevation image at the robot's pose.
class TownSource : public coral::testing::PoseOnlySource {
  public:
    Result<PlaceObservation> Build() const override {
        Result<PlaceObservation> obs = PoseOnlySource::Build();
        if (obs.ok()) obs->elevation = obs->geometry = ImageAt(obs->T_world_lidar);
        return obs;
    }
};

PlaceMap TownMap() {
    PlaceMap map;
    map.descriptor_dim = coral::testing::kFakeDim;
    map.model_fingerprint = "fake-model-1";
    for (int i = 0; i < 4; ++i) {
        Place p;
        p.T_world_lidar = coral::testing::StreetPose(MappedTown(), -30.0 + 20.0 * i, 0.0, 0.3);
        p.descriptor = coral::testing::DescriptorAt(p.T_world_lidar.translation());
        p.run = "town";
        p.frame = i;
        const ElevationImage image = ImageAt(p.T_world_lidar);
        p.geometry = *EncodePlaceGeometry(image);
        map.geometry_window = WindowOf(image.config);
        map.places.push_back(p);
    }
    return map;
}

class ServiceVerification : public ::testing::Test {
  protected:
    void SetUp() override {
        dir_ = fs::temp_directory_path() / ("coral_verify_" + std::to_string(::getpid()));
        fs::create_directories(dir_);
        ASSERT_TRUE(SavePlaceMap(TownMap(), (dir_ / "town.map").string()).ok());
        server::ServerConfig config;
        config.model_path = "fake";
        config.domain = kDomain;
        config.server_id = "verify";
        config.topic_prefix = "coral_verify_" + std::to_string(::getpid());
        config.map_path = (dir_ / "town.map").string();
        config.transport.udp_interfaces = {"127.0.0.1"};
        config.index.kind = "linear";
        server_ = std::make_unique<server::Server>(config,
                                                   std::make_shared<coral::testing::FakeModel>(0ms),
                                                   [] { return std::make_unique<TownSource>(); });
        ClientConfig cc;
        cc.domain = kDomain;
        cc.topic_prefix = config.topic_prefix;
        cc.transport.udp_interfaces = {"127.0.0.1"};
        client_ = std::make_unique<Client>(cc);
        ASSERT_TRUE(client_->WaitForServer(10s));
    }
    void TearDown() override {
        client_.reset();
        server_.reset();
        fs::remove_all(dir_);
    }
    RecognizeResult QueryAt(const std::string& robot, const Eigen::Isometry3d& pose) {
        EXPECT_TRUE(client_->PublishScan(robot, {LidarPoint{1.f, 0.f, 0.f, 0.f}}, pose, 1000).ok());
        return client_->Recognize(robot, 2, 10s).get();  // read-your-writes: from this scan
    }

    fs::path dir_;
    std::unique_ptr<server::Server> server_;
    std::unique_ptr<Client> client_;
};

TEST_F(ServiceVerification, AReversedQueryGetsItsVerifiedRelativePose) {
    const Eigen::Isometry3d place = TownMap().places[2].T_world_lidar;
    const Eigen::Isometry3d query =
        coral::testing::StreetPose(MappedTown(), 12.5, -1.5, 0.3 + M_PI - 0.09);
    const RecognizeResult r = QueryAt("r1", query);
    ASSERT_TRUE(r.status.ok()) << r.status.ToString();
    ASSERT_FALSE(r.matches.empty());
    EXPECT_EQ(r.matches[0].place_id, 2);
    EXPECT_TRUE(r.matches[0].verified);
    const Eigen::Isometry3d truth = place.inverse() * query;
    EXPECT_LT((r.matches[0].T_place_query.translation() - truth.translation()).norm(), 0.5);
    const Eigen::AngleAxisd err(r.matches[0].T_place_query.linear().transpose() * truth.linear());
    EXPECT_LT(err.angle() * 180.0 / M_PI, 1.0);
    EXPECT_LT((r.matches[0].T_world_query().translation() - query.translation()).norm(), 0.5);
    EXPECT_GT(r.server.verify_ms, 0.f);
}

TEST_F(ServiceVerification, AQueryInAnUnmappedStreetIsNotVerified) {
    const RecognizeResult r =
        QueryAt("r2", coral::testing::StreetPose(OtherTown(), 10.0, kUnmappedY + 1.0, 0.3));
    ASSERT_TRUE(r.status.ok()) << r.status.ToString();
    ASSERT_FALSE(r.matches.empty());
    for (const PlaceMatchResult& m : r.matches) EXPECT_FALSE(m.verified) << m.place_id;
}

}  // namespace
}  // namespace coral
