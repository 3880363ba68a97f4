#pragma once
// Robot-centred rolling elevation map in the world frame (paper Sec. III-A, after GEM): per cell
// height, variance, last update time and observation count. Scans are fused with the laser
// variance model (SensorModel.hpp) and the Mahalanobis-gated update of Eq. 2; ray tracing clears
// cells left by moving objects; a motion update grows variance with travelled distance.
#include <Eigen/Geometry>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "common/core/Status.hpp"
#include "common/core/Types.hpp"

namespace coral {

enum class JumpPolicy { kReject, kReset };

struct ElevationMapConfig {
    double cell_size_m = 0.5;
    int size_cells = 200;  // side of the square grid; must hold the image window (100 m)
    // Laser variance model (GEM, Velodyne constants, FACTS.md section 3).
    double sensor_min_radius_m = 0.018;      // normal (range) std [m]
    double sensor_beam_constant_m = 0.0015;  // lateral std at zero range [m]
    double sensor_beam_angle_rad = 0.0006;   // lateral std growth [m per m of range]
    // Points used: horizontal range and height relative to the LiDAR (gravity aligned).
    double min_range_m = 1.5;
    double max_range_m = 80.0;
    double min_point_height_m = -5.0;
    double max_point_height_m = 4.0;
    // Fusion (Eq. 2) and its gate.
    double min_variance_m2 = 1e-4;  // floor of a cell's variance
    double max_variance_m2 = 1.0;   // cells whose variance grows past this are forgotten
    double mahalanobis_gate = 2.5;  // |h_p - h_m| / sqrt(s_m^2 + s_p^2)
    double stale_time_s = 5.0;      // beyond the gate a lower measurement resets an older cell
    // Motion update: variance added to every cell per metre the LiDAR travelled [m^2/m].
    double motion_variance_per_m = 1e-4;
    // Ray tracing: a cell whose height - sigmas * std - margin lies above the lowest ray
    // passing through it is cleared (dynamic objects).
    bool ray_tracing = true;
    double ray_clear_sigmas = 3.0;
    double ray_clear_margin_m = 0.1;
    double ray_end_margin_m = 1.0;  // a ray is not used within this distance of its return
    int ray_azimuth_bins = 1440;    // rays are grouped into this many azimuth sectors
    // Input checks between consecutive scans.
    double max_pose_jump_m = 10.0;
    double max_pose_jump_deg = 60.0;
    JumpPolicy on_pose_jump = JumpPolicy::kReset;
    // A scan older than the last by more than this resets the map (a replay restarted); a
    // non-increasing stamp within it is rejected.
    double reset_time_backwards_s = 2.0;

    Status Validate() const;
};

struct ElevationCell {
    float height_m = 0.f;  // world z of the surface
    float variance_m2 = 0.f;
    TimestampNs stamp = 0;  // last update
    uint32_t count = 0;     // measurements fused since the cell was (re)initialised; 0 = empty
};

// What happened to one scan; the server reports reset_reason.
struct ScanReport {
    int points_in = 0;
    int points_used = 0;      // inside range and height limits
    int points_fused = 0;     // Eq. 2 updates inside the gate
    int points_replaced = 0;  // beyond the gate: higher, or lower over a stale cell
    int points_ignored = 0;   // beyond the gate and lower than a fresh cell
    int cells_cleared = 0;    // by ray tracing
    int cells_forgotten = 0;  // variance beyond max_variance_m2
    bool map_reset = false;
    std::string reset_reason;  // why the map was reset before this scan ("" if not)
};

class ElevationMap {
  public:
    explicit ElevationMap(const ElevationMapConfig& config);  // throws on an invalid config

    // Fuses one scan (points in the LiDAR frame) taken at T_world_lidar. The covariance, when
    // given, is the pose's (x y z roll pitch yaw, small world-frame rotations). Rejects bad
    // input and non-increasing stamps with BAD_INPUT; resets the map on a pose jump or a stamp
    // far in the past (report.map_reset, report.reset_reason).
    Result<ScanReport> Integrate(PointView cloud, const Eigen::Isometry3d& T_world_lidar,
                                 TimestampNs stamp,
                                 const std::optional<PoseCovariance>& covariance = std::nullopt);

    void Reset();

