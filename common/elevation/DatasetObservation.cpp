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
    for (int i = first; i <= frame; ++i) {
        Result<Frame> f = dataset.Load(run, i, kFrameCloud);
        if (!f.ok()) return f.status();
        Result<Eigen::Isometry3d> pose = PoseOf(*f, use_odometry, run);
        if (!pose.ok()) return pose.status();
        Status st = builder.AddScan(f->cloud, *pose, f->stamp);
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
    return builder.Build();  // its T_world_lidar: the pose of `frame`, the last scan fused
}

Result<PlaceObservation> ObservationFromDataset(const Dataset& dataset, const std::string& run,
                                                int frame, int accumulate_scans,
                                                const ObservationConfig& config) {
    DatasetObservationOptions options;
    options.accumulate_scans = accumulate_scans;
    return ObservationFromDataset(dataset, run, frame, options, config);
}

}  // namespace coral
