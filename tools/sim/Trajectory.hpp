#pragma once
// Runs along the town's closed route (loop mode) or a long tour through its streets (tour mode,
// tools/sim/Tour.hpp): lane offset, speed changes, terrain-following attitude, optional reverse
// direction, and a drifting odometry estimate beside the ground truth.
#include <Eigen/Geometry>
#include <vector>

#include "tools/sim/Town.hpp"

namespace coral::sim {

enum class RouteMode {
    kLoop,  // laps of the closed loop around a group of blocks
    kTour,  // one long tour through the inner streets, revisiting them both ways
};
const char* ToString(RouteMode mode);  // "loop", "tour"

struct TrajectoryOptions {
    RouteMode route_mode = RouteMode::kLoop;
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

// The route as a dense polyline with rounded corners (centre line of the streets): the town's
// closed loop, or an open polyline through given corners.
class Route {
  public:
    explicit Route(const Town& town, double corner_radius_m = 7.0);
    Route(const std::vector<Eigen::Vector2d>& corners, bool closed, double corner_radius_m = 7.0);
    double length() const { return s_.back(); }
    // Position and unit tangent at arc length s (wraps around a closed route, clamped to an
    // open one).
    Eigen::Vector2d At(double s, Eigen::Vector2d* tangent = nullptr) const;
    // Distance from s to the nearest corner along the route.
    double DistanceToCorner(double s) const;

  private:
    bool closed_ = true;
    std::vector<Eigen::Vector2d> p_;
    std::vector<double> s_;
    std::vector<double> corner_s_;
};

// Run `run_index` (seeded by world seed + run) forward or in reverse.
RunTrajectory PlanRun(const Town& town, const TrajectoryOptions& options, int run_index,
                      bool reverse);

}  // namespace coral::sim
