#pragma once
// A long tour through the town's street grid (the `tour` route mode of coral sim): a seeded
// walk over the intersections of the town's inner region that never turns back on itself,
// prefers streets it has driven least and, among those, streets it has driven only the other
// way, so that one run passes the same streets several times in both directions (like KITTI
// 08). Pure data: the corners of an open polyline along street centre lines.
#include <Eigen/Core>
#include <vector>

#include "tools/sim/Town.hpp"

namespace coral::sim {

struct TourStats {
    double length_m = 0.0;
    double distinct_street_m = 0.0;  // street length driven at least once
    double both_ways_m = 0.0;        // street length driven in both directions
};

// Corners of a tour at least `length_m` long, starting at the first corner of the town's loop.
// Deterministic in the town's seed.
std::vector<Eigen::Vector2d> PlanTour(const Town& town, double length_m,
                                      TourStats* stats = nullptr);

}  // namespace coral::sim
