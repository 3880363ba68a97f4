#pragma once
// `coral sim`: renders runs of one town along the same route and writes them in the KITTI
// odometry layout plus dataset.json (docs/dataset-format.md). Frames render in parallel; every
// random value is keyed by (seed, run, frame, ray), so the output is byte-identical across
// runs and thread counts.
#include <functional>
#include <string>
#include <vector>

#include "common/core/Status.hpp"
#include "tools/sim/Sensors.hpp"
#include "tools/sim/SimTypes.hpp"
#include "tools/sim/Town.hpp"
#include "tools/sim/Traffic.hpp"
#include "tools/sim/Trajectory.hpp"

namespace coral::sim {

struct SimOptions {
    WorldOptions world;  // world.route_length_m <= 0: derived from frames x spacing
    std::vector<RunCondition> conditions;  // one run each
    bool reverse = false;                  // every second run drives the route backwards
    TrajectoryOptions trajectory;
    TrafficOptions traffic;
    SensorRig rig;
    bool write_images = true;
    bool write_odometry = true;
    int png_compression = 1;  // zlib level 0..9
};

// Defaults of the command line: hdl64, 640x480, 300 frames, overcast,night,snow.
SimOptions DefaultSimOptions();
// A tiny dataset for tests: vlp16, 160x120, 2 runs (overcast, night) x 6 frames.
SimOptions SmallTestOptions();

// Longest route the town may build: world.route_length_m, or 0.8 x frames x spacing (a run
// drives frames x spacing, so it closes the loop and revisits its first 20 %), at least 250 m.
double EffectiveRouteLength(const SimOptions& options);

std::string RunName(int index);  // "00", "01", ...

struct SimProgress {
    int frames_done = 0;
    int frames_total = 0;
};
using SimProgressFn = std::function<void(const SimProgress&)>;

// Writes DIR/dataset.json, DIR/sequences/<run>/..., DIR/poses/<run>.txt (+ _odom.txt).
Status WriteSimDataset(const SimOptions& options, const std::string& out_dir,
                       const SimProgressFn& progress = {});

}  // namespace coral::sim
