// On simulated data (the simulator's LiDAR and camera, traffic included), the projection of
// the elevation cells lands on the object that built them: for every directly observed cell in
// the camera frustum, the object id at its pixel (the renderer's per-pixel ids) equals the id of
// the LiDAR return whose height the cell holds.
#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "common/elevation/ObservationBuilder.hpp"
#include "tools/sim/CameraSim.hpp"
#include "tools/sim/LidarSim.hpp"
#include "tools/sim/Sensors.hpp"
#include "tools/sim/Traffic.hpp"
#include "tools/sim/Trajectory.hpp"
#include "tools/sim/World.hpp"

namespace coral {
namespace {

using CellKey = std::pair<long, long>;

struct Return {
    float z_world;
    int32_t id;
};

CellKey Key(const Eigen::Vector3d& w, double res) {
    return {std::lround(std::floor(w.x() / res)), std::lround(std::floor(w.y() / res))};
}

struct Agreement {
    int checked = 0, agree = 0, object_checked = 0, object_agree = 0;
    void Print(const char* what) const {
        std::printf(
            "%s: %d in-frustum observed cells, %d (%.1f %%) on the same object id; "
            "non-ground %d, agreeing %d (%.1f %%)\n",
            what, checked, agree, 100.0 * agree / std::max(checked, 1), object_checked,
            object_agree, 100.0 * object_agree / std::max(object_checked, 1));
    }
};

// Every projected cell with a return of its own (not filled): the id at its pixel against the
// id of the return whose height the cell holds (closest in z).
void Score(const ElevationImage& img, const ProjectionGrid& g,
           const Eigen::Isometry3d& T_world_lidar, const ElevationMap& map,
           std::map<CellKey, std::vector<Return>>& returns, const sim::CameraImage& cam, double res,
           Agreement& out) {
    const Eigen::Isometry3d T_world_window = T_world_lidar * img.T_lidar_window;
    const int width = cam.object_id.cols, height = cam.object_id.rows;
    for (int r = 0; r < g.rows; ++r) {
        for (int c = 0; c < g.cols; ++c) {
            const size_t i = static_cast<size_t>(r) * g.cols + c;
            if (!g.mask[i]) continue;
            const Eigen::Vector2d xy = img.CellCentre(r, c);
            const Eigen::Vector3d w = T_world_window * Eigen::Vector3d(xy.x(), xy.y(), 0.0);
            const ElevationCell* cell = map.CellAt(w.x(), w.y());
            if (!cell) continue;
            const auto& rs = returns[Key(w, res)];
            ASSERT_FALSE(rs.empty());
            const Return* best = &rs[0];
            for (const Return& ret : rs)
                if (std::fabs(ret.z_world - cell->height_m) <
                    std::fabs(best->z_world - cell->height_m))
                    best = &ret;
            // Inverse of x = (2u + 1) / W - 1.
            const int u =
                static_cast<int>(std::lround(((g.grid_xy[2 * i] + 1.0) * width - 1.0) / 2.0));
            const int v =
                static_cast<int>(std::lround(((g.grid_xy[2 * i + 1] + 1.0) * height - 1.0) / 2.0));
            ASSERT_TRUE(u >= 0 && v >= 0 && u < width && v < height);
            const bool same = cam.object_id.at<int32_t>(v, u) == best->id;
            ++out.checked;
            out.agree += same;
            if (best->id != sim::kGroundId) {
                ++out.object_checked;
                out.object_agree += same;
            }
        }
    }
}

TEST(ProjectionSim, CellsProjectOntoTheObjectThatBuiltThem) {
    sim::WorldOptions wo;
    wo.seed = 11;
    wo.route_length_m = 300.0;
    wo.margin_blocks = 1;
    const auto world = sim::World::Build(wo);
    sim::TrajectoryOptions to;
    to.frames = 40;
    const sim::RunTrajectory run = sim::PlanRun(world->town(), to, 0, false);
    const sim::Traffic traffic(world->town(), sim::TrafficOptions{}, 0);
    sim::SensorRig rig;
    rig.lidar = sim::LidarPreset("hdl64").value();
    rig.camera.width = 320;
    rig.camera.height = 240;
    const CameraIntrinsics K = rig.camera.Intrinsics();
    const auto condition = sim::ParseCondition("overcast").value();

    const ObservationConfig config;
    const double res = config.map.cell_size_m;
    // Negative control: the same cells through extrinsics off by 3 deg of yaw.
    Eigen::Isometry3d T_lidar_camera_off = rig.T_lidar_camera();
    T_lidar_camera_off.linear() =
        Eigen::AngleAxisd(3.0 * M_PI / 180, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
        T_lidar_camera_off.linear();
    Agreement right, off;
    for (int frame : {8, 21, 33}) {
        ObservationBuilder builder(config);
        std::map<CellKey, std::vector<Return>> returns;  // every return, by world cell
        std::unique_ptr<sim::DynamicScene> dynamics;
        for (int i = frame - 4; i <= frame; ++i) {
            const Eigen::Isometry3d& T = run.T_world_lidar[i];
            dynamics = std::make_unique<sim::DynamicScene>(
                *world, traffic.At(run.times_s[i], T.translation().head<2>()));
            sim::LidarNoise noise;
            noise.seed = 100 + i;
            const sim::LidarScan scan =
                sim::RenderLidar(*world, condition.season, dynamics.get(), T, rig.lidar, noise);
            ASSERT_TRUE(
                builder.AddScan(scan.points, T, static_cast<TimestampNs>(run.times_s[i] * 1e9))
                    .ok());
            for (size_t k = 0; k < scan.points.size(); ++k) {
                const auto& p = scan.points[k];
                const Eigen::Vector3d w = T * Eigen::Vector3d(p.x, p.y, p.z);
                returns[Key(w, res)].push_back({static_cast<float>(w.z()), scan.object_ids[k]});
            }
        }
        const Eigen::Isometry3d& T = run.T_world_lidar[frame];
        sim::CameraNoise cn;
        cn.enabled = false;
        const sim::CameraImage cam =
            sim::RenderCamera(*world, condition, dynamics.get(), T * rig.T_lidar_camera(), K, cn);
        ASSERT_TRUE(builder.SetCamera(cam.bgr, K, rig.T_lidar_camera(), 0).ok());
        const auto obs = builder.Build();
        ASSERT_TRUE(obs.ok());
        Score(obs->elevation, obs->projection, T, builder.map(), returns, cam, res, right);
        Score(obs->elevation, ComputeProjection(obs->elevation, K, T_lidar_camera_off), T,
              builder.map(), returns, cam, res, off);
    }
    right.Print("correct extrinsics");
    off.Print("yaw off by 3 deg");
    EXPECT_GT(right.checked, 2000);
    EXPECT_GT(right.object_checked, 100);
    EXPECT_GE(right.agree, right.checked * 9 / 10);
    // Cells on objects (not ground) are what tells a good projection from a poor one.
    EXPECT_GE(right.object_agree, right.object_checked * 3 / 4);
    EXPECT_LT(off.object_agree, off.object_checked * 3 / 5);
}

}  // namespace
}  // namespace coral
