#pragma once
// Descriptors of a dataset run computed exactly as the server computes them: every scan of the
// run fused by the ObservationBuilder (common/elevation) at its pose, the camera frame set, an
// observation built at each selected frame and embedded by DescriptorModel::Embed in batches.
// Used by `coral build-map` and `coral eval`, so maps and evaluations share one code path.
#include <functional>
#include <string>
#include <vector>

#include "common/dataset/Dataset.hpp"
#include "common/elevation/ObservationBuilder.hpp"
#include "common/eval/ScanContext.hpp"
#include "common/map/PlaceMap.hpp"
#include "common/net/DescriptorModel.hpp"

namespace coral {

struct FrameSelection {
    double every_m =
        2.0;              // keep a frame once it is this far (ground truth, x-y) from the last kept
    int first_frame = 0;  // earlier frames are fused into the map but never kept (warm-up)
};

// Kept frames of a run, by travelled ground-truth distance; the first eligible frame is kept.
std::vector<int> SelectFrames(const std::vector<Eigen::Isometry3d>& T_world_lidar,
                              const FrameSelection& selection);

struct DescribedFrame {
    int frame = 0;
    TimestampNs stamp = 0;
    Eigen::Isometry3d T_world_lidar = Eigen::Isometry3d::Identity();  // ground truth
    Descriptor descriptor;
    Descriptor turned;  // of the half-turned observation (DescribeOptions::half_turn), else empty
    // The observation's geometry image (BuildGeometryImage; grey, config and T_lidar_window
    // only): what a map stores as the place's geometry and what registration reads.
    ElevationImage geometry;
};

struct DescribeOptions {
    FrameSelection selection;
    ObservationConfig observation;  // image rows / cols are taken from the model
    int batch = 8;                  // observations per Embed call
    bool odometry_poses = false;    // fuse scans at the drifting odometry (as a robot would)
    bool half_turn = false;  // also embed each observation turned by 180 deg (common/elevation)
};

struct DescribeTiming {
    double observation_ms = 0;  // building observations (elevation map + image + projection)
    double embed_ms = 0;        // DescriptorModel::Embed
    int descriptors = 0;
};

// Appends a described run to a reference map, one place per frame (what `coral build-map`
// stores), each with its geometry (common/registration/PlaceGeometry) in the map's geometry
// window (set from the frames when the map has none; frames of another window are an error).
Status AppendPlaces(PlaceMap& map, const RunInfo& run, std::vector<DescribedFrame> frames);

// progress(frames_done) is called after every frame of the run.
using FrameProgress = std::function<void(int frames_done)>;

Result<std::vector<DescribedFrame>> DescribeRun(const Dataset& dataset, const RunInfo& run,
                                                const DescriptorModel& model,
                                                const DescribeOptions& options,
                                                const FrameProgress& progress,
                                                DescribeTiming* timing = nullptr);

// Scan Context of each selected frame's own scan (no accumulation, as in the Scan Context paper).
struct ScanContextFrame {
    int frame = 0;
    TimestampNs stamp = 0;
    Eigen::Isometry3d T_world_lidar = Eigen::Isometry3d::Identity();
    ScanContext scan_context;
};

Result<std::vector<ScanContextFrame>> ScanContextRun(const Dataset& dataset, const RunInfo& run,
                                                     const ScanContextConfig& config,
                                                     const FrameSelection& selection,
                                                     const FrameProgress& progress,
                                                     double* ms_per_descriptor = nullptr);

// The observation config the server would use with this model (image size from the model).
ObservationConfig ObservationConfigForModel(ObservationConfig config, const ModelInfo& info);

}  // namespace coral
