#include "tools/sim/LiveDataset.hpp"

#include "common/dataset/RunTableDataset.hpp"
#include "tools/sim/SimScene.hpp"

namespace coral::sim {
namespace {

std::vector<RunTable> RunTables(const SimScene& scene) {
    const SimOptions& o = scene.options();
    std::vector<RunTable> tables;
    for (int r = 0; r < scene.runs(); ++r) {
        RunTable run;
        run.info.name = RunName(r);
        run.info.condition = ToString(scene.condition(r).condition);
        run.info.season = ToString(scene.condition(r).season);
        run.info.direction = scene.reversed(r) ? "reverse" : "forward";
        run.info.num_frames = scene.frames();
        run.info.has_odometry = o.write_odometry;
        run.intrinsics = o.rig.camera.Intrinsics();
        run.T_lidar_camera = o.rig.T_lidar_camera();
        const RunTrajectory& traj = scene.trajectory(r);
        run.T_world_lidar = traj.T_world_lidar;
        if (o.write_odometry) run.T_world_lidar_odom = traj.T_world_lidar_odom;
        run.stamps = StampsFromSeconds(traj.times_s);
        tables.push_back(std::move(run));
    }
    return tables;
}

class LiveDataset final : public RunTableDataset {
  public:
    explicit LiveDataset(std::shared_ptr<const SimScene> scene)
        : RunTableDataset(
              "simulated town (seed " + std::to_string(scene->options().world.seed) + ")",
              /*simulated=*/true, RunTables(*scene)),
          scene_(std::move(scene)) {}

    Result<Frame> Load(const std::string& name, int index, unsigned parts) const override {
        auto header = FrameHeader(name, index);
        if (!header.ok()) return header.status();
        Frame frame = std::move(header).value();
        const bool scan = parts & kFrameCloud, image = parts & kFrameImage;
        if (!scan && !image) return frame;
        SimFrame rendered = scene_->Render(RunIndex(name), index, scan, image);
        frame.cloud = std::move(rendered.scan.points);
        frame.image = rendered.image.bgr;
        return frame;
    }

  private:
    std::shared_ptr<const SimScene> scene_;
};

}  // namespace

Result<std::shared_ptr<Dataset>> OpenLiveDataset(const SimOptions& options) {
    auto scene = SimScene::Build(options);
    if (!scene.ok()) return scene.status();
    return std::shared_ptr<Dataset>(std::make_shared<LiveDataset>(std::move(scene).value()));
}

}  // namespace coral::sim