    // The cell containing world point (x, y); nullptr outside the grid or when empty.
    // Inline: HeightsAt's answer for points that are not finite, and the tests' reference.
    const ElevationCell* CellAt(double x_world, double y_world) const {
        const double inv = 1.0 / config_.cell_size_m;
        // In doubles (integers, exact below 2^53), so that a point far outside or not finite is
        // refused before any integer cast.
        const double fx = std::floor(x_world * inv) - origin_x_;
        const double fy = std::floor(y_world * inv) - origin_y_;
        if (!(fx >= 0.0 && fy >= 0.0 && fx < config_.size_cells && fy < config_.size_cells))
            return nullptr;
        const long lx = static_cast<long>(fx), ly = static_cast<long>(fy);
        const ElevationCell& c = cells_[StorageIndex(static_cast<int>(lx), static_cast<int>(ly))];
        return c.count > 0 ? &c : nullptr;
    }
    // CellAt for n world points in one vectorised pass: the height of each point's cell and
    // hit 1, or hit 0 (and height 0) where CellAt gives nullptr. The window images call it for
    // a row of window cells at a time.
    void HeightsAt(const double* x_world, const double* y_world, size_t n, float* height,
                   int* hit) const;
    // World x, y of the centre of the cell containing (x, y).
    Eigen::Vector2d CellCentreAt(double x_world, double y_world) const;

    bool empty() const { return scans_ == 0; }
    int scans() const { return scans_; }
    TimestampNs last_stamp() const { return last_stamp_; }
    const Eigen::Isometry3d& last_pose() const { return last_pose_; }
    const ElevationMapConfig& config() const { return config_; }
    int NumObservedCells() const;

    // For tests and tools: visits every non-empty cell with its centre's world x, y.
    template <typename F>
    void ForEachCell(F&& visit) const {
        const int n = config_.size_cells;
        for (int ly = 0; ly < n; ++ly) {
            for (int lx = 0; lx < n; ++lx) {
                const ElevationCell& c = cells_[StorageIndex(lx, ly)];
                if (c.count == 0) continue;
                visit((origin_x_ + lx + 0.5) * config_.cell_size_m,
                      (origin_y_ + ly + 0.5) * config_.cell_size_m, c);
            }
        }
    }

  private:
    int StorageIndex(int lx, int ly) const {
        int sx = lx + offset_x_;
        if (sx >= config_.size_cells) sx -= config_.size_cells;
        int sy = ly + offset_y_;
        if (sy >= config_.size_cells) sy -= config_.size_cells;
        return sy * config_.size_cells + sx;
    }
    Status CheckInput(PointView cloud, const Eigen::Isometry3d& T_world_lidar, TimestampNs stamp,
                      const std::optional<PoseCovariance>& covariance,
                      std::string& reset_reason) const;
    void Recentre(const Eigen::Vector3d& p_world);
    // The per-point and per-cell loops are built for two CPU levels (CORAL_CPU_CLONES on their
    // definitions, common/core/CpuClones.hpp).
    void MotionUpdate(double distance_m, ScanReport& report);
    void RayTrace(PointView cloud, const Eigen::Isometry3d& T_world_lidar, ScanReport& report);
    void Fuse(PointView cloud, const Eigen::Isometry3d& T_world_lidar, TimestampNs stamp,
              const std::optional<PoseCovariance>& covariance, ScanReport& report);

    ElevationMapConfig config_;
    std::vector<ElevationCell> cells_;  // size_cells^2, circular in x and y
    // World cell index of local cell (0, 0) and its storage position.
    int origin_x_ = 0;
    int origin_y_ = 0;
    int offset_x_ = 0;
    int offset_y_ = 0;
    int scans_ = 0;
    TimestampNs last_stamp_ = 0;
    Eigen::Isometry3d last_pose_ = Eigen::Isometry3d::Identity();
    // Ray-tracing scratch, kept to avoid allocation per scan.
    std::vector<float> clearance_;
    std::vector<float> envelope_;
    std::vector<int> column_end_bin_;
    std::vector<float> suffix_scratch_;
    std::vector<int> ray_slot_;
    std::vector<float> ray_slope_;
    // Fusion scratch: per point storage index (-1 = unused), world height, variance.
    std::vector<int> fuse_index_;
    std::vector<float> fuse_z_;
    std::vector<float> fuse_var_;
};

}  // namespace coral
