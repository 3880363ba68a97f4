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
    double c, s;
    Eigen::Vector2d t;
};

// Per-thread scratch of a pass: the query cells moved into the place window and their samples.
struct PassSamples {
    std::vector<double> px, py;
    std::vector<float> h, gx, gy;
    void Resize(size_t n) {
        px.resize(n);
        py.resize(n);
        h.resize(n);
        gx.resize(n);
        gy.resize(n);
    }
};

// One linearisation at (pose, z): J = [g . dp/dyaw, g_x, g_y, -1], r = h_place - h_query - z.
Normal Linearise(const HeightField& place, const QueryCells& cells, const Pose2& pose, double z,
                 const RefineOptions& o) {
    Normal n;
    const Rigid T(pose);
    const double inv_r2 = o.proximity_m > 0 ? 0.5 / (o.proximity_m * o.proximity_m) : 0.0;
    // All samples first, in one vectorised pass (HeightField::SampleWithGradients), then the
    // sums over those that exist.
    thread_local PassSamples s;
    const size_t count = cells.size();
    s.Resize(count);
    place.SampleWithGradients(cells.x.data(), cells.y.data(), count, T.c, T.s, T.t.x(), T.t.y(),
                              s.px.data(), s.py.data(), s.h.data(), s.gx.data(), s.gy.data());
    // The upper triangle of J^T W J and J^T W r summed in scalars (a 4 x 4 outer product per
    // cell through Eigen costs more than the sampling).
    double h00 = 0, h01 = 0, h02 = 0, h03 = 0, h11 = 0, h12 = 0, h13 = 0, h22 = 0, h23 = 0, h33 = 0,
           b0 = 0, b1 = 0, b2 = 0, b3 = 0;
    for (size_t i = 0; i < count; ++i) {
        if (std::isnan(s.h[i])) continue;
        const double qx = cells.x[i], qy = cells.y[i];
        const double res = static_cast<double>(s.h[i]) - cells.z[i] - z;
        const double dx = -T.s * qx - T.c * qy, dy = T.c * qx - T.s * qy;
        const double gx = s.gx[i], gy = s.gy[i];
        const double j0 = gx * dx + gy * dy, j1 = gx, j2 = gy;  // j3 = -1
        const double a = std::abs(res);
        double w = a <= o.huber_m ? 1.0 : o.huber_m / a;
        if (inv_r2 > 0)
            w /= 1.0 + (qx * qx + qy * qy + (s.px[i] * s.px[i] + s.py[i] * s.py[i])) * inv_r2;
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

// The place's heights at the query cells moved by T (HeightField::SampleHeights, NaN where
// there is none), in per-thread scratch.
const std::vector<double>& HeightsAt(const HeightField& place, const QueryCells& cells,
                                     const Rigid& T) {
    thread_local std::vector<double> h;
    h.resize(cells.size());
    place.SampleHeights(cells.x.data(), cells.y.data(), cells.size(), T.c, T.s, T.t.x(), T.t.y(),
                        h.data());
    return h;
}

double MedianOffset(const HeightField& place, const QueryCells& cells, const Pose2& pose) {
    const std::vector<double>& h = HeightsAt(place, cells, Rigid(pose));
    std::vector<double> d;
    d.reserve(cells.size());
    for (size_t i = 0; i < cells.size(); ++i)
        if (!std::isnan(h[i])) d.push_back(h[i] - cells.z[i]);
    if (d.empty()) return 0.0;
    std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
    return d[d.size() / 2];
}

QueryCells Cells(const HeightField& query, int step) {
    QueryCells out;
    step = std::max(1, step);
    for (int r = 0; r < query.rows(); r += step)
        for (int c = 0; c < query.cols(); c += step)
            if (query.valid(r, c)) {
                const Eigen::Vector2d p = query.CellCentre(r, c);
                out.x.push_back(p.x());
                out.y.push_back(p.y());
                out.z.push_back(query.height(r, c));
            }
    return out;
}

constexpr int kMinCells = 20;

// Gauss-Newton steps on one level from (pose, z); false when the system cannot be solved
// (too few cells, or a step that is not finite), with pose and z at the last good step.
bool Iterate(const HeightField& place, const QueryCells& cells, const RefineOptions& o, Pose2& pose,
             double& z, int& iterations) {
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
        const QueryCells& cells = place == &place_coarse ? query.coarse : query.fine;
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
    int inliers = 0;
    double sq = 0;
    const QueryCells& all = query.all;
    const std::vector<double>& h = HeightsAt(place_fine, all, Rigid(out.pose));
    for (size_t i = 0; i < all.size(); ++i) {
        if (std::isnan(h[i])) continue;
        ++out.overlap_cells;
        const double res = h[i] - all.z[i] - out.z_m;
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
