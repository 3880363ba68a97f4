#pragma once
// The part of a Dataset that is known before any frame is read: each run's description,
// calibration, poses and stamps, looked up by run name. Dataset::Open's KITTI-layout reader and
// the simulator's live dataset (tools/sim/LiveDataset) derive from it and only read or make the
// frames' scans and images.
#include <map>
#include <string>
#include <vector>

#include "common/dataset/Dataset.hpp"

namespace coral {

struct RunTable {
    RunInfo info;                 // info.num_frames = poses (and stamps) per run
    CameraIntrinsics intrinsics;  // of image_2; width and height 0 until an image is known
    Eigen::Isometry3d T_lidar_camera = Eigen::Isometry3d::Identity();
    std::vector<Eigen::Isometry3d> T_world_lidar;       // ground truth
    std::vector<Eigen::Isometry3d> T_world_lidar_odom;  // empty without odometry
    std::vector<TimestampNs> stamps;
};

// Times in seconds (times.txt, a simulated trajectory) as stamps, rounded to the nanosecond.
std::vector<TimestampNs> StampsFromSeconds(const std::vector<double>& times_s);

class RunTableDataset : public Dataset {
  public:
    RunTableDataset(std::string root, bool simulated, std::vector<RunTable> runs);

    const std::string& root() const override { return root_; }
    const std::vector<RunInfo>& runs() const override { return infos_; }
    bool simulated() const override { return simulated_; }
    Result<RunInfo> Run(const std::string& name) const override;
    const std::vector<Eigen::Isometry3d>& PosesWorldLidar(const std::string& name) const override;
    const std::vector<Eigen::Isometry3d>& PosesWorldLidarOdom(
        const std::string& name) const override;
    const std::vector<TimestampNs>& Stamps(const std::string& name) const override;

  protected:
    // A frame with its run, index, stamp, poses and calibration but no scan or image: NotFound
    // for an unknown run, BadInput for a frame out of range.
    Result<Frame> FrameHeader(const std::string& name, int index) const;
    // Position of a run in runs() (-1 when unknown).
    int RunIndex(const std::string& name) const;

  private:
    const RunTable* Find(const std::string& name) const;

    std::string root_;
    bool simulated_;
    std::vector<RunTable> tables_;
    std::vector<RunInfo> infos_;
    std::map<std::string, size_t> by_name_;
};

}  // namespace coral
