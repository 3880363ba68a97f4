#include "common/registration/RefineRegistration.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

namespace coral {
namespace {

struct Normal {
    Eigen::Matrix4d H = Eigen::Matrix4d::Zero();
    Eigen::Vector4d b = Eigen::Vector4d::Zero();
    int cells = 0;
};

// One linearisation at (pose, z): J = [g . dp/dyaw, g_x, g_y, -1], r = h_place - h_query - z.
Normal Linearise(const HeightField& place, const HeightField& query, const Pose2& pose, double z,
                 const RefineOptions& o, int step) {
    Normal n;
    const double c = std::cos(pose.yaw_rad), s = std::sin(pose.yaw_rad);
    for (int r = 0; r < query.rows(); r += step)
        for (int col = 0; col < query.cols(); col += step) {
            if (!query.valid(r, col)) continue;
            const Eigen::Vector2d q = query.CellCentre(r, col);
            const Eigen::Vector2d p = pose.Apply(q);
            double h;
            Eigen::Vector2d g;
            if (!place.SampleWithGradient(p, h, g)) continue;
            const double res = h - query.height(r, col) - z;
            const Eigen::Vector2d dp_dyaw(-s * q.x() - c * q.y(), c * q.x() - s * q.y());
            const Eigen::Vector4d J(g.dot(dp_dyaw), g.x(), g.y(), -1.0);
            const double w = std::abs(res) <= o.huber_m ? 1.0 : o.huber_m / std::abs(res);
            n.H += w * J * J.transpose();
            n.b += w * J * res;
            ++n.cells;
        }
    return n;
}

double MedianOffset(const HeightField& place, const HeightField& query, const Pose2& pose) {
    std::vector<double> d;
    for (int r = 0; r < query.rows(); ++r)
        for (int col = 0; col < query.cols(); ++col) {
            if (!query.valid(r, col)) continue;
            double h;
            if (place.Sample(pose.Apply(query.CellCentre(r, col)), h))
                d.push_back(h - query.height(r, col));
        }
    if (d.empty()) return 0.0;
    std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
    return d[d.size() / 2];
}

}  // namespace

RefineResult RefinePose(const HeightField& place_coarse, const HeightField& place_fine,
                        const HeightField& query, const Pose2& initial, const RefineOptions& o,
                        bool fine_level) {
    RefineResult out;
    out.pose = initial;
    out.z_m = MedianOffset(place_fine, query, initial);
    const int min_cells = 20;
    for (const HeightField* place : {&place_coarse, &place_fine}) {
        if (place == &place_fine && !fine_level) break;
        const int step = std::max(1, place == &place_coarse ? o.coarse_cell_step : o.cell_step);
        for (int it = 0; it < o.iterations; ++it) {
            const Normal n = Linearise(*place, query, out.pose, out.z_m, o, step);
            if (n.cells < min_cells) return out;
            // Levenberg damping keeps flat directions (no gradient) where they are.
            Eigen::Matrix4d A = n.H;
            A.diagonal() += 1e-3 * n.H.diagonal() + Eigen::Vector4d::Constant(1e-6 * n.cells);
            const Eigen::Vector4d step = A.ldlt().solve(-n.b);
            if (!step.allFinite()) return out;
            out.pose.yaw_rad = WrapAngle(out.pose.yaw_rad + step[0]);
            out.pose.t += step.segment<2>(1);
            out.z_m += step[3];
            ++out.iterations;
            if (std::abs(step[0]) < 1e-5 && step.segment<2>(1).norm() < 1e-3) break;
        }
    }
    // Signals at the final pose.
    const Normal n = Linearise(place_fine, query, out.pose, out.z_m, o, std::max(1, o.cell_step));
    if (n.cells < min_cells) return out;
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(n.H.block<2, 2>(1, 1));
    const double lmax = eig.eigenvalues()[1];
    out.translation_conditioning = lmax > 0 ? eig.eigenvalues()[0] / lmax : 0.0;
    int inliers = 0, valid = 0;
    double sq = 0;
    for (int r = 0; r < query.rows(); ++r)
        for (int col = 0; col < query.cols(); ++col) {
            if (!query.valid(r, col)) continue;
            ++valid;
            double h;
            if (!place_fine.Sample(out.pose.Apply(query.CellCentre(r, col)), h)) continue;
            ++out.overlap_cells;
            const double res = h - query.height(r, col) - out.z_m;
            if (std::abs(res) <= o.inlier_m) {
                ++inliers;
                sq += res * res;
            }
        }
    out.query_cells = valid;
    out.overlap = valid > 0 ? static_cast<double>(out.overlap_cells) / valid : 0.0;
    out.inlier_share =
        out.overlap_cells > 0 ? static_cast<double>(inliers) / out.overlap_cells : 0.0;
    out.rms_m = inliers > 0 ? std::sqrt(sq / inliers) : 0.0;
    out.ok = true;
    return out;
}

}  // namespace coral
