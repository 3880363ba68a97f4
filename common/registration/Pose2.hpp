#pragma once
// A planar rigid transform between two robot-centred windows: a point p of the query window lies
// at R(yaw) p + t in the place window.
#include <Eigen/Core>
#include <cmath>

namespace coral {

struct Pose2 {
    double yaw_rad = 0.0;
    Eigen::Vector2d t = Eigen::Vector2d::Zero();  // [m]

    Eigen::Vector2d Apply(const Eigen::Vector2d& p) const {
        const double c = std::cos(yaw_rad), s = std::sin(yaw_rad);
        return {c * p.x() - s * p.y() + t.x(), s * p.x() + c * p.y() + t.y()};
    }
};

// Yaw [rad] of a rotation: the heading of its x axis in the horizontal plane.
inline double YawOf(const Eigen::Matrix3d& R) { return std::atan2(R(1, 0), R(0, 0)); }

// Angle wrapped to (-pi, pi].
inline double WrapAngle(double a) {
    a = std::fmod(a + M_PI, 2 * M_PI);
    if (a <= 0) a += 2 * M_PI;
    return a - M_PI;
}

}  // namespace coral
