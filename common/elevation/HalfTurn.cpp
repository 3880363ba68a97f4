#include "common/elevation/HalfTurn.hpp"

#include <algorithm>
#include <opencv2/core.hpp>

namespace coral {

Result<PlaceObservation> HalfTurn(const PlaceObservation& observation) {
    const ElevationImage& e = observation.elevation;
    if (e.config.forward)
        return Status::BadInput(
            "a half turn needs a robot-centred elevation window (the model's "
            "window lies ahead of the robot)");
    PlaceObservation out = observation;
    // Cell (r, c) of a centred window sits at -(x, y) of cell (rows-1-r, cols-1-c): a 180 degree
    // rotation of the image, and the reverse order of the row-major projection cells.
    for (auto [src, dst] : {std::pair{&e.grey, &out.elevation.grey},
                            {&e.valid, &out.elevation.valid},
                            {&e.height_m, &out.elevation.height_m}})
        if (!src->empty()) {
            cv::Mat turned;  // a new buffer: the copy's Mats still share the input's pixels
            cv::rotate(*src, turned, cv::ROTATE_180);
            *dst = turned;
        }
    ProjectionGrid& p = out.projection;
    const size_t n = p.mask.size();
    if (p.grid_xy.size() == 2 * n) {
        for (size_t i = 0; i < n; ++i) {
            p.grid_xy[2 * i] = observation.projection.grid_xy[2 * (n - 1 - i)];
            p.grid_xy[2 * i + 1] = observation.projection.grid_xy[2 * (n - 1 - i) + 1];
        }
    }
    std::reverse(p.mask.begin(), p.mask.end());
    Eigen::Isometry3d turn = Eigen::Isometry3d::Identity();
    turn.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    out.elevation.T_lidar_window = e.T_lidar_window * turn;
    return out;
}

}  // namespace coral
