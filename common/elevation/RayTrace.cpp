// Ray tracing of dynamic objects (paper Sec. III-A; GEM: clear a cell whose obstacle height
// minus 3 sigma lies above a ray passing through it to a later return).
//
// All rays of a scan start at the LiDAR, so within one azimuth sector only the lowest ray at
// each distance matters: in the vertical plane a ray is z = z_lidar + slope * d for d up to its
// return. Rays are binned by (azimuth sector, distance of their end); a suffix minimum over the
// distance bins gives the lowest slope still present at every distance; then one integer 2D DDA
// per sector walks the grid once and clears what lies above that lower envelope. This visits
// each sector's cells once instead of every ray's cells (~1,500 walks instead of ~120,000).
#include <algorithm>
#include <cmath>
#include <limits>

#include "common/core/CpuClones.hpp"
#include "common/elevation/ElevationMap.hpp"

namespace coral {

namespace {

constexpr float kPiF = 3.14159265358979f;

// atan2 with |error| < 1e-5 rad (polynomial in min/max); only bins sectors.
// Branch-free so that the per-point loop vectorises.
inline float FastAtan2(float y, float x) {
    const float ax = std::fabs(x);
    const float ay = std::fabs(y);
    const float mx = std::max(std::max(ax, ay), 1e-30f);
    const float a = std::min(ax, ay) / mx;
    const float s = a * a;
    float r = ((-0.0464964749f * s + 0.15931422f) * s - 0.327622764f) * s * a + a;
    r = ay > ax ? 0.5f * kPiF - r : r;
    r = x < 0.f ? kPiF - r : r;
    return y < 0.f ? -r : r;
}

}  // namespace

CORAL_CPU_CLONES void ElevationMap::RayTrace(PointView cloud,
                                             const Eigen::Isometry3d& T_world_lidar,
                                             ScanReport& report) {
    const int n = config_.size_cells;
    const float res = static_cast<float>(config_.cell_size_m);
    const float inv_res = 1.f / res;
    const int sectors = config_.ray_azimuth_bins;
    const int bins = static_cast<int>(std::ceil(config_.max_range_m * inv_res)) + 2;
    const float inf = std::numeric_limits<float>::infinity();
    // envelope_[bin * sectors + sector]: neighbouring returns of one ring share a distance bin
    // and neighbouring sectors, so the writes below stay in a few cache lines.
    envelope_.assign(static_cast<size_t>(sectors) * bins, inf);

    const Eigen::Matrix3f R = T_world_lidar.linear().cast<float>();
    const float min_r2 = static_cast<float>(config_.min_range_m * config_.min_range_m);
    const float max_r2 = static_cast<float>(config_.max_range_m * config_.max_range_m);
    const float end_margin = static_cast<float>(config_.ray_end_margin_m);
    const float sector_scale = sectors / (2.f * kPiF);
    // Pass 1 (vectorised): envelope slot (-1 = unused) and slope of every return's ray, and
    // the farthest distance bin of any.
    const size_t count = cloud.size();
    ray_slot_.resize(count);
    ray_slope_.resize(count);
    int* slot_out = ray_slot_.data();
    float* slope_out = ray_slope_.data();
    const float max_sector = static_cast<float>(sectors - 1);
    int max_end_bin = -1;
    for (size_t i = 0; i < count; ++i) {
        const LidarPoint& pt = cloud[i];
        const Eigen::Vector3f q = R * Eigen::Vector3f(pt.x, pt.y, pt.z);
        const float r2 = q.x() * q.x() + q.y() * q.y();
        const float d = std::sqrt(r2);
        const float bin_f = (d - end_margin) * inv_res;
        // NaN fails every comparison, so non-finite returns drop out here.
        const bool use = (r2 >= min_r2) & (r2 <= max_r2) & (bin_f >= 1.f) & (q.z() == q.z()) &
                         (std::fabs(q.z()) < 1e6f);
        const float sector_f =
            std::min(std::max((FastAtan2(q.y(), q.x()) + kPiF) * sector_scale, 0.f), max_sector);
        const int bin = static_cast<int>(use ? bin_f : 0.f);
        const int sector = static_cast<int>(sector_f);
        slot_out[i] = use ? bin * sectors + sector : -1;
        slope_out[i] = q.z() / std::max(d, 1e-6f);
        max_end_bin = std::max(max_end_bin, use ? bin : -1);
    }
    if (max_end_bin < 1) return;
    // Pass 2: lowest slope per (distance bin, sector). The farthest bin of each sector comes
    // from the suffix pass below: kept here, its maximum was a chain through memory across the
    // returns of one azimuth (all in one sector, in the azimuth-major order of coral sim and of
    // many drivers), 0.90 -> 0.73 ms of ray tracing on a simulated town scan (bench/README.md).
    for (size_t i = 0; i < count; ++i) {
        const int slot = slot_out[i];
        if (slot < 0) continue;
        float& e = envelope_[static_cast<size_t>(slot)];
        e = std::min(e, slope_out[i]);
    }
    // env[b] := lowest slope among rays ending beyond bin b (suffix minimum over b' > b), all
    // sectors at once, row by row; on the way down, the farthest bin with a return of each
    // sector (slopes are finite, so a slot below infinity had one).
    {
        std::vector<float>& running = suffix_scratch_;
        running.assign(sectors, inf);
        column_end_bin_.assign(sectors, -1);
        int* end = column_end_bin_.data();
        for (int b = max_end_bin; b >= 0; --b) {
            float* row = &envelope_[static_cast<size_t>(b) * sectors];
            for (int s = 0; s < sectors; ++s) {
                const float here = row[s];
                row[s] = running[s];
                running[s] = std::min(running[s], here);
                end[s] = (end[s] < 0) & (here < inf) ? b : end[s];
            }
        }
    }

    // Clearance of every cell: height - k sigma - margin; -inf where empty (never cleared).
    const float k = static_cast<float>(config_.ray_clear_sigmas);
    const float margin = static_cast<float>(config_.ray_clear_margin_m);
    for (size_t i = 0; i < cells_.size(); ++i) {
        const ElevationCell& c = cells_[i];
        clearance_[i] = c.count > 0 ? c.height_m - k * std::sqrt(c.variance_m2) - margin : -inf;
    }

    const float lidar_z = static_cast<float>(T_world_lidar.translation().z());
    // LiDAR position in local cell units.
    const double px = T_world_lidar.translation().x() / config_.cell_size_m - origin_x_;
    const double py = T_world_lidar.translation().y() / config_.cell_size_m - origin_y_;
    const int start_x = static_cast<int>(std::floor(px));
    const int start_y = static_cast<int>(std::floor(py));
    if (start_x < 0 || start_y < 0 || start_x >= n || start_y >= n) return;
    const float fx = static_cast<float>(px - start_x);  // position inside the start cell, 0..1
    const float fy = static_cast<float>(py - start_y);

    for (int s = 0; s < sectors; ++s) {
        const int end_bin = column_end_bin_[s];
        if (end_bin < 1) continue;
        const float* env = &envelope_[s];   // env[bin * sectors]
        const float t_end = end_bin * res;  // distance covered by rays of bins < end_bin
        const float angle = (s + 0.5f) / sector_scale - kPiF;
        const float dir_x = std::cos(angle);
        const float dir_y = std::sin(angle);
        // Amanatides-Woo DDA in metres along the ray; integer cell and storage indices.
        const int step_x = dir_x >= 0.f ? 1 : -1;
        const int step_y = dir_y >= 0.f ? 1 : -1;
        const float delta_x = std::fabs(dir_x) > 1e-9f ? res / std::fabs(dir_x) : inf;
        const float delta_y = std::fabs(dir_y) > 1e-9f ? res / std::fabs(dir_y) : inf;
        float next_x = std::fabs(dir_x) > 1e-9f ? (step_x > 0 ? 1.f - fx : fx) * delta_x : inf;
        float next_y = std::fabs(dir_y) > 1e-9f ? (step_y > 0 ? 1.f - fy : fy) * delta_y : inf;
        int cx = start_x;
        int cy = start_y;
        int sx = cx + offset_x_;
        if (sx >= n) sx -= n;
        int sy = cy + offset_y_;
        if (sy >= n) sy -= n;
        float t_enter = 0.f;
        while (t_enter < t_end) {
            const float t_exit = std::min(next_x, next_y);
            const float t_mid = 0.5f * (t_enter + std::min(t_exit, t_end));
            const size_t idx = static_cast<size_t>(sy) * n + sx;
            const float clear_above = clearance_[idx];
            if (clear_above > -inf) {
                const float slope = env[static_cast<size_t>(t_mid * inv_res) * sectors];
                if (clear_above > lidar_z + slope * t_mid) {
                    cells_[idx] = ElevationCell{};
                    clearance_[idx] = -inf;
                    ++report.cells_cleared;
                }
            }
            t_enter = t_exit;
            if (next_x < next_y) {
                next_x += delta_x;
                cx += step_x;
                if (cx < 0 || cx >= n) break;
                sx += step_x;
                if (sx >= n) sx -= n;
                if (sx < 0) sx += n;
            } else {
                next_y += delta_y;
                cy += step_y;
                if (cy < 0 || cy >= n) break;
                sy += step_y;
                if (sy >= n) sy -= n;
                if (sy < 0) sy += n;
            }
        }
    }
}

}  // namespace coral
