#pragma once
// Refinement of a coarse pose to a sub-cell one: Gauss-Newton on the height differences
// (Lucas-Kanade on elevation images) over x, y, yaw and a height offset z, with Huber weights
// so that cars and people that moved between the two passes count less; coarse to fine over a
// smoothed and a sharp copy of the place's heights. PolishPose then refines the pose once more
// with proximity weights (the cells both robots saw from near count most).
#include <vector>

#include "common/registration/HeightField.hpp"
#include "common/registration/Pose2.hpp"

namespace coral {

struct RefineOptions {
    int iterations = 6;      // per level (fewer once the step is tiny)
    double huber_m = 0.25;   // residual [m] beyond which a cell's weight falls as 1/|r|
    double inlier_m = 0.30;  // |residual| counted as agreeing [m]
    double coarse_smooth_cells = 1.5;
    double fine_smooth_cells = 0.5;
    int cell_step = 1;         // use every n-th cell in each direction (fine level)
    int coarse_cell_step = 2;  // the same on the smoothed level
    // A cell at distance a from the query's origin and b from the place's weighs
    // 1 / (1 + (a^2 + b^2) / (2 r^2)) beside its Huber weight, r = proximity_m (0 = all alike).
    double proximity_m = 0.0;
};

struct RefineResult {
    Pose2 pose;                 // query window -> place window
    double z_m = 0.0;           // height of the query window's origin in the place window [m]
    int query_cells = 0;        // valid query cells used
    int overlap_cells = 0;      // of them, landing on valid place cells at the final pose
    double overlap = 0.0;       // overlap_cells / query_cells
    double inlier_share = 0.0;  // of the overlap, |residual| <= inlier_m
    double rms_m = 0.0;         // of the inlier residuals [m]
    // Smallest / largest eigenvalue of the x/y information: near 0 when only one direction is
    // constrained (a straight corridor of walls with nothing across it).
    double translation_conditioning = 0.0;
    int iterations = 0;
    bool ok = false;  // false when too few cells overlap for the system to be solved
};

// Window-frame x, y and height of query cells, one array each (the refinement's passes read
// them as streams).
struct QueryCells {
    std::vector<double> x, y, z;
    size_t size() const { return x.size(); }
};

// The query's valid cells, made once per query: every cell (for the signals), every
// cell_step-th and every coarse_cell_step-th row and column.
struct RefineQuery {
    RefineQuery(const HeightField& query, const RefineOptions& options = {});
    QueryCells all, fine, coarse;
};

// `place_fine`, `place_coarse`: the place's heights at fine and coarse smoothing (HeightField with
// fine_smooth_cells / coarse_smooth_cells), made once per place.
// fine_level false: the smoothed level only (to compare candidates cheaply); overlap and inliers
// are still measured on place_fine, the conditioning is left 0.
RefineResult RefinePose(const HeightField& place_coarse, const HeightField& place_fine,
                        const RefineQuery& query, const Pose2& initial,
                        const RefineOptions& options = {}, bool fine_level = true);

// Gauss-Newton on the sharp level only, from (pose, z_m), with proximity weights of radius
// proximity_m (RefineOptions::proximity_m). Far cells were seen sparsely and from one side only,
// differently on a pass the other way, and pull the estimate towards zero offset; near ones fix
// the pose better (tour4 reversed cross-run median 0.317 -> 0.260 m at 8 m) but, weighted, also
// fit wrong places better, so the verification's signals stay those of RefinePose. False (pose
// and z_m untouched) when the system cannot be solved.
bool PolishPose(const HeightField& place_fine, const RefineQuery& query, const RefineOptions& o,
                double proximity_m, Pose2& pose, double& z_m);

}  // namespace coral
