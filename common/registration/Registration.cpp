#include "common/registration/Registration.hpp"

#include <cmath>

namespace coral {
namespace {

bool SameWindow(const ElevationImageConfig& a, const ElevationImageConfig& b) {
    return a.rows == b.rows && a.cols == b.cols && a.forward == b.forward &&
           std::abs(a.cell_size_m - b.cell_size_m) < 1e-9;
}

double Score(const RefineResult& r) { return r.ok ? r.overlap * r.inlier_share : -1.0; }

}  // namespace

PlaceFields::PlaceFields(const ElevationImage& image, const RefineOptions& refine)
    : raw(image),
      coarse(image, refine.coarse_smooth_cells),
      fine(image, refine.fine_smooth_cells),
      config(image.config),
      T_lidar_window(image.T_lidar_window) {}

Result<RegistrationResult> RegisterElevation(const PlaceFields& place, const ElevationImage& query,
                                             const RegistrationOptions& o) {
    if (!SameWindow(place.config, query.config))
        return Status::BadInput(
            "registration needs the same elevation window for the place and the query");
    if (query.grey.rows != query.config.rows || query.grey.cols != query.config.cols ||
        query.grey.type() != CV_8UC1)
        return Status::BadInput("registration: the query has no grey image of its window size");
    const HeightField q(query);
    RegistrationResult best;
    double best_score = -2.0;
    const std::vector<CoarseCandidate> candidates = CoarseRegister(place.raw, q, o.coarse);
    // Candidates compared after the smoothed level (a street looks much the same turned by 180
    // degrees, so the coarse peak alone may pick the wrong one), then the best refined fully.
    int chosen = -1;
    for (size_t i = 0; i < candidates.size() && static_cast<int>(i) < o.refine_candidates; ++i) {
        const RefineResult r =
            RefinePose(place.coarse, place.fine, q, candidates[i].pose, o.refine, false);
        if (Score(r) <= best_score) continue;
        best_score = Score(r);
        best.coarse = candidates[i];
        best.pose = r.pose;
        chosen = static_cast<int>(i);
    }
    if (chosen < 0) return best;
    const RefineResult r = RefinePose(place.coarse, place.fine, q, best.pose, o.refine, true);
    best.ok = r.ok;
    best.refine = r;
    best.pose = r.pose;
    best.z_m = r.z_m;
    if (!best.ok) return best;
    best.coarse_shift_m = (best.pose.t - best.coarse.pose.t).norm();
    best.coarse_turn_rad = std::abs(WrapAngle(best.pose.yaw_rad - best.coarse.pose.yaw_rad));
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(best.pose.yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    T.translation() << best.pose.t.x(), best.pose.t.y(), best.z_m;
    best.T_place_window_query_window = T;
    best.T_place_query = place.T_lidar_window * T * query.T_lidar_window.inverse();
    return best;
}

Result<RegistrationResult> RegisterElevation(const ElevationImage& place,
                                             const ElevationImage& query,
                                             const RegistrationOptions& o) {
    if (place.grey.rows != place.config.rows || place.grey.cols != place.config.cols ||
        place.grey.type() != CV_8UC1)
        return Status::BadInput("registration: the place has no grey image of its window size");
    return RegisterElevation(PlaceFields(place, o.refine), query, o);
}

}  // namespace coral
