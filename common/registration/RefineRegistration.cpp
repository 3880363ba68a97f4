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

// A pose's rotation and translation, its sine and cosine computed once per pass.
struct Rigid {
    explicit Rigid(const Pose2& p) : c(std::cos(p.yaw_rad)), s(std::sin(p.yaw_rad)), t(p.t) {}
    Eigen::Vector2d operator()(double x, double y) const {
        return {c * x - s * y + t.x(), s * x + c * y + t.y()};
    }
    double c, s;
    Eigen::Vector2d t;
};

// One linearisation at (pose, z): J = [g . dp/dyaw, g_x, g_y, -1], r = h_place - h_query - z.
Normal Linearise(const HeightField& place, const std::vector<Eigen::Vector3d>& cells,
                 const Pose2& pose, double z, const RefineOptions& o) {
    Normal n;
    const Rigid T(pose);
    const double inv_r2 = o.proximity_m > 0 ? 0.5 / (o.proximity_m * o.proximity_m) : 0.0;
    // The upper triangle of J^T W J and J^T W r summed in scalars (a 4 x 4 outer product per
    // cell through Eigen costs more than the sampling).
    double h00 = 0, h01 = 0, h02 = 0, h03 = 0, h11 = 0, h12 = 0, h13 = 0, h22 = 0, h23 = 0, h33 = 0,
           b0 = 0, b1 = 0, b2 = 0, b3 = 0;
    for (const Eigen::Vector3d& q : cells) {
        double h;
        Eigen::Vector2d g;
        const Eigen::Vector2d p = T(q.x(), q.y());
        if (!place.SampleWithGradient(p, h, g)) continue;
        const double res = h - q.z() - z;
        const double dx = -T.s * q.x() - T.c * q.y(), dy = T.c * q.x() - T.s * q.y();
        const double j0 = g.x() * dx + g.y() * dy, j1 = g.x(), j2 = g.y();  // j3 = -1
        const double a = std::abs(res);
        double w = a <= o.huber_m ? 1.0 : o.huber_m / a;
        if (inv_r2 > 0) w /= 1.0 + (q.x() * q.x() + q.y() * q.y() + p.squaredNorm()) * inv_r2;
        const double w0 = w * j0, w1 = w * j1, w2 = w * j2, wr = w * res;
        h00 += w0 * j0, h01 += w0 * j1, h02 += w0 * j2, h03 -= w0;
        h11 += w1 * j1, h12 += w1 * j2, h13 -= w1;
        h22 += w2 * j2, h23 -= w2;
        h33 += w;
        b0 += wr * j0, b1 += wr * j1, b2 += wr * j2, b3 -= wr;
        ++n.cells;
    }
    n.H << h00, h01, h02, h03, h01, h11, h12, h13, h02, h12, h22, h23, h03, h13, h23, h33;
    n.b << b0, b1, b2, b3;
    return n;
}

double MedianOffset(const HeightField& place, const std::vector<Eigen::Vector3d>& cells,
                    const Pose2& pose) {
    const Rigid T(pose);
    std::vector<double> d;
    d.reserve(cells.size());
    for (const Eigen::Vector3d& q : cells) {
        double h;
        if (place.Sample(T(q.x(), q.y()), h)) d.push_back(h - q.z());
    }
    if (d.empty()) return 0.0;
    std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
    return d[d.size() / 2];
}

std::vector<Eigen::Vector3d> Cells(const HeightField& query, int step) {
    std::vector<Eigen::Vector3d> out;
    step = std::max(1, step);
    for (int r = 0; r < query.rows(); r += step)
        for (int c = 0; c < query.cols(); c += step)
            if (query.valid(r, c)) {
                const Eigen::Vector2d p = query.CellCentre(r, c);
                out.emplace_back(p.x(), p.y(), query.height(r, c));
            }
    return out;
}

constexpr int kMinCells = 20;

