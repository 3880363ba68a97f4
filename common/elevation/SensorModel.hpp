#pragma once
// Height variance of one LiDAR return (GEM laser model, FACTS.md section 3): the sensor noise is
// min_radius^2 along the beam and (beam_constant + beam_angle * range)^2 across it; projected on
// world z. With a pose covariance the lever arm of roll/pitch and the z uncertainty are added
// (first-order propagation, small rotations about world axes).
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <optional>

#include "common/core/Types.hpp"

namespace coral {

struct LaserNoiseModel {
    double min_radius_m = 0.018;
    double beam_constant_m = 0.0015;
    double beam_angle_rad = 0.0006;
};

class HeightVarianceModel {
  public:
    HeightVarianceModel(const LaserNoiseModel& noise, const Eigen::Matrix3d& R_world_lidar,
                        const std::optional<PoseCovariance>& covariance)
        : normal_var_(static_cast<float>(noise.min_radius_m * noise.min_radius_m)),
          beam_constant_(static_cast<float>(noise.beam_constant_m)),
          beam_angle_(static_cast<float>(noise.beam_angle_rad)),
          up_lidar_(R_world_lidar.row(2).transpose().cast<float>()) {
        if (covariance) {
            const PoseCovariance& S = *covariance;
            s_zz_ = static_cast<float>(S(2, 2));
            s_rr_ = static_cast<float>(S(3, 3));
            s_pp_ = static_cast<float>(S(4, 4));
            s_zr_ = static_cast<float>(S(2, 3));
            s_zp_ = static_cast<float>(S(2, 4));
            s_rp_ = static_cast<float>(S(3, 4));
        }
    }

    // p_lidar: the return in the LiDAR frame; q_world: R_world_lidar * p_lidar (offset from the
    // LiDAR in world axes). Returns the variance of the return's world height [m^2].
    float operator()(const Eigen::Vector3f& p_lidar, const Eigen::Vector3f& q_world) const {
        const float range2 = p_lidar.squaredNorm();
        const float range = std::sqrt(range2);
        const float lateral_std = beam_constant_ + beam_angle_ * range;
        const float lateral_var = lateral_std * lateral_std;
        // cos^2 of the angle between the beam and world up.
        const float c = up_lidar_.dot(p_lidar);
        const float cos2 = c * c / std::max(range2, 1e-12f);
        float var = lateral_var + (normal_var_ - lateral_var) * cos2;
        // J = [0 0 1 q_y -q_x 0] over (x y z roll pitch yaw).
        const float a = q_world.y();
        const float b = -q_world.x();
        var +=
            s_zz_ + a * a * s_rr_ + b * b * s_pp_ + 2.f * (a * s_zr_ + b * s_zp_ + a * b * s_rp_);
        return var;
    }

  private:
    float normal_var_;
    float beam_constant_;
    float beam_angle_;
    Eigen::Vector3f up_lidar_;  // world z axis in the LiDAR frame
    float s_zz_ = 0.f, s_rr_ = 0.f, s_pp_ = 0.f, s_zr_ = 0.f, s_zp_ = 0.f, s_rp_ = 0.f;
};

}  // namespace coral
