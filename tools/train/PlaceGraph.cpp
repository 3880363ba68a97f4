#include "tools/train/PlaceGraph.hpp"

#include <cmath>

namespace coral::train {

PlaceGraph::PlaceGraph(const std::vector<SampleMeta>& meta, const TupleConfig& config)
    : meta_(meta), config_(config) {
    const int n = static_cast<int>(meta.size());
    xy_.resize(n);
    yaw_.resize(n);
    for (int i = 0; i < n; ++i) {
        const Eigen::Isometry3d& T = meta[i].T_world_lidar;
        xy_[i] = T.translation().head<2>();
        const Eigen::Vector3d x_axis = T.linear().col(0);
        yaw_[i] = std::atan2(x_axis.y(), x_axis.x());
    }
    positives_.assign(n, {});
    const double max_heading = config.positive_heading_deg * M_PI / 180.0;
    for (int i = 0; i < n; ++i) {
        for (int j = 0; j < n; ++j) {
            if (i == j || meta[i].dataset != meta[j].dataset) continue;
            if (!config.positives_from_same_run && meta[i].run == meta[j].run) continue;
            if ((xy_[i] - xy_[j]).norm() >= config.positive_distance_m) continue;
            const double dyaw = std::remainder(yaw_[i] - yaw_[j], 2.0 * M_PI);
            if (std::abs(dyaw) >= max_heading) continue;
            positives_[i].push_back(j);
        }
        if (!positives_[i].empty()) anchors_.push_back(i);
    }
}

double PlaceGraph::Distance(int i, int j) const { return (xy_[i] - xy_[j]).norm(); }

bool PlaceGraph::IsNegative(int i, int j) const {
    if (meta_[i].dataset != meta_[j].dataset) return true;
    return Distance(i, j) > config_.negative_distance_m;
}

}  // namespace coral::train
