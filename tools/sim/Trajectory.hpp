#pragma once
// Runs along the town's closed route: lane offset, speed changes, terrain-following attitude,
// optional reverse direction, and a drifting odometry estimate beside the ground truth.
#include <Eigen/Geometry>
#include <vector>

#include "tools/sim/Town.hpp"

namespace coral::sim {

struct TrajectoryOptions {
    int frames = 300;
    double frame_spacing_m = 2.0;  // mean distance between frames (frames at a fixed interval)
    double cruise_speed_mps = 8.0;
    double speed_variation = 0.3;  // +- fraction, varies along the route and per run
    double lane_offset_m = 1.75;   // right of the street centre line
    double lane_jitter_m = 0.4;    // per-run lateral offset range (+-)
    double odom_drift = 0.01;      // odometry error per distance travelled (0 = exact)
    double mount_height_m = 1.73;  // LiDAR above the ground
};

struct RunTrajectory {
    std::vector<double> times_s;
    std::vector<Eigen::Isometry3d> T_world_lidar;       // ground truth
    std::vector<Eigen::Isometry3d> T_world_lidar_odom;  // drifting estimate (starts at truth)
};

// The route as a dense closed polyline with rounded corners (centre line of the streets).
class Route {
  public:
    explicit Route(const Town& town, double corner_radius_m = 7.0);
    double length() const { return s_.back(); }
    // Position and unit tangent at arc length s (wraps around); reverse flips the direction.
    Eigen::Vector2d At(double s, Eigen::Vector2d* tangent = nullptr) const;
    // Distance from s to the nearest corner along the route.
    double DistanceToCorner(double s) const;

  private:
    std::vector<Eigen::Vector2d> p_;
    std::vector<double> s_;
    std::vector<double> corner_s_;
};

// Run `run_index` (seeded by world seed + run) forward or in reverse.
RunTrajectory PlanRun(const Town& town, const TrajectoryOptions& options, int run_index,
                      bool reverse);

}  // namespace coral::sim
