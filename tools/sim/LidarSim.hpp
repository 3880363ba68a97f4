#pragma once
// Spinning multi-beam LiDAR: one ray per (azimuth step, beam) from the LiDAR origin, range noise,
// random and grazing-angle dropout, intensity from the material reflectivity and incidence.
#include <cstdint>
#include <vector>

#include "common/core/Types.hpp"
#include "tools/sim/Sensors.hpp"
#include "tools/sim/World.hpp"

namespace coral::sim {

struct LidarScan {
    LidarCloud points;                // LiDAR frame (x forward, y left, z up)
    std::vector<int32_t> object_ids;  // per point (static id, dynamic id)
    std::vector<uint16_t> beams;      // per point, 0 = top beam
};

struct LidarNoise {
    uint64_t seed = 0;          // per frame; same seed -> same scan
    bool snow_clutter = false;  // spurious near returns from falling snow
    bool enabled = true;        // false: exact ranges, no dropout (for geometry tests)
};

LidarScan RenderLidar(const World& world, Season season, const DynamicScene* dynamics,
                      const Eigen::Isometry3d& T_world_lidar, const LidarModel& model,
                      const LidarNoise& noise);

}  // namespace coral::sim
