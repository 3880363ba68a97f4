#pragma once
// One simulated town and its runs, ready to render any frame of any run in memory: what
// `coral sim` writes to disk frame by frame (SimDataset) and what `coral sim-map` embeds without
// writing anything (LiveDataset). Rendering is thread-safe and every random value is keyed by
// (seed, run, frame, ray), so a frame is the same bytes whichever way, on whichever thread and in
// whichever order it is made.
#include <memory>
#include <vector>

#include "common/core/Status.hpp"
#include "tools/sim/CameraSim.hpp"
#include "tools/sim/LidarSim.hpp"
#include "tools/sim/SimTypes.hpp"
#include "tools/sim/Trajectory.hpp"

namespace coral::sim {

struct SimOptions;
class Town;
class Traffic;
class World;

struct SimFrame {
    LidarScan scan;     // empty unless asked for
    CameraImage image;  // empty unless asked for
};

class SimScene {
  public:
    // Checks the options (bad ones: BadInput naming the value) and builds the town, then each
    // run's trajectory and traffic.
    static Result<std::shared_ptr<const SimScene>> Build(const SimOptions& options);
    ~SimScene();
    SimScene(const SimScene&) = delete;
    SimScene& operator=(const SimScene&) = delete;

    // The options with the route length and mount height resolved.
    const SimOptions& options() const { return *options_; }
    const Town& town() const;
    int runs() const { return static_cast<int>(runs_.size()); }
    int frames() const;  // per run
    bool reversed(int run) const;
    const RunCondition& condition(int run) const;
    const RunTrajectory& trajectory(int run) const { return runs_[run].trajectory; }

    // The scan (LiDAR frame) and/or the image_2 frame of one frame of one run.
    SimFrame Render(int run, int frame, bool scan, bool image) const;

  private:
    struct RunState {
        RunTrajectory trajectory;
        std::unique_ptr<Traffic> traffic;
    };
    SimScene() = default;
    std::unique_ptr<SimOptions> options_;
    std::shared_ptr<const World> world_;
    std::vector<RunState> runs_;
};

}  // namespace coral::sim
