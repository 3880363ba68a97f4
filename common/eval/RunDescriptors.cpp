#include "common/eval/RunDescriptors.hpp"

#include "common/elevation/HalfTurn.hpp"
#include "common/registration/PlaceGeometry.hpp"

#include <chrono>

namespace coral {
namespace {

using Clock = std::chrono::steady_clock;
double Ms(Clock::time_point a, Clock::time_point b) {
    return std::chrono::duration<double, std::milli>(b - a).count();
}

std::string Where(const RunInfo& run, int frame) {
    return "run " + run.name + " frame " + std::to_string(frame) + ": ";
}

}  // namespace

std::vector<int> SelectFrames(const std::vector<Eigen::Isometry3d>& T_world_lidar,
                              const FrameSelection& selection) {
    std::vector<int> kept;
    Eigen::Vector2d last(0, 0);
    for (size_t i = std::max(selection.first_frame, 0); i < T_world_lidar.size(); ++i) {
        const Eigen::Vector2d xy = T_world_lidar[i].translation().head<2>();
        if (kept.empty() || (xy - last).norm() >= selection.every_m) {
            kept.push_back(static_cast<int>(i));
            last = xy;
        }
    }
    return kept;
}

Status AppendPlaces(PlaceMap& map, const RunInfo& run, std::vector<DescribedFrame> frames) {
    for (DescribedFrame& f : frames) {
        const GeometryWindow w = WindowOf(f.geometry.config, GeometrySampling::kMean);
        if (map.geometry_window.rows == 0) map.geometry_window = w;
        if (map.geometry_window != w)
            return Status::BadInput(
                "run " + run.name +
                ": its geometry window differs from the map's (another model window, or a map "
                "of format 2 whose geometry is sampled the older way: rebuild it)");
        Result<std::vector<uint8_t>> geometry = EncodePlaceGeometry(f.geometry);
        if (!geometry.ok()) return geometry.status();
        map.places.push_back({std::move(f.descriptor), f.T_world_lidar, run.name, f.frame, f.stamp,
                              run.condition, std::move(geometry).value()});
    }
    return Status::Ok();
}

ObservationConfig ObservationConfigForModel(ObservationConfig config, const ModelInfo& info) {
    config.image.rows = info.elevation_rows;
    config.image.cols = info.elevation_cols;
    config.image.cell_size_m = info.elevation_cell_size_m;
    config.image.forward = info.elevation_forward;
    // Frames are downscaled to the network's input once, when they arrive (the same INTER_AREA
    // as the network's preprocessing, which then has nothing left to do).
    config.camera_width = info.image_width;
    config.camera_height = info.image_height;
    config.GrowMapToWindow();  // a wide model window needs a larger map than the default
    return config;
}

Result<std::vector<DescribedFrame>> DescribeRun(const Dataset& dataset, const RunInfo& run,
                                                const DescriptorModel& model,
                                                const DescribeOptions& options,
                                                const FrameProgress& progress,
                                                DescribeTiming* timing) {
    const ObservationConfig config = ObservationConfigForModel(options.observation, model.info());
    if (Status s = config.Validate(); !s.ok()) return s;
    ObservationBuilder builder(config);
    const auto& poses = dataset.PosesWorldLidar(run.name);
    const std::vector<int> kept = SelectFrames(poses, options.selection);
    std::vector<DescribedFrame> out;
    std::vector<PlaceObservation> pending;
    DescribeTiming t;
    // Embeds `observations` into the `field` of the last observations.size() frames of out.
    const auto embed = [&](const std::vector<PlaceObservation>& observations,
                           Descriptor DescribedFrame::*field) -> Status {
        std::vector<const PlaceObservation*> batch;
        for (const auto& o : observations) batch.push_back(&o);
        const auto t0 = Clock::now();
        Result<std::vector<Descriptor>> d = model.Embed(batch);
        t.embed_ms += Ms(t0, Clock::now());
        if (!d.ok())
            return Status(d.status().code(), "run " + run.name + ": " + d.status().message());
        const size_t first = out.size() - observations.size();
        for (size_t i = 0; i < d->size(); ++i) out[first + i].*field = std::move((*d)[i]);
        return Status::Ok();
    };
    const auto flush = [&]() -> Status {
        if (pending.empty()) return Status::Ok();
        if (Status s = embed(pending, &DescribedFrame::descriptor); !s.ok()) return s;
        t.descriptors += static_cast<int>(pending.size());
        if (options.half_turn) {
            std::vector<PlaceObservation> turned;
            for (const auto& o : pending) {
                Result<PlaceObservation> h = HalfTurn(o);
                if (!h.ok()) return h.status();
                turned.push_back(std::move(h).value());
            }
            if (Status s = embed(turned, &DescribedFrame::turned); !s.ok()) return s;
        }
        pending.clear();
        return Status::Ok();
    };
    size_t next = 0;
    const int last_needed = kept.empty() ? -1 : kept.back();
    for (int i = 0; i <= last_needed; ++i) {
        const bool keep = next < kept.size() && kept[next] == i;
        Result<Frame> frame = dataset.Load(run.name, i, keep ? kFrameAll : kFrameCloud);
        if (!frame.ok()) return frame.status();
        const auto t0 = Clock::now();
        Eigen::Isometry3d pose = frame->T_world_lidar;
        if (options.odometry_poses) {
            if (!frame->T_world_lidar_odom)
                return Status::BadInput(Where(run, i) + "no odometry poses in this dataset");
            pose = *frame->T_world_lidar_odom;
        }
        if (Status s = builder.AddScan(frame->cloud, pose, frame->stamp); !s.ok())
            return Status::BadInput(Where(run, i) + s.message());
        if (keep) {
            ++next;
            if (!frame->image.empty()) {
                if (Status s = builder.SetCamera(frame->image, frame->intrinsics,
                                                 frame->T_lidar_camera, frame->stamp);
                    !s.ok())
                    return Status::BadInput(Where(run, i) + s.message());
            }
            Result<PlaceObservation> obs = builder.Build();
            if (!obs.ok())
                return Status(obs.status().code(), Where(run, i) + obs.status().message());
            t.observation_ms += Ms(t0, Clock::now());
            out.push_back({i, frame->stamp, frame->T_world_lidar, {}, {}, {}});
            ElevationImage& e = out.back().geometry;
            const ElevationImage* g = ImageForSampling(*obs, GeometrySampling::kMean);
            if (!g) return Status::Internal(Where(run, i) + "no geometry image was built");
            e.grey = g->grey;
            e.config = g->config;
            e.T_lidar_window = g->T_lidar_window;
            pending.push_back(std::move(obs).value());
            if (static_cast<int>(pending.size()) >= std::max(options.batch, 1))
                if (Status s = flush(); !s.ok()) return s;
        } else {
            t.observation_ms += Ms(t0, Clock::now());
        }
        if (progress) progress(i + 1);
    }
    if (Status s = flush(); !s.ok()) return s;
    if (timing) *timing = t;
    return out;
}

Result<std::vector<ScanContextFrame>> ScanContextRun(const Dataset& dataset, const RunInfo& run,
                                                     const ScanContextConfig& config,
                                                     const FrameSelection& selection,
                                                     const FrameProgress& progress,
                                                     double* ms_per_descriptor) {
    const std::vector<int> kept = SelectFrames(dataset.PosesWorldLidar(run.name), selection);
    std::vector<ScanContextFrame> out;
    double ms = 0;
    for (int i : kept) {
        Result<Frame> frame = dataset.Load(run.name, i, kFrameCloud);
        if (!frame.ok()) return frame.status();
        const auto t0 = Clock::now();
        out.push_back(
            {i, frame->stamp, frame->T_world_lidar, MakeScanContext(frame->cloud, config)});
        ms += Ms(t0, Clock::now());
        if (progress) progress(i + 1);
    }
    if (ms_per_descriptor) *ms_per_descriptor = out.empty() ? 0 : ms / out.size();
    return out;
}

}  // namespace coral
