#include "tools/sim/Trajectory.hpp"

#include <algorithm>
#include <cmath>

#include "tools/sim/Random.hpp"
#include "tools/sim/Tour.hpp"

namespace coral::sim {

const char* ToString(RouteMode mode) { return mode == RouteMode::kTour ? "tour" : "loop"; }

Route::Route(const Town& town, double radius) : Route(town.route, /*closed=*/true, radius) {}

Route::Route(const std::vector<Eigen::Vector2d>& c, bool closed, double radius) : closed_(closed) {
    const size_t n = c.size();
    std::vector<size_t> corner_index;  // the middle point of each fillet
    if (!closed) p_.push_back(c.front());
    for (size_t k = closed ? 0 : 1; k < (closed ? n : n - 1); ++k) {
        const Eigen::Vector2d p0 = c[(k + n - 1) % n], p1 = c[k], p2 = c[(k + 1) % n];
        const Eigen::Vector2d d_in = (p1 - p0).normalized(), d_out = (p2 - p1).normalized();
        const double r = std::min({radius, 0.45 * (p1 - p0).norm(), 0.45 * (p2 - p1).norm()});
        const Eigen::Vector2d a = p1 - r * d_in, b = p1 + r * d_out;
        // Quadratic Bezier a -> p1 -> b approximates the fillet arc.
        for (int i = 0; i <= 12; ++i) {
            const double u = i / 12.0;
            p_.push_back((1 - u) * (1 - u) * a + 2 * u * (1 - u) * p1 + u * u * b);
        }
        corner_index.push_back(p_.size() - 7);
    }
    p_.push_back(closed ? p_.front() : c.back());
    s_.assign(p_.size(), 0.0);
    for (size_t k = 1; k < p_.size(); ++k) s_[k] = s_[k - 1] + (p_[k] - p_[k - 1]).norm();
    for (size_t k : corner_index) corner_s_.push_back(s_[k]);
}

Eigen::Vector2d Route::At(double s, Eigen::Vector2d* tangent) const {
    const double L = length();
    if (closed_) {
        s = std::fmod(s, L);
        if (s < 0) s += L;
    } else {
        s = std::clamp(s, 0.0, L);
    }
    size_t k = static_cast<size_t>(std::upper_bound(s_.begin(), s_.end(), s) - s_.begin());
    k = std::clamp<size_t>(k, 1, s_.size() - 1);
    // Skip zero-length pieces.
    while (k + 1 < s_.size() && s_[k] - s_[k - 1] < 1e-9) ++k;
    const double u = (s - s_[k - 1]) / std::max(1e-9, s_[k] - s_[k - 1]);
    if (tangent) *tangent = (p_[k] - p_[k - 1]).normalized();
    return p_[k - 1] + u * (p_[k] - p_[k - 1]);
}

double Route::DistanceToCorner(double s) const {
    const double L = length();
    double best = L;
    for (double c : corner_s_) {
        if (!closed_) {
            best = std::min(best, std::abs(s - c));
            continue;
        }
        double d = std::abs(std::fmod(s - c + 10 * L, L));
        best = std::min({best, d, L - d});
    }
    return best;
}

namespace {

Eigen::Isometry3d PoseAt(const Town& town, const Route& route, double s, bool reverse,
                         double offset_m, double mount_m, double pitch_jitter, double roll_jitter) {
    Eigen::Vector2d t;
    const double L = route.length();
    Eigen::Vector2d p = route.At(reverse ? L - s : s, &t);
    if (reverse) t = -t;
    const Eigen::Vector2d right(t.y(), -t.x());
    p += offset_m * right;
    const Eigen::Vector2d g = town.Gradient(p.x(), p.y());
    const double slope_fwd = g.dot(t), slope_left = g.dot(-right);
    const double yaw = std::atan2(t.y(), t.x());
    const double pitch = -std::atan(slope_fwd) + pitch_jitter;
    const double roll = std::atan(slope_left) + roll_jitter;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                  Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                  Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
                     .toRotationMatrix();
    T.translation() = Eigen::Vector3d(p.x(), p.y(), town.Height(p.x(), p.y())) +
                      T.linear() * Eigen::Vector3d(0, 0, mount_m);
    return T;
}

}  // namespace

RunTrajectory PlanRun(const Town& town, const TrajectoryOptions& o, int run_index, bool reverse) {
    // A tour is long enough for every frame at the fastest speed (plus the random start).
    const double tour_m = o.frames * o.frame_spacing_m * (1.0 + o.speed_variation) + 50.0;
    const Route route = o.route_mode == RouteMode::kTour
                            ? Route(PlanTour(town, tour_m), /*closed=*/false)
                            : Route(town);
    Rng r(Hash(town.options.seed, 0x72756eull, static_cast<uint64_t>(run_index)));
    const double lane = o.lane_offset_m + r.Uniform(-o.lane_jitter_m, o.lane_jitter_m);
    const double ph1 = r.Uniform(0, 6.283), ph2 = r.Uniform(0, 6.283), ph3 = r.Uniform(0, 6.283);
    const double lam1 = r.Uniform(120, 260), lam2 = r.Uniform(40, 90);
    const double start = r.Uniform(0.0, 3.0);
    auto speed = [&](double s) {
        double v = o.cruise_speed_mps *
                   (1.0 + o.speed_variation * (0.6 * std::sin(2 * M_PI * s / lam1 + ph1) +
                                               0.4 * std::sin(2 * M_PI * s / lam2 + ph2)));
        const double corner = std::min(1.0, route.DistanceToCorner(s) / 25.0);
        return std::max(0.5, v * (0.5 + 0.5 * corner));  // slower through the turns
    };
    // Frames come at a fixed interval (like a spinning LiDAR); choose it so that the mean distance
    // between frames over a lap is frame_spacing_m: dt = spacing * (integral of ds / v) / L.
    double lap_time = 0.0;
    const int steps = std::max(100, static_cast<int>(route.length()));
    for (int k = 0; k < steps; ++k)
        lap_time += (route.length() / steps) / speed((k + 0.5) * route.length() / steps);
    const double dt = o.frame_spacing_m * lap_time / route.length();

    RunTrajectory run;
    double s = start;
    for (int i = 0; i < o.frames; ++i) {
        const double pj = 0.003 * std::sin(0.9 * i + ph1), rj = 0.002 * std::sin(1.3 * i + ph2);
        const double wander = 0.15 * std::sin(2 * M_PI * s / 70.0 + ph3);
        run.times_s.push_back(i * dt);
        run.T_world_lidar.push_back(
            PoseAt(town, route, s, reverse, lane + wander, o.mount_height_m, pj, rj));
        s += speed(s) * dt;
    }

    // Odometry: integrate the true increments with scale, heading and attitude errors.
    Rng od(Hash(town.options.seed, 0x6f646f6dull, static_cast<uint64_t>(run_index)));
    const double scale_bias = od.Normal() * o.odom_drift * 0.5;
    const double yaw_bias_per_m = od.Normal() * o.odom_drift * 0.004;  // rad/m
    run.T_world_lidar_odom.push_back(run.T_world_lidar.front());
    for (size_t i = 1; i < run.T_world_lidar.size(); ++i) {
        Eigen::Isometry3d d = run.T_world_lidar[i - 1].inverse() * run.T_world_lidar[i];
        const double dist = d.translation().norm();
        const double yaw_err = yaw_bias_per_m * dist + od.Normal() * o.odom_drift * 0.002 * dist;
        const double pitch_err = od.Normal() * o.odom_drift * 0.0005 * dist;
        d.translation() *= 1.0 + scale_bias + od.Normal() * o.odom_drift * 0.2;
        d.linear() = (Eigen::AngleAxisd(yaw_err, Eigen::Vector3d::UnitZ()) *
                      Eigen::AngleAxisd(pitch_err, Eigen::Vector3d::UnitY()))
                         .toRotationMatrix() *
                     d.linear();
        run.T_world_lidar_odom.push_back(run.T_world_lidar_odom.back() * d);
    }
    return run;
}

}  // namespace coral::sim
