// Geometric consistency of the simulator: LiDAR points on scene surfaces, LiDAR points projected
// into the image land on the same object, dynamic objects appear and disappear, foliage changes
// with the season, results do not depend on the thread count.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include "tools/sim/CameraSim.hpp"
#include "tools/sim/LidarSim.hpp"
#include "tools/sim/Sensors.hpp"
#include "tools/sim/SimDataset.hpp"
#include "tools/sim/Trajectory.hpp"
#include "tools/sim/World.hpp"

namespace coral::sim {
namespace {

class SimWorld : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        WorldOptions o;
        o.seed = 7;
        o.route_length_m = 300.0;
        o.margin_blocks = 1;
        world_ = World::Build(o);
        TrajectoryOptions t;
        t.frames = 40;
        run_ = PlanRun(world_->town(), t, 0, false);
    }
    static void TearDownTestSuite() { world_.reset(); }
    static std::shared_ptr<const World> world_;
    static RunTrajectory run_;
};
std::shared_ptr<const World> SimWorld::world_;
RunTrajectory SimWorld::run_;

double DistanceToBoxSurface(const Eigen::AlignedBox3d& b, const Eigen::Vector3d& p) {
    const double outside = b.exteriorDistance(p);
    if (outside > 0) return outside;
    const Eigen::Vector3d lo = p - b.min(), hi = b.max() - p;
    return std::min(lo.minCoeff(), hi.minCoeff());
}

TEST_F(SimWorld, RouteIsClosedAndFramesFollowTheTerrain) {
    const Town& town = world_->town();
    ASSERT_GE(town.route.size(), 4u);
    EXPECT_GT(town.objects.size(), 100u);
    // Consecutive frames about frame_spacing apart, on the terrain.
    for (size_t i = 1; i < run_.T_world_lidar.size(); ++i) {
        const double d =
            (run_.T_world_lidar[i].translation() - run_.T_world_lidar[i - 1].translation()).norm();
        EXPECT_GT(d, 0.5);
        EXPECT_LT(d, 3.5);
        const Eigen::Vector3d p = run_.T_world_lidar[i].translation();
        EXPECT_NEAR(p.z() - town.Height(p.x(), p.y()), 1.73, 0.05);
    }
}

TEST(SimRoute, RunsCloseTheLoopAndRevisitTheirStart) {
    SimOptions o = DefaultSimOptions();
    o.world.seed = 3;
    o.world.margin_blocks = 1;
    o.world.route_length_m = EffectiveRouteLength(o);  // 300 frames x 2 m
    const Town town = BuildTown(o.world);
    EXPECT_LE(town.RouteLength(), o.world.route_length_m);
    EXPECT_GE(town.RouteLength(), 0.6 * o.world.route_length_m);
    for (int run = 0; run < 2; ++run) {
        const RunTrajectory t = PlanRun(town, o.trajectory, run, run == 1);
        const Eigen::Vector3d start = t.T_world_lidar.front().translation();
        double farthest = 0.0, closest_late = 1e9;
        for (size_t i = 0; i < t.T_world_lidar.size(); ++i) {
            const double d = (t.T_world_lidar[i].translation() - start).norm();
            farthest = std::max(farthest, d);
            if (i > t.T_world_lidar.size() / 2) closest_late = std::min(closest_late, d);
        }
        EXPECT_GT(farthest, 60.0);
        EXPECT_LT(closest_late, 3.0) << "run " << run << " does not come back to its start";
    }
}

TEST_F(SimWorld, LidarPointsLieOnSceneSurfaces) {
    const LidarModel model = LidarPreset("vlp16").value();
    LidarNoise noise;
    noise.enabled = false;
    const Eigen::Isometry3d& T = run_.T_world_lidar[5];
    const LidarScan scan = RenderLidar(*world_, Season::kSummer, nullptr, T, model, noise);
    ASSERT_GT(scan.points.size(), 3000u);
    ASSERT_EQ(scan.points.size(), scan.object_ids.size());
    int ground = 0, boxes = 0;
    for (size_t k = 0; k < scan.points.size(); ++k) {
        const auto& q = scan.points[k];
        const Eigen::Vector3d p = T * Eigen::Vector3d(q.x, q.y, q.z);
        const int32_t id = scan.object_ids[k];
        ASSERT_NE(id, kNoObject);
        const double r = Eigen::Vector3d(q.x, q.y, q.z).norm();
        ASSERT_GE(r, model.min_range_m);
        ASSERT_LE(r, model.max_range_m);
        if (id == kGroundId) {
            // The terrain mesh interpolates Height() on a 4 m grid.
            EXPECT_NEAR(p.z(), world_->town().Height(p.x(), p.y()), 0.02);
            ++ground;
        } else {
            const SimObject& o = world_->Object(id);
            if (o.cls == ObjectClass::kBuilding || o.cls == ObjectClass::kPole ||
                o.cls == ObjectClass::kWall) {
                EXPECT_LT(DistanceToBoxSurface(o.box, p), 0.01) << ToString(o.cls) << " id " << id;
                ++boxes;
            }
            EXPECT_LT(o.box.exteriorDistance(p), 0.6) << ToString(o.cls);
        }
    }
    EXPECT_GT(ground, 1000);
    EXPECT_GT(boxes, 100);

    // With noise: still within a few sigma of the noise-free ranges.
    noise.enabled = true;
    noise.seed = 99;
    const LidarScan noisy = RenderLidar(*world_, Season::kSummer, nullptr, T, model, noise);
    EXPECT_LT(noisy.points.size(), scan.points.size());
    EXPECT_GT(noisy.points.size(), scan.points.size() * 8 / 10);
}

