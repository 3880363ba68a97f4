#pragma once
// A server thread's first piece of work costs it far more than its steady state: its malloc
// arena's first pages, libtorch's, oneDNN's and OpenCV's per-thread state (a robot's first
// query took 40 ms against 8.5, the network 14 ms of it against 3.5, the registration 8.6
// against 1.8; bench/README.md). So at start-up every ingest and recognition thread first does
// its own kind of work once on a synthetic robot: a walled yard scanned from two poses and a
// camera frame, through the same observation source, network and verification as a robot's.
// The results are thrown away; a failure is logged and costs nothing but that first time.
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "common/core/Types.hpp"
#include "common/net/DescriptorModel.hpp"
#include "server/ObservationSource.hpp"
#include "server/PlaceVerifier.hpp"

namespace coral::server {

// Made once at start-up and read by all threads at once.
struct WarmUpRobot {
    LidarCloud cloud;  // 64 beams x 1875 azimuths of a 24 m yard: a full scan's size
    Eigen::Isometry3d T_world_lidar[2];
    cv::Mat image;  // 640 x 480 BGR
    CameraIntrinsics intrinsics;
    Eigen::Isometry3d T_lidar_camera = Eigen::Isometry3d::Identity();
};
WarmUpRobot MakeWarmUpRobot();

struct WarmUpReport {
    int descriptors = 0;    // embedded (a batch of 1 and one of max_batch)
    bool verified = false;  // the observation's geometry verified against itself
    float ms = 0.f;
};

// An ingest thread's work: a fresh robot's two scans integrated and its frame prepared.
Result<WarmUpReport> WarmIngestThread(const ObservationSourceFactory& sources,
                                      const WarmUpRobot& robot);

// A recognition worker's: the robot's observation built, embedded alone and in a batch of
// max_batch, and its geometry registered against itself as the one place of a map (with
// verify.verify_k 0 there is no registration to warm).
Result<WarmUpReport> WarmRecognitionThread(const ObservationSourceFactory& sources,
                                           const DescriptorModel& model, const VerifyConfig& verify,
                                           int max_batch, const WarmUpRobot& robot);

}  // namespace coral::server
