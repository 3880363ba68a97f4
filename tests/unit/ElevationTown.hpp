#pragma once
// A hand-made block town and robot-centred elevation images sampled from it (exact heights, no
// LiDAR), for the registration and verification tests.
#include <cmath>
#include <random>

#include "common/elevation/ElevationImage.hpp"
#include "tests/unit/SyntheticStreet.hpp"

namespace coral::test {

inline constexpr double kDeg = M_PI / 180.0;

// A block town: boxes of random size and height on a 1 % slope, some poles.
inline coral::testing::Scene Town(unsigned seed) {
    coral::testing::Scene s;
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0, 1);
    int id = 1;
    for (int i = 0; i < 60; ++i) {
        const double x = -70 + 140 * u(rng), y = -70 + 140 * u(rng);
        if (std::abs(y) < 5 || std::abs(x) < 5) continue;  // keep the crossing streets free
        const double w = 3 + 10 * u(rng), d = 3 + 10 * u(rng), h = 1 + 4 * u(rng);
        s.boxes.push_back({{x, y, -3}, {x + w, y + d, h}, id++});
    }
    for (int i = 0; i < 30; ++i) {
        const double x = -60 + 120 * u(rng), y = (u(rng) < 0.5 ? -1 : 1) * (5.5 + u(rng));
        s.boxes.push_back({{x, y, -3}, {x + 0.3, y + 0.3, 4}, id++});
    }
    return s;
}

// The window at a LiDAR pose with every cell's height sampled from the scene, valid out to
// `range_m` (a LiDAR's reach).
inline ElevationImage HandMade(const coral::testing::Scene& s,
                               const Eigen::Isometry3d& T_world_lidar, double range_m = 38.0) {
    ElevationImage e;
    e.config.rows = e.config.cols = 80;
    e.config.cell_size_m = 1.0;
    e.config.forward = false;
    e.height_m = cv::Mat(80, 80, CV_32F, cv::Scalar(std::nanf("")));
    e.valid = cv::Mat::zeros(80, 80, CV_8U);
    e.grey = cv::Mat::zeros(80, 80, CV_8U);
    const Eigen::Isometry3d W = HeadingFrame(T_world_lidar);
    for (int r = 0; r < 80; ++r)
        for (int c = 0; c < 80; ++c) {
            const Eigen::Vector2d p = e.CellCentre(r, c);
            if (p.norm() > range_m) continue;
            const Eigen::Vector3d w = W * Eigen::Vector3d(p.x(), p.y(), 0);
            const double h = s.HeightAt(w.x(), w.y()) - W.translation().z();
            e.height_m.at<float>(r, c) = static_cast<float>(h);
            e.grey.at<uint8_t>(r, c) = e.config.HeightToGrey(h);
            e.valid.at<uint8_t>(r, c) = 255;
        }
    return e;
}

}  // namespace coral::test
