#pragma once
// `coral-client replay --view DIR`: after the run, one PNG per viewed query showing what the
// server compared: the query's elevation image (rebuilt here from the dataset the way the server
// and build-map build it), the top-1 place's stored elevation image from the map file, and the
// camera image with the projected cells (the calibration check).
#include <string>
#include <vector>

#include "client/tool/RobotStream.hpp"

namespace coral::clienttool {

struct LiveViewOptions {
    std::string dir;            // written as <robot>-<frame>.png
    int every = 1;              // every n-th query
    int accumulate_scans = 10;  // as build-map and the server's default elevation map
    bool odometry = true;       // the poses the robot sent
    int scale = 4;              // elevation cells -> pixels
};

// BAD_INPUT when the map has no stored geometry (format 1) or a frame cannot be read; the
// number of PNGs written otherwise.
Result<int> WriteLiveViews(const std::string& dataset_dir, const std::string& run,
                           const std::string& map_path, const std::vector<QueryRecord>& records,
                           const LiveViewOptions& options);

}  // namespace coral::clienttool
