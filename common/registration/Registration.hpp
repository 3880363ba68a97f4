#pragma once
// Registration of a query's elevation image against a place's (issue 14): coarse yaw and x/y
// (CoarseRegistration), refined to a sub-cell pose (RefineRegistration) from the best coarse
// candidates, with the unit-free signals a verification decision needs.
#include <Eigen/Geometry>

#include "common/core/Status.hpp"
#include "common/registration/CoarseRegistration.hpp"
#include "common/registration/RefineRegistration.hpp"

namespace coral {

struct RegistrationOptions {
    CoarseOptions coarse;
    RefineOptions refine;
    int refine_candidates = 4;  // coarse candidates refined on the smoothed level; the best is
                                // then refined on the sharp one
    // Gauss-Newton steps per candidate on the smoothed level when comparing them (the chosen
    // one then gets refine.iterations per level). 3: the same verified matches, precision,
    // re-ranked recall and pose errors as 6 on tour4 (docs/eval.md), 0.1 ms less
    // per registration.
    int candidate_iterations = 3;
    // The reported pose: PolishPose with this proximity radius [m] from the refined pose (0 =
    // the refined pose as it is). The verification signals come from the refinement before.
    double pose_proximity_m = 12.0;
};

struct RegistrationResult {
    bool ok = false;  // a pose was estimated (false: too little overlap to solve)
    Pose2 pose;       // query window -> place window (refined, then polished)
    double z_m = 0.0;
    Eigen::Isometry3d T_place_window_query_window = Eigen::Isometry3d::Identity();
    // Place LiDAR <- query LiDAR: T_lidar_window(place) * T_window * T_lidar_window(query)^-1.
    Eigen::Isometry3d T_place_query = Eigen::Isometry3d::Identity();
    CoarseCandidate coarse;  // the candidate the result was refined from
    RefineResult refine;
    double coarse_shift_m = 0.0;   // refined (before the polish) vs coarse translation [m]
    double coarse_turn_rad = 0.0;  // refined vs coarse yaw [rad]
};

// Both images must share their window geometry (rows, cols, cell size, centred or forward);
// BAD_INPUT otherwise.
Result<RegistrationResult> RegisterElevation(const ElevationImage& place,
                                             const ElevationImage& query,
                                             const RegistrationOptions& options = {});

// The place's side made once (a map place is registered against many queries): heights as
// stored, smoothed for the two refinement levels, and the coarse view.
struct PlaceFields {
    explicit PlaceFields(const ElevationImage& image, const RegistrationOptions& options = {});
    PlaceFields(const PlaceFields&) = delete;  // the view points into `raw`
    PlaceFields& operator=(const PlaceFields&) = delete;
    HeightField raw, coarse, fine;
    CoarseView view;
    ElevationImageConfig config;
    Eigen::Isometry3d T_lidar_window;
};

// The query's side made once (a query is registered against its top-k candidates).
struct QueryFields {
    explicit QueryFields(const ElevationImage& image, const RegistrationOptions& options = {});
    QueryFields(const QueryFields&) = delete;
    QueryFields& operator=(const QueryFields&) = delete;
    HeightField field;
    CoarseView view;
    RefineQuery cells;
    ElevationImageConfig config;
    Eigen::Isometry3d T_lidar_window;
};

// The images' grey must match their window (BAD_INPUT otherwise); check before making fields.
Status CheckRegistrable(const ElevationImage& image, const char* role);

Result<RegistrationResult> RegisterElevation(const PlaceFields& place, const QueryFields& query,
                                             const RegistrationOptions& options = {});

}  // namespace coral
