#include "common/elevation/ElevationMap.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "common/core/CpuClones.hpp"
#include "common/elevation/SensorModel.hpp"

namespace coral {

namespace {

constexpr double kPi = 3.14159265358979323846;

std::string Fmt(double v) {
    std::ostringstream s;
    s.precision(4);
    s << v;
    return s.str();
}

}  // namespace

Status ElevationMapConfig::Validate() const {
    auto bad = [](const std::string& m) { return Status::BadInput("elevation map config: " + m); };
    if (!(cell_size_m > 0.0)) return bad("cell_size_m must be > 0");
    if (size_cells < 8 || size_cells > 8192) return bad("size_cells must be in [8, 8192]");
    if (sensor_min_radius_m < 0 || sensor_beam_constant_m < 0 || sensor_beam_angle_rad < 0)
        return bad("sensor noise constants must be >= 0");
    if (!(min_range_m >= 0.0) || !(max_range_m > min_range_m))
        return bad("need 0 <= min_range_m < max_range_m");
    if (!(max_point_height_m > min_point_height_m))
        return bad("need min_point_height_m < max_point_height_m");
    if (!(min_variance_m2 > 0.0) || !(max_variance_m2 > min_variance_m2))
        return bad("need 0 < min_variance_m2 < max_variance_m2");
    if (!(mahalanobis_gate > 0.0)) return bad("mahalanobis_gate must be > 0");
    if (!(stale_time_s >= 0.0)) return bad("stale_time_s must be >= 0");
    if (!(motion_variance_per_m >= 0.0)) return bad("motion_variance_per_m must be >= 0");
    if (!(ray_clear_sigmas >= 0.0) || !(ray_clear_margin_m >= 0.0) || !(ray_end_margin_m >= 0.0))
        return bad("ray_clear_sigmas, ray_clear_margin_m and ray_end_margin_m must be >= 0");
    if (ray_azimuth_bins < 8 || ray_azimuth_bins > 65536)
        return bad("ray_azimuth_bins must be in [8, 65536]");
    if (!(max_pose_jump_m > 0.0) || !(max_pose_jump_deg > 0.0))
        return bad("max_pose_jump_m and max_pose_jump_deg must be > 0");
    if (!(reset_time_backwards_s >= 0.0)) return bad("reset_time_backwards_s must be >= 0");
    return Status::Ok();
}

ElevationMap::ElevationMap(const ElevationMapConfig& config) : config_(config) {
    ThrowIfError(config_.Validate());
    const size_t n = static_cast<size_t>(config_.size_cells);
    cells_.assign(n * n, ElevationCell{});
    clearance_.assign(n * n, 0.f);
}

void ElevationMap::Reset() {
    std::fill(cells_.begin(), cells_.end(), ElevationCell{});
    origin_x_ = origin_y_ = offset_x_ = offset_y_ = 0;
    scans_ = 0;
    last_stamp_ = 0;
    last_pose_ = Eigen::Isometry3d::Identity();
}

int ElevationMap::NumObservedCells() const {
    int n = 0;
    for (const auto& c : cells_) n += c.count > 0;
    return n;
}

Eigen::Vector2d ElevationMap::CellCentreAt(double x_world, double y_world) const {
    const double r = config_.cell_size_m;
    return {(std::floor(x_world / r) + 0.5) * r, (std::floor(y_world / r) + 0.5) * r};
}

namespace {

// ElevationMap::HeightsAt's loop, with restrict parameters (GCC vectorises it only with them,
// and its floor only without trapping math, which common/elevation/CMakeLists.txt turns off).
// CellAt's arithmetic: floor(x / cell) minus the origin is an integer, exact in doubles, so the
// bounds test on it is CellAt's; a point outside reads cell 0 and is no hit.
CORAL_CPU_CLONES void HeightsLoop(const double* __restrict x, const double* __restrict y, size_t n,
                                  const ElevationCell* __restrict cells, int size, double inv,
                                  double origin_x, double origin_y, int offset_x, int offset_y,
                                  float* __restrict height, int* __restrict hit) {
    const double end = size;
    for (size_t i = 0; i < n; ++i) {
        const double fx = std::floor(x[i] * inv) - origin_x;
        const double fy = std::floor(y[i] * inv) - origin_y;
        const int in = (fx >= 0.0) & (fy >= 0.0) & (fx < end) & (fy < end);
        int sx = static_cast<int>(in * fx) + offset_x;  // a select, written so that it vectorises
        int sy = static_cast<int>(in * fy) + offset_y;
        sx -= (sx >= size) * size;
        sy -= (sy >= size) * size;
        const ElevationCell& c = cells[sy * size + sx];
        height[i] = c.height_m;
        hit[i] = in & (c.count > 0);
    }
}

}  // namespace

void ElevationMap::HeightsAt(const double* x_world, const double* y_world, size_t n, float* height,
                             int* hit) const {
    // The loop's select multiplies by 0, which keeps a NaN or an infinity: such points take
    // CellAt one by one (no caller passes them; a window of a pose that is not finite would).
    bool finite = true;
    for (size_t i = 0; i < n; ++i) finite &= std::isfinite(x_world[i]) & std::isfinite(y_world[i]);
    if (!finite) {
        for (size_t i = 0; i < n; ++i) {
            const ElevationCell* c = CellAt(x_world[i], y_world[i]);
            height[i] = c ? c->height_m : 0.f;
            hit[i] = c ? 1 : 0;
        }
        return;
    }
    HeightsLoop(x_world, y_world, n, cells_.data(), config_.size_cells, 1.0 / config_.cell_size_m,
                origin_x_, origin_y_, offset_x_, offset_y_, height, hit);
    for (size_t i = 0; i < n; ++i) height[i] = hit[i] ? height[i] : 0.f;
}

Status ElevationMap::CheckInput(PointView cloud, const Eigen::Isometry3d& T_world_lidar,
                                TimestampNs stamp, const std::optional<PoseCovariance>& covariance,
                                std::string& reset_reason) const {
    const Eigen::Matrix4d& M = T_world_lidar.matrix();
    if (!M.allFinite()) return Status::BadInput("scan pose has non-finite values");
    const Eigen::Matrix3d R = T_world_lidar.linear();
    if ((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-3 || R.determinant() < 0)
        return Status::BadInput("scan pose rotation is not a rotation matrix");
    if (covariance) {
        if (!covariance->allFinite())
            return Status::BadInput("pose covariance has non-finite values");
        for (int i = 0; i < 6; ++i)
            if ((*covariance)(i, i) < 0)
                return Status::BadInput("pose covariance has a negative diagonal entry");
    }
    if (scans_ == 0) return Status::Ok();
    if (stamp <= last_stamp_) {
        const double back_s = static_cast<double>(last_stamp_ - stamp) * 1e-9;
        if (back_s > config_.reset_time_backwards_s) {
            reset_reason = "scan stamp went back " + Fmt(back_s) + " s (limit " +
                           Fmt(config_.reset_time_backwards_s) + " s): map reset";
            return Status::Ok();
        }
        return Status::BadInput("scan stamp " + std::to_string(stamp) +
                                " ns is not after the previous scan's " +
                                std::to_string(last_stamp_) + " ns");
    }
    const double jump_m = (T_world_lidar.translation() - last_pose_.translation()).norm();
    const double jump_deg =
        Eigen::AngleAxisd(last_pose_.linear().transpose() * R).angle() * 180.0 / kPi;
    if (jump_m > config_.max_pose_jump_m || jump_deg > config_.max_pose_jump_deg) {
        const std::string what = "pose jumped " + Fmt(jump_m) + " m / " + Fmt(jump_deg) +
                                 " deg since the last scan (limits " +
                                 Fmt(config_.max_pose_jump_m) + " m / " +
                                 Fmt(config_.max_pose_jump_deg) + " deg)";
        if (config_.on_pose_jump == JumpPolicy::kReject) return Status::BadInput(what);
        reset_reason = what + ": map reset";
    }
    (void)cloud;
    return Status::Ok();
}

Result<ScanReport> ElevationMap::Integrate(PointView cloud, const Eigen::Isometry3d& T_world_lidar,
                                           TimestampNs stamp,
                                           const std::optional<PoseCovariance>& covariance) {
    ScanReport report;
    std::string reset_reason;
    Status st = CheckInput(cloud, T_world_lidar, stamp, covariance, reset_reason);
    if (!st.ok()) return st;
    if (!reset_reason.empty()) {
        Reset();
        report.map_reset = true;
        report.reset_reason = reset_reason;
    }
    report.points_in = static_cast<int>(cloud.size());
    if (scans_ > 0)
        MotionUpdate((T_world_lidar.translation() - last_pose_.translation()).norm(), report);
    Recentre(T_world_lidar.translation());
    if (config_.ray_tracing && scans_ > 0) RayTrace(cloud, T_world_lidar, report);
    Fuse(cloud, T_world_lidar, stamp, covariance, report);
    ++scans_;
    last_stamp_ = stamp;
    last_pose_ = T_world_lidar;
    return report;
}

CORAL_CPU_CLONES void ElevationMap::MotionUpdate(double distance_m, ScanReport& report) {
    const float add = static_cast<float>(distance_m * config_.motion_variance_per_m);
    if (!(add > 0.f)) return;
    const float max_var = static_cast<float>(config_.max_variance_m2);
    for (auto& c : cells_) {
        if (c.count == 0) continue;
        c.variance_m2 += add;
        if (c.variance_m2 > max_var) {
            c = ElevationCell{};
            ++report.cells_forgotten;
        }
    }
}

void ElevationMap::Recentre(const Eigen::Vector3d& p_world) {
    const int n = config_.size_cells;
    const double inv = 1.0 / config_.cell_size_m;
    const int want_x = static_cast<int>(std::floor(p_world.x() * inv)) - n / 2;
    const int want_y = static_cast<int>(std::floor(p_world.y() * inv)) - n / 2;
    const int dx = want_x - origin_x_;
    const int dy = want_y - origin_y_;
    if (dx == 0 && dy == 0) return;
    if (scans_ == 0 || std::abs(dx) >= n || std::abs(dy) >= n) {
        if (scans_ > 0) std::fill(cells_.begin(), cells_.end(), ElevationCell{});
        origin_x_ = want_x;
        origin_y_ = want_y;
        offset_x_ = offset_y_ = 0;
        return;
    }
    // Columns (x) leaving on one side are reused on the other: clear them in place.
    if (dx != 0) {
        const int first = dx > 0 ? 0 : n + dx;
        const int count = std::abs(dx);
        for (int k = 0; k < count; ++k) {
            const int sx = (offset_x_ + first + k) % n;
            for (int sy = 0; sy < n; ++sy) cells_[sy * n + sx] = ElevationCell{};
        }
        offset_x_ = ((offset_x_ + dx) % n + n) % n;
        origin_x_ = want_x;
    }
    if (dy != 0) {
        const int first = dy > 0 ? 0 : n + dy;
        const int count = std::abs(dy);
        for (int k = 0; k < count; ++k) {
            const int sy = (offset_y_ + first + k) % n;
            std::fill_n(cells_.begin() + static_cast<size_t>(sy) * n, n, ElevationCell{});
        }
        offset_y_ = ((offset_y_ + dy) % n + n) % n;
        origin_y_ = want_y;
    }
}

CORAL_CPU_CLONES void ElevationMap::Fuse(PointView cloud, const Eigen::Isometry3d& T_world_lidar,
                                         TimestampNs stamp,
                                         const std::optional<PoseCovariance>& covariance,
                                         ScanReport& report) {
    const int n = config_.size_cells;
    const float res = static_cast<float>(config_.cell_size_m);
    const float inv_res = 1.f / res;
    const Eigen::Matrix3f R = T_world_lidar.linear().cast<float>();
    // LiDAR position relative to the grid's local origin keeps float precision far from 0.
    const float base_x =
        static_cast<float>(T_world_lidar.translation().x() - origin_x_ * config_.cell_size_m);
    const float base_y =
        static_cast<float>(T_world_lidar.translation().y() - origin_y_ * config_.cell_size_m);
    const float lidar_z = static_cast<float>(T_world_lidar.translation().z());
    const float min_r2 = static_cast<float>(config_.min_range_m * config_.min_range_m);
    const float max_r2 = static_cast<float>(config_.max_range_m * config_.max_range_m);
    const float min_h = static_cast<float>(config_.min_point_height_m);
    const float max_h = static_cast<float>(config_.max_point_height_m);
    const float floor_var = static_cast<float>(config_.min_variance_m2);
    const float gate2 = static_cast<float>(config_.mahalanobis_gate * config_.mahalanobis_gate);
    const TimestampNs stale_ns = static_cast<TimestampNs>(config_.stale_time_s * 1e9);
    const HeightVarianceModel variance_of(
        {config_.sensor_min_radius_m, config_.sensor_beam_constant_m,
         config_.sensor_beam_angle_rad},
        T_world_lidar.linear(), covariance);

    // Pass 1 (no branches on the data, vectorisable): cell, height and variance per point.
    const size_t count = cloud.size();
    fuse_index_.resize(count);
    fuse_z_.resize(count);
    fuse_var_.resize(count);
    const float fn = static_cast<float>(n);
    const int off_x = offset_x_;  // locals: stores to the scratch arrays cannot alias them
    const int off_y = offset_y_;
    int* out_index = fuse_index_.data();
    float* out_z = fuse_z_.data();
    float* out_var = fuse_var_.data();
    for (size_t i = 0; i < count; ++i) {
        const LidarPoint& pt = cloud[i];
        const Eigen::Vector3f p(pt.x, pt.y, pt.z);
        const Eigen::Vector3f q = R * p;
        const float r2 = q.x() * q.x() + q.y() * q.y();
        const float gx = (base_x + q.x()) * inv_res;
        const float gy = (base_y + q.y()) * inv_res;
        // NaN fails every comparison, so non-finite points drop out here.
        const bool use = (r2 >= min_r2) & (r2 <= max_r2) & (q.z() >= min_h) & (q.z() <= max_h) &
                         (gx >= 0.f) & (gx < fn) & (gy >= 0.f) & (gy < fn);
        int sx = static_cast<int>(use ? gx : 0.f);  // truncation = floor for gx >= 0
        int sy = static_cast<int>(use ? gy : 0.f);
        sx += off_x;
        sx -= sx >= n ? n : 0;
        sy += off_y;
        sy -= sy >= n ? n : 0;
        out_index[i] = use ? sy * n + sx : -1;
        out_z[i] = lidar_z + q.z();
        out_var[i] = variance_of(p, q);
    }

    // Pass 2: the cell updates, in scan order.
    int used = 0, fused = 0, replaced = 0, ignored = 0;
    for (size_t i = 0; i < count; ++i) {
        const int idx = fuse_index_[i];
        if (idx < 0) continue;
        ++used;
        const float z = fuse_z_[i];
        const float var_p = std::max(fuse_var_[i], 0.f);
        ElevationCell& c = cells_[idx];
        const float diff = z - c.height_m;
        const float innovation_var = c.variance_m2 + var_p;
        const bool empty = c.count == 0;
        if (!empty && diff * diff <= gate2 * innovation_var) {
            // Eq. 2: variance-weighted height, product-over-sum variance.
            const float inv = 1.f / innovation_var;
            c.height_m = (var_p * c.height_m + c.variance_m2 * z) * inv;
            c.variance_m2 = std::max(var_p * c.variance_m2 * inv, floor_var);
            c.stamp = stamp;
            ++c.count;
            ++fused;
        } else if (empty || diff > 0.f || stamp - c.stamp > stale_ns) {
            // New cell; or beyond the gate: keep the higher surface, a lower one replaces a
            // stale cell.
            c.height_m = z;
            c.variance_m2 = std::max(var_p, floor_var);
            c.stamp = stamp;
            c.count = 1;
            fused += empty;
            replaced += !empty;
        } else {
            ++ignored;
        }
    }
    report.points_used += used;
    report.points_fused += fused;
    report.points_replaced += replaced;
    report.points_ignored += ignored;
}

}  // namespace coral
