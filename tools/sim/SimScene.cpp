#include "tools/sim/SimScene.hpp"

#include "tools/sim/Random.hpp"
#include "tools/sim/SimDataset.hpp"
#include "tools/sim/Town.hpp"
#include "tools/sim/Traffic.hpp"
#include "tools/sim/World.hpp"

namespace coral::sim {
namespace {

Status ValidateSimOptions(const SimOptions& o) {
    if (o.conditions.empty())
        return Status::BadInput("no conditions given (one run per condition)");
    if (o.conditions.size() > 100) return Status::BadInput("at most 100 runs");
    if (o.trajectory.frames < 1 || o.trajectory.frames > 100000)
        return Status::BadInput("frames must be in 1..100000");
    if (!(o.trajectory.frame_spacing_m >= 0.1 && o.trajectory.frame_spacing_m <= 50.0))
        return Status::BadInput("frame spacing must be in 0.1..50 m");
    if (!(o.traffic.density >= 0.0 && o.traffic.density <= 10.0))
        return Status::BadInput("traffic density must be in 0..10");
    if (!(o.trajectory.odom_drift >= 0.0 && o.trajectory.odom_drift <= 1.0))
        return Status::BadInput("odometry drift must be in 0..1");
    if (o.rig.lidar.beams() < 1 || o.rig.lidar.azimuth_steps < 8)
        return Status::BadInput("LiDAR model needs beams and azimuth steps");
    if (o.png_compression < 0 || o.png_compression > 9)
        return Status::BadInput("PNG compression must be in 0..9");
    return Status::Ok();
}

}  // namespace

Result<std::shared_ptr<const SimScene>> SimScene::Build(const SimOptions& options) {
    if (Status s = ValidateSimOptions(options); !s.ok()) return s;
    std::shared_ptr<SimScene> scene(new SimScene());
    scene->options_ = std::make_unique<SimOptions>(options);
    SimOptions& o = *scene->options_;
    o.world.route_length_m = EffectiveRouteLength(options);
    o.trajectory.mount_height_m = o.rig.lidar.mount_height_m;
    scene->world_ = World::Build(o.world);
    const Town& town = scene->world_->town();
    for (int r = 0; r < static_cast<int>(o.conditions.size()); ++r) {
        RunState run;
        run.trajectory = PlanRun(town, o.trajectory, r, o.reverse && r % 2 == 1);
        run.traffic = std::make_unique<Traffic>(town, o.traffic, r);
        scene->runs_.push_back(std::move(run));
    }
    return std::shared_ptr<const SimScene>(std::move(scene));
}

SimScene::~SimScene() = default;

const Town& SimScene::town() const { return world_->town(); }

int SimScene::frames() const { return options_->trajectory.frames; }

bool SimScene::reversed(int run) const { return options_->reverse && run % 2 == 1; }

const RunCondition& SimScene::condition(int run) const { return options_->conditions[run]; }

SimFrame SimScene::Render(int run, int frame, bool scan, bool image) const {
    const SimOptions& o = *options_;
    const RunState& state = runs_[run];
    const Eigen::Isometry3d& T_world_lidar = state.trajectory.T_world_lidar[frame];
    const DynamicScene dyn(*world_, state.traffic->At(state.trajectory.times_s[frame],
                                                      T_world_lidar.translation().head<2>()));
    const uint64_t frame_seed = Hash(o.world.seed, 0x6672ull, run, frame);
    const RunCondition& rc = o.conditions[run];
    SimFrame out;
    if (scan) {
        LidarNoise ln;
        ln.seed = frame_seed;
        ln.snow_clutter = rc.condition == Condition::kSnow;
        out.scan = RenderLidar(*world_, rc.season, &dyn, T_world_lidar, o.rig.lidar, ln);
    }
    if (image) {
        CameraNoise cn;
        cn.seed = Mix64(frame_seed);
        out.image = RenderCamera(*world_, rc, &dyn, T_world_lidar * o.rig.T_lidar_camera(),
                                 o.rig.camera.Intrinsics(), cn);
    }
    return out;
}

}  // namespace coral::sim