// Gauss-Newton steps on one level from (pose, z); false when the system cannot be solved
// (too few cells, or a step that is not finite), with pose and z at the last good step.
bool Iterate(const HeightField& place, const std::vector<Eigen::Vector3d>& cells,
             const RefineOptions& o, Pose2& pose, double& z, int& iterations) {
    for (int it = 0; it < o.iterations; ++it) {
        const Normal n = Linearise(place, cells, pose, z, o);
        if (n.cells < kMinCells) return false;
        // Levenberg damping keeps flat directions (no gradient) where they are.
        Eigen::Matrix4d A = n.H;
        A.diagonal() += 1e-3 * n.H.diagonal() + Eigen::Vector4d::Constant(1e-6 * n.cells);
        const Eigen::Vector4d step = A.ldlt().solve(-n.b);
        if (!step.allFinite()) return false;
        pose.yaw_rad = WrapAngle(pose.yaw_rad + step[0]);
        pose.t += step.segment<2>(1);
        z += step[3];
        ++iterations;
        if (std::abs(step[0]) < 1e-5 && step.segment<2>(1).norm() < 1e-3) break;
    }
    return true;
}

}  // namespace

RefineQuery::RefineQuery(const HeightField& query, const RefineOptions& o)
    : all(Cells(query, 1)),
      fine(o.cell_step <= 1 ? all : Cells(query, o.cell_step)),
      coarse(o.coarse_cell_step <= 1 ? all : Cells(query, o.coarse_cell_step)) {}

RefineResult RefinePose(const HeightField& place_coarse, const HeightField& place_fine,
                        const RefineQuery& query, const Pose2& initial, const RefineOptions& o,
                        bool fine_level) {
    RefineResult out;
    out.pose = initial;
    out.z_m = MedianOffset(place_fine, query.coarse, initial);
    for (const HeightField* place : {&place_coarse, &place_fine}) {
        if (place == &place_fine && !fine_level) break;
        const std::vector<Eigen::Vector3d>& cells =
            place == &place_coarse ? query.coarse : query.fine;
        if (!Iterate(*place, cells, o, out.pose, out.z_m, out.iterations)) return out;
    }
    // Signals at the final pose; the conditioning only after the sharp level (candidates are
    // compared on overlap and inliers alone).
    if (fine_level) {
        const Normal n = Linearise(place_fine, query.fine, out.pose, out.z_m, o);
        if (n.cells < kMinCells) return out;
        const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(n.H.block<2, 2>(1, 1));
        const double lmax = eig.eigenvalues()[1];
        out.translation_conditioning = lmax > 0 ? eig.eigenvalues()[0] / lmax : 0.0;
    }
    const Rigid T(out.pose);
    int inliers = 0;
    double sq = 0;
    for (const Eigen::Vector3d& q : query.all) {
        double h;
        if (!place_fine.Sample(T(q.x(), q.y()), h)) continue;
        ++out.overlap_cells;
        const double res = h - q.z() - out.z_m;
        if (std::abs(res) <= o.inlier_m) {
            ++inliers;
            sq += res * res;
        }
    }
    if (out.overlap_cells < kMinCells) return out;
    const int valid = static_cast<int>(query.all.size());
    out.query_cells = valid;
    out.overlap = valid > 0 ? static_cast<double>(out.overlap_cells) / valid : 0.0;
    out.inlier_share =
        out.overlap_cells > 0 ? static_cast<double>(inliers) / out.overlap_cells : 0.0;
    out.rms_m = inliers > 0 ? std::sqrt(sq / inliers) : 0.0;
    out.ok = true;
    return out;
}

bool PolishPose(const HeightField& place_fine, const RefineQuery& query, const RefineOptions& o,
                double proximity_m, Pose2& pose, double& z_m) {
    RefineOptions weighted = o;
    weighted.proximity_m = proximity_m;
    Pose2 p = pose;
    double z = z_m;
    int iterations = 0;
    if (!Iterate(place_fine, query.fine, weighted, p, z, iterations)) return false;
    pose = p;
    z_m = z;
    return true;
}

}  // namespace coral
