#include "common/elevation/Projection.hpp"

#include <cmath>

namespace coral {

namespace {

// Normalised image point distorted: plumb_bob (k1 k2 p1 p2 k3) or, with `rational`, ROS's
// rational_polynomial (k1 k2 p1 p2 k3 k4 k5 k6; OpenCV's 8-coefficient model): the radial
// factor (1 + k1 r^2 + k2 r^4 + k3 r^6) / (1 + k4 r^2 + k5 r^4 + k6 r^6).
Eigen::Vector2d Distort(double x, double y, const std::vector<double>& d, bool rational) {
    auto at = [&d](size_t i) { return i < d.size() ? d[i] : 0.0; };
    const double k1 = at(0), k2 = at(1), p1 = at(2), p2 = at(3), k3 = at(4);
    const double r2 = x * x + y * y;
    double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
    if (rational) radial /= 1.0 + r2 * (at(5) + r2 * (at(6) + r2 * at(7)));
    return {x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x),
            y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y};
}

}  // namespace

int ProjectionGrid::NumValid() const {
    int n = 0;
    for (uint8_t m : mask) n += m != 0;
    return n;
}

bool ProjectToPixel(const Eigen::Vector3d& p_camera, const CameraIntrinsics& K,
                    Eigen::Vector2d& uv) {
    const double z = p_camera.z();
    if (!(z > 0.0)) return false;
    double x = p_camera.x() / z;
    double y = p_camera.y() / z;
    const Eigen::Matrix3d& M = K.K;
    uv = {M(0, 0) * x + M(0, 1) * y + M(0, 2), M(1, 1) * y + M(1, 2)};
    if (K.distortion.empty()) return true;
    // The distortion polynomial only holds near the image; far outside keep the pinhole pixel
    // (it is masked anyway) so that it cannot fold back inside.
    const double mu = 0.5 * K.width;
    const double mv = 0.5 * K.height;
    if (uv.x() < -mu || uv.x() > K.width + mu || uv.y() < -mv || uv.y() > K.height + mv)
        return true;
    const Eigen::Vector2d xd =
        Distort(x, y, K.distortion, K.distortion_model == "rational_polynomial");
    uv = {M(0, 0) * xd.x() + M(0, 1) * xd.y() + M(0, 2), M(1, 1) * xd.y() + M(1, 2)};
    return true;
}

ProjectionGrid ComputeProjection(const ElevationImage& image, const CameraIntrinsics& intrinsics,
                                 const Eigen::Isometry3d& T_lidar_camera) {
    ProjectionGrid grid;
    grid.rows = image.config.rows;
    grid.cols = image.config.cols;
    const size_t n = static_cast<size_t>(grid.rows) * grid.cols;
    // Masked cells sample outside the image: zero under grid_sample's zeros padding.
    grid.grid_xy.assign(2 * n, -2.f);
    grid.mask.assign(n, 0);
    if (intrinsics.width <= 0 || intrinsics.height <= 0 || image.height_m.empty()) return grid;

    const Eigen::Isometry3d T_camera_window = T_lidar_camera.inverse() * image.T_lidar_window;
    const double w = intrinsics.width;
    const double h = intrinsics.height;
    for (int r = 0; r < grid.rows; ++r) {
        const float* height = image.height_m.ptr<float>(r);
        const uint8_t* valid = image.valid.ptr<uint8_t>(r);
        for (int c = 0; c < grid.cols; ++c) {
            if (!valid[c] || !std::isfinite(height[c])) continue;
            const Eigen::Vector2d xy = image.CellCentre(r, c);
            const Eigen::Vector3d p_camera =
                T_camera_window * Eigen::Vector3d(xy.x(), xy.y(), height[c]);
            Eigen::Vector2d uv;
            if (!ProjectToPixel(p_camera, intrinsics, uv)) continue;
            // Pixel centres are integers (K convention); the image spans [-0.5, size - 0.5].
            const double gx = (2.0 * uv.x() + 1.0) / w - 1.0;
            const double gy = (2.0 * uv.y() + 1.0) / h - 1.0;
            if (!(gx >= -1.0 && gx <= 1.0 && gy >= -1.0 && gy <= 1.0)) continue;
            const size_t i = static_cast<size_t>(r) * grid.cols + c;
            grid.grid_xy[2 * i] = static_cast<float>(gx);
            grid.grid_xy[2 * i + 1] = static_cast<float>(gy);
            grid.mask[i] = 1;
        }
    }
    return grid;
}

}  // namespace coral
