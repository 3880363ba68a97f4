#include "common/elevation/ElevationImage.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "common/core/CpuClones.hpp"
#include "common/elevation/ElevationMap.hpp"

namespace coral {

Status ElevationImageConfig::Validate() const {
    auto bad = [](const std::string& m) {
        return Status::BadInput("elevation image config: " + m);
    };
    if (rows < 1 || cols < 1 || rows > 4096 || cols > 4096)
        return bad("rows, cols must be in [1, 4096]");
    if (!(cell_size_m > 0.0)) return bad("cell_size_m must be > 0");
    if (!(max_height_m > min_height_m)) return bad("need min_height_m < max_height_m");
    return Status::Ok();
}

uint8_t ElevationImageConfig::HeightToGrey(double height_m) const {
    const double g = 1.0 + 254.0 * (height_m - min_height_m) / (max_height_m - min_height_m);
    return static_cast<uint8_t>(std::clamp(std::lround(g), 1L, 255L));
}

double ElevationImageConfig::GreyToHeight(uint8_t grey) const {
    return min_height_m + (grey - 1.0) * (max_height_m - min_height_m) / 254.0;
}

std::array<float, 256> ElevationImageConfig::GreyToHeightTable() const {
    std::array<float, 256> t;
    t[0] = std::numeric_limits<float>::quiet_NaN();
    for (int v = 1; v < 256; ++v) t[v] = static_cast<float>(GreyToHeight(static_cast<uint8_t>(v)));
    return t;
}

Eigen::Vector2d WindowCellCentre(const ElevationImageConfig& config, int r, int c) {
    const double res = config.cell_size_m;
    const double x =
        config.forward ? (config.rows - r - 0.5) * res : (0.5 * config.rows - r - 0.5) * res;
    const double y = (0.5 * config.cols - c - 0.5) * res;
    return {x, y};
}

Eigen::Vector2d ElevationImage::CellCentre(int r, int c) const {
    return WindowCellCentre(config, r, c);
}

Eigen::Isometry3d HeadingFrame(const Eigen::Isometry3d& T_world_lidar) {
    const Eigen::Vector3d x_axis = T_world_lidar.linear().col(0);
    const double yaw = std::atan2(x_axis.y(), x_axis.x());
    Eigen::Isometry3d T_world_window = Eigen::Isometry3d::Identity();
    T_world_window.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    T_world_window.translation() = T_world_lidar.translation();
    return T_world_window;
}

namespace {

// A window cell's surface from the map cells under it: `sub` x `sub` sample points spread over
// the cell; the highest (the network's input) or the mean of those that hit observed cells.
// A row of window cells at a time, each sample point of all of them in one ElevationMap::
// HeightsAt, each cell's samples summed in the order (i, j) as a loop over one cell would.
template <bool kMean>
[[gnu::always_inline]] inline ElevationImage SampleWindow(const ElevationMap& map,
                                                          const Eigen::Isometry3d& T_world_lidar,
                                                          const ElevationImageConfig& config,
                                                          int sub) {
    ElevationImage out;
    out.config = config;
    const int rows = config.rows;
    const int cols = config.cols;
    const Eigen::Isometry3d T_world_window = HeadingFrame(T_world_lidar);
    out.T_lidar_window = T_world_lidar.inverse() * T_world_window;
    out.grey = cv::Mat::zeros(rows, cols, CV_8UC1);
    out.valid = cv::Mat::zeros(rows, cols, CV_8UC1);
    out.height_m =
        cv::Mat(rows, cols, CV_32FC1, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));

