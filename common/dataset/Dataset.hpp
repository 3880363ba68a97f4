#pragma once
// One reader over CORAL's simulated datasets and real KITTI odometry sequences (same layout:
// DIR/sequences/<run>/{velodyne,image_2,calib.txt,times.txt}, DIR/poses/<run>.txt). A simulated
// dataset also has DIR/dataset.json (runs, conditions, directions) and DIR/poses/<run>_odom.txt.
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "common/core/Status.hpp"
#include "common/core/Types.hpp"

namespace coral {

struct RunInfo {
    std::string name;                   // "00"
    std::string condition = "unknown";  // overcast, night, snow, dawn, sun, ...
    std::string direction = "forward";  // forward | reverse (simulated); forward for KITTI
    int num_frames = 0;
    std::string season = "unknown";  // summer | autumn | winter (simulated)
    bool has_odometry = false;       // poses/<run>_odom.txt present
};

// What to read for a frame; poses and calibration are always there.
enum FrameParts : unsigned { kFramePoses = 0, kFrameCloud = 1, kFrameImage = 2, kFrameAll = 3 };

struct Frame {
    std::string run;
    int index = 0;
    TimestampNs stamp = 0;
    LidarCloud cloud;             // LiDAR frame (empty unless kFrameCloud)
    cv::Mat image;                // BGR8 (empty unless kFrameImage)
    CameraIntrinsics intrinsics;  // of image_2 (P2)
    Eigen::Isometry3d T_lidar_camera = Eigen::Isometry3d::Identity();  // inverse of calib Tr
    Eigen::Isometry3d T_world_lidar = Eigen::Isometry3d::Identity();   // ground truth
    std::optional<Eigen::Isometry3d> T_world_lidar_odom;               // drifting estimate
};

class Dataset {
  public:
    // Reads dataset.json when present, else lists DIR/sequences/*. Errors name the file and line.
    static Result<std::shared_ptr<Dataset>> Open(const std::string& dir);
    virtual ~Dataset() = default;

    virtual const std::string& root() const = 0;
    virtual const std::vector<RunInfo>& runs() const = 0;
    virtual Result<RunInfo> Run(const std::string& name) const = 0;
    // Ground-truth LiDAR poses of every frame of a run, in the dataset's world frame, levelled:
    // a world whose z axis is not up (real KITTI's cam0 world, y down) is turned so that the
    // first run's first LiDAR frame has its axes (the odometry poses likewise).
    virtual const std::vector<Eigen::Isometry3d>& PosesWorldLidar(const std::string& run) const = 0;
    // Drifting odometry estimate of every frame (empty when the run has no <run>_odom.txt).
    virtual const std::vector<Eigen::Isometry3d>& PosesWorldLidarOdom(
        const std::string& run) const = 0;
    // Frame timestamps of a run (from times.txt; empty for an unknown run).
    virtual const std::vector<TimestampNs>& Stamps(const std::string& run) const = 0;
    // True when DIR/dataset.json was found (a CORAL simulated dataset).
    virtual bool simulated() const = 0;
    virtual Result<Frame> Load(const std::string& run, int index,
                               unsigned parts = kFrameAll) const = 0;
};

}  // namespace coral
