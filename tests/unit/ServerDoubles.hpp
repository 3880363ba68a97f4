#pragma once
// Test double of the server's observation source: keeps the last scan's pose and stamp, so a
// test can predict the observation (and, with a position-based model double, the matches).
#include "server/ObservationSource.hpp"

namespace coral::testing {

class PoseOnlySource : public server::ObservationSource {
  public:
    Status AddScan(PointView cloud, const Eigen::Isometry3d& T_world_lidar, TimestampNs stamp,
                   const PoseCovariance*) override {
        if (stamp <= last_) return Status::BadInput("stamp not after the last");
        if (cloud.empty()) return Status::BadInput("empty cloud");
        last_ = stamp;
        pose_ = T_world_lidar;
        return Status::Ok();
    }
    Status SetCamera(const cv::Mat&, const CameraIntrinsics&, const Eigen::Isometry3d&,
                     TimestampNs) override {
        return Status::Ok();
    }
    Result<PlaceObservation> Build() const override {
        if (last_ == 0) return Status::NotReady("no scans yet");
        PlaceObservation obs;
        obs.T_world_lidar = pose_;
        obs.stamp = last_;
        return obs;
    }

    void Reset() override {
        last_ = 0;
        pose_ = Eigen::Isometry3d::Identity();
    }

  private:
    TimestampNs last_ = 0;
    Eigen::Isometry3d pose_ = Eigen::Isometry3d::Identity();
};

}  // namespace coral::testing