    const double lidar_z = T_world_lidar.translation().z();
    const Eigen::Matrix2d R = T_world_window.linear().topLeftCorner<2, 2>();
    const double r00 = R(0, 0), r01 = R(0, 1), r10 = R(1, 0), r11 = R(1, 1);
    const double tx = T_world_window.translation().x(), ty = T_world_window.translation().y();
    const double step = config.cell_size_m / sub;
    const size_t n = static_cast<size_t>(cols);
    std::vector<double> centre_y(n), x(n), y(n), sum(n), best(n);
    std::vector<float> height(n);
    std::vector<int> hit(n), hits(n);
    for (int c = 0; c < cols; ++c) centre_y[c] = WindowCellCentre(config, 0, c).y();
    for (int r = 0; r < rows; ++r) {
        const double centre_x = WindowCellCentre(config, r, 0).x();
        std::fill(sum.begin(), sum.end(), 0.0);
        std::fill(best.begin(), best.end(), -std::numeric_limits<double>::infinity());
        std::fill(hits.begin(), hits.end(), 0);
        for (int i = 0; i < sub; ++i) {
            for (int j = 0; j < sub; ++j) {
                // t + R (centre + offset), as Eigen evaluates it (no contraction).
                const double ox = (i - 0.5 * (sub - 1)) * step, oy = (j - 0.5 * (sub - 1)) * step;
                const double vx = centre_x + ox;
                for (size_t c = 0; c < n; ++c) {
                    const double vy = centre_y[c] + oy;
                    x[c] = tx + (r00 * vx + r01 * vy);
                    y[c] = ty + (r10 * vx + r11 * vy);
                }
                map.HeightsAt(x.data(), y.data(), n, height.data(), hit.data());
                for (size_t c = 0; c < n; ++c) {
                    const double h = height[c];  // 0 where no hit
                    sum[c] += h;
                    hits[c] += hit[c];
                    const double candidate = hit[c] ? h : -std::numeric_limits<double>::infinity();
                    best[c] = best[c] < candidate ? candidate : best[c];
                }
            }
        }
        uint8_t* grey = out.grey.ptr<uint8_t>(r);
        uint8_t* valid = out.valid.ptr<uint8_t>(r);
        float* row_height = out.height_m.ptr<float>(r);
        for (int c = 0; c < cols; ++c) {
            if (hits[c] == 0) continue;
            const double h = (kMean ? sum[c] / hits[c] : best[c]) - lidar_z;
            row_height[c] = static_cast<float>(h);
            grey[c] = config.HeightToGrey(h);
            valid[c] = 255;
        }
    }
    return out;
}

// Built for x86-64-v4 and v3 beside the baseline (common/core/CpuClones.hpp), so that the
// per-row coordinate and sum loops of SampleWindow vectorise.
CORAL_CPU_CLONES ElevationImage SampleHighest(const ElevationMap& map,
                                              const Eigen::Isometry3d& T_world_lidar,
                                              const ElevationImageConfig& config, int sub) {
    return SampleWindow<false>(map, T_world_lidar, config, sub);
}

CORAL_CPU_CLONES ElevationImage SampleMean(const ElevationMap& map,
                                           const Eigen::Isometry3d& T_world_lidar,
                                           const ElevationImageConfig& config, int sub) {
    return SampleWindow<true>(map, T_world_lidar, config, sub);
}

void FillUnobserved(ElevationImage& out) {
    const ElevationImageConfig& config = out.config;
    const int rows = config.rows;
    const int cols = config.cols;

    // 3x3 mean of observed neighbours for unobserved cells (one pass over the originals).
    const cv::Mat observed = out.valid.clone();
    const cv::Mat heights = out.height_m.clone();
    for (int r = 0; r < rows; ++r) {
        for (int c = 0; c < cols; ++c) {
            if (observed.at<uint8_t>(r, c)) continue;
            double sum = 0.0;
            int k = 0;
            for (int dr = -1; dr <= 1; ++dr) {
                const int rr = r + dr;
                if (rr < 0 || rr >= rows) continue;
                for (int dc = -1; dc <= 1; ++dc) {
                    const int cc = c + dc;
                    if (cc < 0 || cc >= cols || !observed.at<uint8_t>(rr, cc)) continue;
                    sum += heights.at<float>(rr, cc);
                    ++k;
                }
            }
            if (k == 0) continue;
            const double h = sum / k;
            out.height_m.at<float>(r, c) = static_cast<float>(h);
            out.grey.at<uint8_t>(r, c) = config.HeightToGrey(h);
            out.valid.at<uint8_t>(r, c) = 255;
        }
    }
}

}  // namespace

ElevationImage BuildElevationImage(const ElevationMap& map, const Eigen::Isometry3d& T_world_lidar,
                                   const ElevationImageConfig& config) {
    // Sub-samples per window cell side: one per map cell the window cell spans.
    const int k =
        std::max(1, static_cast<int>(std::lround(config.cell_size_m / map.config().cell_size_m)));
    ElevationImage out = SampleHighest(map, T_world_lidar, config, k);
    if (config.fill_unobserved) FillUnobserved(out);
    return out;
}

ElevationImage BuildGeometryImage(const ElevationMap& map, const Eigen::Isometry3d& T_world_lidar,
                                  const ElevationImageConfig& config) {
    // Two sample points per map cell side, so that the share of a window cell a wall covers
    // moves its value smoothly as the window moves.
    const int k = std::max(
        2, static_cast<int>(std::lround(2 * config.cell_size_m / map.config().cell_size_m)));
    ElevationImage out = SampleMean(map, T_world_lidar, config, k);
    if (config.fill_unobserved) FillUnobserved(out);
    return out;
}

}  // namespace coral
