#include "common/elevation/DatasetObservation.hpp"

namespace coral {

namespace {

Result<Eigen::Isometry3d> PoseOf(const Frame& f, bool use_odometry, const std::string& run) {
    if (!use_odometry) return f.T_world_lidar;
    if (!f.T_world_lidar_odom)
        return Status::NotFound("run " + run + " has no odometry poses (poses/" + run +
                                "_odom.txt)");
    return *f.T_world_lidar_odom;
}

}  // namespace

Eigen::Isometry3d GravityAlignedFromDatasetWorld(const Dataset& dataset, const std::string& run) {
    const std::vector<Eigen::Isometry3d>& poses = dataset.PosesWorldLidar(run);
    if (poses.empty() || poses.front().linear()(2, 2) > 0.9) return Eigen::Isometry3d::Identity();
    return poses.front().inverse();
}

Status AccumulateDatasetScans(const Dataset& dataset, const std::string& run, int first, int frame,
                              bool use_odometry, ObservationBuilder& builder,
                              const ScanProgress& progress) {
    Result<RunInfo> info = dataset.Run(run);
    if (!info.ok()) return info.status();
    if (frame < 0 || frame >= info->num_frames)
        return Status::BadInput("frame " + std::to_string(frame) + " is outside run " + run + " (" +
                                std::to_string(info->num_frames) + " frames)");
    if (first < 0 || first > frame)
        return Status::BadInput("first frame " + std::to_string(first) + " is not in [0, " +
                                std::to_string(frame) + "]");
    builder.Reset();
    const Eigen::Isometry3d T_up_world = GravityAlignedFromDatasetWorld(dataset, run);
    for (int i = first; i <= frame; ++i) {
        Result<Frame> f = dataset.Load(run, i, kFrameCloud);
        if (!f.ok()) return f.status();
        Result<Eigen::Isometry3d> pose = PoseOf(*f, use_odometry, run);
        if (!pose.ok()) return pose.status();
        Status st = builder.AddScan(f->cloud, T_up_world * *pose, f->stamp);
        if (!st.ok())
            return Status(st.code(),
                          "run " + run + " frame " + std::to_string(i) + ": " + st.message());
        if (progress) progress(i - first + 1, frame - first + 1);
    }
    return Status::Ok();
}

Result<PlaceObservation> ObservationFromDataset(const Dataset& dataset, const std::string& run,
                                                int frame, const DatasetObservationOptions& options,
                                                const ObservationConfig& config) {
    if (options.accumulate_scans < 1)
        return Status::BadInput("accumulate_scans must be >= 1, got " +
                                std::to_string(options.accumulate_scans));
    Status st = config.Validate();
    if (!st.ok()) return st;
    ObservationBuilder builder(config);
    const int first = std::max(0, frame - options.accumulate_scans + 1);
    st = AccumulateDatasetScans(dataset, run, first, frame, options.use_odometry, builder,
                                options.progress);
    if (!st.ok()) return st;
    if (options.with_image) {
        Result<Frame> f = dataset.Load(run, frame, kFrameImage);
        const bool missing = !f.ok() && f.status().code() == StatusCode::kNotFound;
        if (!f.ok() && (options.require_image || !missing)) return f.status();
        if (f.ok() && !f->image.empty()) {
            st = builder.SetCamera(f->image, f->intrinsics, f->T_lidar_camera, f->stamp);
            if (!st.ok())
                return Status(st.code(), "run " + run + " frame " + std::to_string(frame) + ": " +
                                             st.message());
        }
    }
    Result<PlaceObservation> obs = builder.Build();
    if (!obs.ok()) return obs;
    // Report the pose in the dataset's own world frame (the image does not depend on it).
    Result<Frame> f = dataset.Load(run, frame, kFramePoses);
    if (!f.ok()) return f.status();
    Result<Eigen::Isometry3d> pose = PoseOf(*f, options.use_odometry, run);
    if (!pose.ok()) return pose.status();
    obs->T_world_lidar = *pose;
    return obs;
}

Result<PlaceObservation> ObservationFromDataset(const Dataset& dataset, const std::string& run,
                                                int frame, int accumulate_scans,
                                                const ObservationConfig& config) {
    DatasetObservationOptions options;
    options.accumulate_scans = accumulate_scans;
    return ObservationFromDataset(dataset, run, frame, options, config);
}

}  // namespace coral
