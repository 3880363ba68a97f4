#pragma once
// Analytic test scene for the elevation tests and benchmark: a gently sloped ground plane and
// axis-aligned boxes (sidewalks, walls, poles, cars), scanned by an HDL-64-like spinning LiDAR
// by exact ray casting. Ground truth heights and object ids come from the same geometry.
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "common/core/Types.hpp"

namespace coral::testing {

struct Box {
    Eigen::Vector3d min;
    Eigen::Vector3d max;
    int id = 0;
};

struct Scene {
    // Ground z = slope_x * x + slope_y * y + offset; id 0.
    double slope_x = 0.01;
    double slope_y = 0.0;
    double offset = 0.0;
    std::vector<Box> boxes;

    double Ground(double x, double y) const { return slope_x * x + slope_y * y + offset; }

    // Highest surface at (x, y) (ground or box top).
    double HeightAt(double x, double y) const {
        double h = Ground(x, y);
        for (const Box& b : boxes)
            if (x >= b.min.x() && x <= b.max.x() && y >= b.min.y() && y <= b.max.y())
                h = std::max(h, b.max.z());
        return h;
    }

    // Highest surface over the open rectangle (x0, x1) x (y0, y1).
    double MaxHeightIn(double x0, double y0, double x1, double y1) const {
        double h = -std::numeric_limits<double>::infinity();
        const int n = 8;
        for (int i = 0; i < n; ++i)
            for (int j = 0; j < n; ++j)
                h = std::max(
                    h, Ground(x0 + (x1 - x0) * (i + 0.5) / n, y0 + (y1 - y0) * (j + 0.5) / n));
        for (const Box& b : boxes)
            if (b.max.x() > x0 && b.min.x() < x1 && b.max.y() > y0 && b.min.y() < y1)
                h = std::max(h, b.max.z());
        return h;
    }

    // Distance along a unit ray to the first surface (inf if none) and the id hit.
    double Cast(const Eigen::Vector3d& o, const Eigen::Vector3d& d, int& id) const {
        double best = std::numeric_limits<double>::infinity();
        id = -1;
        const double denom = d.z() - slope_x * d.x() - slope_y * d.y();
        if (std::fabs(denom) > 1e-12) {
            const double t = (Ground(o.x(), o.y()) - o.z()) / denom;
            if (t > 0) {
                best = t;
                id = 0;
            }
        }
        for (const Box& b : boxes) {
            double t0 = 0.0, t1 = best;
            bool hit = true;
            for (int k = 0; k < 3 && hit; ++k) {
                if (std::fabs(d[k]) < 1e-12) {
                    hit = o[k] >= b.min[k] && o[k] <= b.max[k];
                    continue;
                }
                double a = (b.min[k] - o[k]) / d[k];
                double c = (b.max[k] - o[k]) / d[k];
                if (a > c) std::swap(a, c);
                t0 = std::max(t0, a);
                t1 = std::min(t1, c);
                hit = t0 <= t1;
            }
            if (hit && t0 > 1e-9 && t0 < best) {
                best = t0;
                id = b.id;
            }
        }
        return best;
    }
};

struct LidarModel {
    int beams = 64;
    double max_elevation_deg = 2.0;
    double min_elevation_deg = -24.8;
    int azimuth_steps = 1024;
    double max_range_m = 100.0;
    double range_noise_m = 0.01;
};

struct Scan {
    coral::LidarCloud cloud;  // LiDAR frame
    std::vector<int> ids;     // object id per point
    std::vector<Eigen::Vector3d> p_world;
};

inline Scan ScanScene(const Scene& scene, const Eigen::Isometry3d& T_world_lidar,
                      const LidarModel& lidar, std::mt19937& rng) {
    Scan scan;
    std::normal_distribution<double> noise(0.0, lidar.range_noise_m);
    const Eigen::Vector3d o = T_world_lidar.translation();
    const Eigen::Matrix3d R = T_world_lidar.linear();
    const double deg = M_PI / 180.0;
    for (int b = 0; b < lidar.beams; ++b) {
        const double el =
            (lidar.max_elevation_deg + (lidar.min_elevation_deg - lidar.max_elevation_deg) * b /
                                           std::max(1, lidar.beams - 1)) *
            deg;
        for (int a = 0; a < lidar.azimuth_steps; ++a) {
            const double az = 2.0 * M_PI * a / lidar.azimuth_steps;
            const Eigen::Vector3d d_lidar(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az),
                                          std::sin(el));
            const Eigen::Vector3d d = R * d_lidar;
            int id = -1;
            const double t = scene.Cast(o, d, id);
            if (!(t < lidar.max_range_m)) continue;
            const double range = t + noise(rng);
            const Eigen::Vector3d p_lidar = d_lidar * range;
            scan.cloud.push_back({static_cast<float>(p_lidar.x()), static_cast<float>(p_lidar.y()),
                                  static_cast<float>(p_lidar.z()), 0.5f});
            scan.ids.push_back(id);
            scan.p_world.push_back(o + d * range);
        }
    }
    return scan;
}

// A straight street along +x: sidewalks, low walls with gaps, poles and parked cars.
inline Scene MakeStreet() {
    Scene s;
    int id = 1;
    auto box = [&](double x0, double y0, double z0, double x1, double y1, double z1) {
        s.boxes.push_back({{x0, y0, z0}, {x1, y1, z1}, id++});
    };
    for (int side = -1; side <= 1; side += 2) {
        // Sidewalk 0.15 m above the road level at x = 0 (flat top; the road slopes 1 %).
        const double y_in = side * 4.0, y_out = side * 6.5;
        box(-60, std::min(y_in, y_out), -3, 160, std::max(y_in, y_out), 0.15);
        for (double x = -50; x < 150; x += 17.0) {
            const double h = 2.5 + std::fmod(std::fabs(x) * 0.37 + (side > 0 ? 0.8 : 0.0), 2.0);
            const double y0 = side * 7.1, y1 = side * 14.0;
            box(x, std::min(y0, y1), -3, x + 11.0, std::max(y0, y1), h);
        }
        for (double x = -45; x < 150; x += 12.5) {
            const double y = side * 5.2;
            box(x, y - 0.1, -3, x + 0.2, y + 0.1, 4.0);
        }
    }
    return s;
}

// Lidar pose on the street at x with yaw; 1.73 m above the road.
inline Eigen::Isometry3d StreetPose(const Scene& s, double x, double y, double yaw = 0.0) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    T.translation() = Eigen::Vector3d(x, y, s.Ground(x, y) + 1.73);
    return T;
}

// A 640 x 480 pinhole camera with focal length f [px], principal point at the image centre.
inline CameraIntrinsics TestCamera(double f) {
    CameraIntrinsics K;
    K.width = 640;
    K.height = 480;
    K.K << f, 0, 319.5, 0, f, 239.5, 0, 0, 1;
    return K;
}

// Forward camera (z forward, x right, y down) 0.3 m ahead of and 0.1 m below the LiDAR.
inline Eigen::Isometry3d ForwardCamera() {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() << 0, 0, 1, -1, 0, 0, 0, -1, 0;
    T.translation() << 0.3, 0.0, -0.1;
    return T;
}

}  // namespace coral::testing
