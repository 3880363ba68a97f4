#include "common/dataset/RunTableDataset.hpp"

#include <cmath>

namespace coral {
namespace {

const std::vector<Eigen::Isometry3d> kEmptyPoses{};
const std::vector<TimestampNs> kEmptyStamps{};

}  // namespace

std::vector<TimestampNs> StampsFromSeconds(const std::vector<double>& times_s) {
    std::vector<TimestampNs> stamps;
    stamps.reserve(times_s.size());
    for (double t : times_s) stamps.push_back(static_cast<TimestampNs>(std::llround(t * 1e9)));
    return stamps;
}

RunTableDataset::RunTableDataset(std::string root, bool simulated, std::vector<RunTable> runs)
    : root_(std::move(root)), simulated_(simulated), tables_(std::move(runs)) {
    for (size_t i = 0; i < tables_.size(); ++i) {
        infos_.push_back(tables_[i].info);
        by_name_[tables_[i].info.name] = i;
    }
}

const RunTable* RunTableDataset::Find(const std::string& name) const {
    auto it = by_name_.find(name);
    return it == by_name_.end() ? nullptr : &tables_[it->second];
}

int RunTableDataset::RunIndex(const std::string& name) const {
    auto it = by_name_.find(name);
    return it == by_name_.end() ? -1 : static_cast<int>(it->second);
}

Result<RunInfo> RunTableDataset::Run(const std::string& name) const {
    const RunTable* run = Find(name);
    if (!run) return Status::NotFound(root_ + ": no run '" + name + "'");
    return run->info;
}

const std::vector<Eigen::Isometry3d>& RunTableDataset::PosesWorldLidar(
    const std::string& name) const {
    const RunTable* run = Find(name);
    return run ? run->T_world_lidar : kEmptyPoses;
}

const std::vector<Eigen::Isometry3d>& RunTableDataset::PosesWorldLidarOdom(
    const std::string& name) const {
    const RunTable* run = Find(name);
    return run ? run->T_world_lidar_odom : kEmptyPoses;
}

const std::vector<TimestampNs>& RunTableDataset::Stamps(const std::string& name) const {
    const RunTable* run = Find(name);
    return run ? run->stamps : kEmptyStamps;
}

Result<Frame> RunTableDataset::FrameHeader(const std::string& name, int index) const {
    const RunTable* run = Find(name);
    if (!run) return Status::NotFound(root_ + ": no run '" + name + "'");
    if (index < 0 || index >= run->info.num_frames)
        return Status::BadInput("run " + name + ": frame " + std::to_string(index) +
                                " out of range 0.." + std::to_string(run->info.num_frames - 1));
    Frame frame;
    frame.run = name;
    frame.index = index;
    frame.stamp = run->stamps[index];
    frame.intrinsics = run->intrinsics;
    frame.T_lidar_camera = run->T_lidar_camera;
    frame.T_world_lidar = run->T_world_lidar[index];
    if (!run->T_world_lidar_odom.empty()) frame.T_world_lidar_odom = run->T_world_lidar_odom[index];
    return frame;
}

}  // namespace coral