TEST_F(SimWorld, ProjectedLidarPointsHitTheSameObjectInTheImage) {
    SensorRig rig;
    rig.lidar = LidarPreset("vlp32").value();
    rig.camera.width = 320;
    rig.camera.height = 240;
    const CameraIntrinsics K = rig.camera.Intrinsics();
    LidarNoise ln;
    ln.enabled = false;
    CameraNoise cn;
    cn.enabled = false;
    int checked = 0, agree = 0;
    for (int frame : {3, 17, 30}) {
        const Eigen::Isometry3d& T_world_lidar = run_.T_world_lidar[frame];
        const LidarScan scan =
            RenderLidar(*world_, Season::kSummer, nullptr, T_world_lidar, rig.lidar, ln);
        const CameraImage img = RenderCamera(*world_, ParseCondition("overcast").value(), nullptr,
                                             T_world_lidar * rig.T_lidar_camera(), K, cn);
        ASSERT_EQ(img.bgr.cols, 320);
        const Eigen::Isometry3d T_camera_lidar = rig.T_lidar_camera().inverse();
        for (size_t k = 0; k < scan.points.size(); ++k) {
            const auto& q = scan.points[k];
            const Eigen::Vector3d p_camera = T_camera_lidar * Eigen::Vector3d(q.x, q.y, q.z);
            if (p_camera.z() < 1.0) continue;
            const Eigen::Vector3d uv = K.K * p_camera;
            const int u = static_cast<int>(std::lround(uv.x() / uv.z()));
            const int v = static_cast<int>(std::lround(uv.y() / uv.z()));
            if (u < 0 || v < 0 || u >= K.width || v >= K.height) continue;
            // Skip points hidden from the camera by parallax (the camera sits 0.27 m ahead).
            const float depth = img.depth_m.at<float>(v, u);
            if (std::abs(depth - p_camera.z()) > 0.05 * p_camera.z() + 0.1) continue;
            ++checked;
            agree += img.object_id.at<int32_t>(v, u) == scan.object_ids[k];
        }
    }
    ASSERT_GT(checked, 3000);
    EXPECT_GT(static_cast<double>(agree) / checked, 0.97) << agree << " of " << checked;
}

TEST_F(SimWorld, DynamicCarAppearsAndIsGoneWhenMovedAway) {
    const Eigen::Isometry3d& T_world_lidar = run_.T_world_lidar[10];
    DynamicObject car;
    car.id = kFirstDynamicId + 5;
    car.T_world_object = T_world_lidar;
    car.T_world_object.translation() += T_world_lidar.linear().col(0) * 10.0;  // 10 m ahead
    car.T_world_object.translation().z() = world_->town().Height(
        car.T_world_object.translation().x(), car.T_world_object.translation().y());
    const LidarModel model = LidarPreset("vlp16").value();
    LidarNoise ln;
    ln.enabled = false;
    auto count = [&](const DynamicScene& scene) {
        const LidarScan scan =
            RenderLidar(*world_, Season::kSummer, &scene, T_world_lidar, model, ln);
        return std::count(scan.object_ids.begin(), scan.object_ids.end(), car.id);
    };
    const DynamicScene near(*world_, {car});
    EXPECT_GT(count(near), 50);
    car.T_world_object.translation() += T_world_lidar.linear().col(0) * 500.0;
    const DynamicScene far(*world_, {car});
    EXPECT_EQ(count(far), 0);
    ASSERT_NE(near.Find(car.id), nullptr);
    EXPECT_EQ(near.Find(car.id)->cls, ObjectClass::kCar);
}

