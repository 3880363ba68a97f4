#include "common/registration/Registration.hpp"

#include <cmath>
#include <string>

namespace coral {
namespace {

bool SameWindow(const ElevationImageConfig& a, const ElevationImageConfig& b) {
    return a.rows == b.rows && a.cols == b.cols && a.forward == b.forward &&
           std::abs(a.cell_size_m - b.cell_size_m) < 1e-9;
}

double Score(const RefineResult& r) { return r.ok ? r.overlap * r.inlier_share : -1.0; }

}  // namespace

PlaceFields::PlaceFields(const ElevationImage& image, const RegistrationOptions& o)
    : raw(image, 0.0, false),
      coarse(image, o.refine.coarse_smooth_cells),
      fine(image, o.refine.fine_smooth_cells),
      view(raw, o.coarse),
      config(image.config),
      T_lidar_window(image.T_lidar_window) {}

QueryFields::QueryFields(const ElevationImage& image, const RegistrationOptions& o)
    : field(image, 0.0, false),
      view(field, o.coarse),
      cells(field, o.refine),
      config(image.config),
      T_lidar_window(image.T_lidar_window) {}

Status CheckRegistrable(const ElevationImage& image, const char* role) {
    if (image.grey.rows != image.config.rows || image.grey.cols != image.config.cols ||
        image.grey.type() != CV_8UC1 || image.config.rows < 4 || image.config.cols < 4)
        return Status::BadInput(std::string("registration: the ") + role +
                                " has no grey image of its window size");
    return Status::Ok();
}

Result<RegistrationResult> RegisterElevation(const PlaceFields& place, const QueryFields& query,
                                             const RegistrationOptions& o) {
    if (!SameWindow(place.config, query.config) || place.raw.rows() != query.field.rows() ||
        place.raw.cols() != query.field.cols())
        return Status::BadInput(
            "registration needs the same elevation window for the place and the query");
    RegistrationResult best;
    double best_score = -2.0;
    const std::vector<CoarseCandidate> candidates =
        CoarseRegister(place.view, query.view, o.coarse);
    // Candidates compared after the smoothed level (a street looks much the same turned by 180
    // degrees, so the coarse peak alone may pick the wrong one), then the best refined fully.
    int chosen = -1;
    RefineOptions compare = o.refine;
    compare.iterations = o.candidate_iterations;
    for (size_t i = 0; i < candidates.size() && static_cast<int>(i) < o.refine_candidates; ++i) {
        const RefineResult r =
            RefinePose(place.coarse, place.fine, query.cells, candidates[i].pose, compare, false);
        if (Score(r) <= best_score) continue;
        best_score = Score(r);
        best.coarse = candidates[i];
        best.pose = r.pose;
        chosen = static_cast<int>(i);
    }
    if (chosen < 0) return best;
    const RefineResult r =
        RefinePose(place.coarse, place.fine, query.cells, best.pose, o.refine, true);
    best.ok = r.ok;
    best.refine = r;
    best.pose = r.pose;
    best.z_m = r.z_m;
    if (!best.ok) return best;
    best.coarse_shift_m = (best.pose.t - best.coarse.pose.t).norm();
    best.coarse_turn_rad = std::abs(WrapAngle(best.pose.yaw_rad - best.coarse.pose.yaw_rad));
    if (o.pose_proximity_m > 0)
        PolishPose(place.fine, query.cells, o.refine, o.pose_proximity_m, best.pose, best.z_m);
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
    if (Status s = CheckRegistrable(place, "place"); !s.ok()) return s;
    if (Status s = CheckRegistrable(query, "query"); !s.ok()) return s;
    return RegisterElevation(PlaceFields(place, o), QueryFields(query, o), o);
}

}  // namespace coral
