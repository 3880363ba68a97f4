#pragma once
// The simulated town's command-line options, shared by `coral sim` (which writes the dataset)
// and `coral sim-map` (which embeds it into a map without writing it).
#include <CLI/CLI.hpp>
#include <cstdint>
#include <string>

#include "common/core/Status.hpp"
#include "tools/sim/SimDataset.hpp"

namespace coral::tools {

struct SimArgs {
    uint64_t seed = 1;
    std::string conditions = "overcast,night,snow";
    int frames = 0;     // 0 = preset default (300, or 6 with --small)
    std::string lidar;  // empty = preset default (hdl64, or vlp16 with --small)
    int azimuth_steps = 0;
    std::string camera;  // empty = preset default (640x480, or 160x120 with --small)
    double hfov_deg = 80.0;
    bool reverse = false;
    double traffic = 1.0;
    double spacing_m = 2.0;
    double odom_drift = 0.01;
    double route_length_m = 0.0;
    std::string route = "loop";
    bool small = false;
};

// --seed, --conditions, --frames, --lidar, --azimuth-steps, --camera, --camera-hfov, --reverse,
// --route, --traffic, --spacing, --odom-drift, --route-length, --small.
void AddSimOptions(CLI::App* sub, SimArgs& args);

// The options the flags describe; a bad value is BadInput naming the flag.
Result<sim::SimOptions> ToSimOptions(const SimArgs& args);

}  // namespace coral::tools