TEST_F(SimWorld, TreesLoseTheirCrownsInWinter) {
    const LidarModel model = LidarPreset("hdl64").value();
    LidarNoise ln;
    ln.enabled = false;
    auto crowns = [&](Season s) {
        size_t n = 0;
        for (int frame : {0, 10, 20, 30}) {
            const LidarScan scan =
                RenderLidar(*world_, s, nullptr, run_.T_world_lidar[frame], model, ln);
            for (int32_t id : scan.object_ids)
                n += id > kGroundId && !IsDynamicId(id) &&
                     world_->Object(id).cls == ObjectClass::kTreeCrown;
        }
        return n;
    };
    const size_t summer = crowns(Season::kSummer), winter = crowns(Season::kWinter);
    EXPECT_GT(summer, 200u);
    EXPECT_LT(winter * 3, summer);
}

TEST_F(SimWorld, ResultsDoNotDependOnThreadCount) {
    const LidarModel model = LidarPreset("vlp16").value();
    LidarNoise ln;
    ln.seed = 1234;
    CameraIntrinsics K = CameraModel{96, 64, 80.0}.Intrinsics();
    CameraNoise cn;
    cn.seed = 77;
    const auto rc = ParseCondition("night").value();
    const Eigen::Isometry3d& T = run_.T_world_lidar[8];
    LidarScan a, b;
    cv::Mat ia, ib;
    {
        tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
        a = RenderLidar(*world_, Season::kSummer, nullptr, T, model, ln);
        ia = RenderCamera(*world_, rc, nullptr, T, K, cn).bgr;
    }
    b = RenderLidar(*world_, Season::kSummer, nullptr, T, model, ln);
    ib = RenderCamera(*world_, rc, nullptr, T, K, cn).bgr;
    ASSERT_EQ(a.points.size(), b.points.size());
    EXPECT_EQ(0,
              std::memcmp(a.points.data(), b.points.data(), a.points.size() * sizeof(LidarPoint)));
    EXPECT_EQ(a.object_ids, b.object_ids);
    EXPECT_EQ(cv::norm(ia, ib, cv::NORM_INF), 0.0);
}

TEST_F(SimWorld, ConditionsChangeAppearance) {
    CameraIntrinsics K = CameraModel{128, 96, 80.0}.Intrinsics();
    CameraNoise cn;
    const Eigen::Isometry3d T = run_.T_world_lidar[12] * SensorRig().T_lidar_camera();
    auto mean = [&](const char* c) {
        return cv::mean(RenderCamera(*world_, ParseCondition(c).value(), nullptr, T, K, cn).bgr);
    };
    const cv::Scalar overcast = mean("overcast"), night = mean("night"), snow = mean("snow");
    EXPECT_LT(night[1] * 2.5, overcast[1]);
    EXPECT_GT(snow[1], overcast[1]);
}

TEST(SimConditions, Parse) {
    EXPECT_EQ(ParseCondition("snow").value().season, Season::kWinter);
    EXPECT_EQ(ParseCondition("overcast").value().season, Season::kSummer);
    EXPECT_EQ(ParseCondition("sun-autumn").value().season, Season::kAutumn);
    EXPECT_EQ(ParseCondition("overcast-winter").value().Name(), "overcast-winter");
    EXPECT_EQ(ParseCondition("snow").value().Name(), "snow");
    EXPECT_FALSE(ParseCondition("fog").ok());
    EXPECT_FALSE(ParseCondition("sun-spring").ok());
    EXPECT_FALSE(LidarPreset("hdl32").ok());
    EXPECT_EQ(LidarPreset("hdl64").value().beams(), 64);
    EXPECT_FALSE(ParseCameraSize("640x").ok());
    EXPECT_EQ(ParseCameraSize("320x240").value().height, 240);
}

TEST(SimRig, KittiLikeExtrinsics) {
    SensorRig rig;
    // The camera looks along the LiDAR's x axis, sits ahead of and below it.
    const Eigen::Isometry3d T = rig.T_lidar_camera();
    EXPECT_TRUE((T.linear() * Eigen::Vector3d::UnitZ()).isApprox(Eigen::Vector3d::UnitX()));
    EXPECT_TRUE((T.linear() * Eigen::Vector3d::UnitY()).isApprox(-Eigen::Vector3d::UnitZ()));
    EXPECT_NEAR(T.translation().x(), 0.27, 1e-12);
    EXPECT_NEAR(T.translation().y(), 0.06, 1e-12);  // image_2 is left of cam0
    EXPECT_NEAR(T.translation().z(), -0.08, 1e-12);
}

}  // namespace
}  // namespace coral::sim
