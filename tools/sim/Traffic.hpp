#pragma once
// Per-run dynamic objects, deterministic from the world seed and the run index: cars parked in
// the town's parking slots (some always there, some per run), cars driving along the streets and
// pedestrians on the sidewalks.
#include <vector>

#include "tools/sim/World.hpp"

namespace coral::sim {

struct TrafficOptions {
    double density = 1.0;          // 0 = empty streets; scales moving cars and pedestrians
    double parked_fraction = 0.6;  // of the parking slots occupied in a run
};

class Traffic {
  public:
    Traffic(const Town& town, const TrafficOptions& options, int run_index);
    // Objects at time t [s] within max_distance_m of `ego_xy`; those within keep_out_m are left
    // out (the ego vehicle's own space).
    std::vector<DynamicObject> At(double t_s, const Eigen::Vector2d& ego_xy,
                                  double keep_out_m = 7.0, double max_distance_m = 150.0) const;
    size_t NumAgents() const { return agents_.size(); }

  private:
    struct Agent {
        DynamicObject object;
        bool moving = false;
        int orient = 0;      // 0: along y (line x = coord), 1: along x
        double coord = 0.0;  // line coordinate incl. lane offset
        double from = 0.0, to = 0.0, s0 = 0.0, speed = 0.0;  // along-street extent and motion
        int dir = 1;
    };
    const Town& town_;
    std::vector<Agent> agents_;
};

}  // namespace coral::sim
