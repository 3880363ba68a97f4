#pragma once
// PlaceObservation for one dataset frame, through the same ObservationBuilder as the server:
// the N scans up to the frame are fused with their poses, then that frame's camera image.
#include <functional>
#include <string>

#include "common/core/Status.hpp"
#include "common/dataset/Dataset.hpp"
#include "common/elevation/ObservationBuilder.hpp"

namespace coral {

// Called after each fused scan with (done, total).
using ScanProgress = std::function<void(int, int)>;

struct DatasetObservationOptions {
    int accumulate_scans = 10;   // frames max(0, F - N + 1) .. F
    bool use_odometry = false;   // poses from <run>_odom.txt instead of ground truth
    bool with_image = true;      // read and attach the frame's camera image
    bool require_image = false;  // with_image: a missing image_2 file is an error (else no camera)
    ScanProgress progress;       // optional
};

// obs.T_world_lidar is the frame's pose in the dataset's world frame.
// BAD_INPUT / NOT_FOUND for an unknown run, a frame out of range, a missing odometry file or
// files the reader rejects (the message names them).
Result<PlaceObservation> ObservationFromDataset(const Dataset& dataset, const std::string& run,
                                                int frame, const DatasetObservationOptions& options,
                                                const ObservationConfig& config);
// Shorthand: ground-truth poses, with the image.
Result<PlaceObservation> ObservationFromDataset(const Dataset& dataset, const std::string& run,
                                                int frame, int accumulate_scans,
                                                const ObservationConfig& config);

// Feeds frames [first, frame] of a run to a builder (reset first); used by the above and by
// callers that keep one builder across consecutive frames.
Status AccumulateDatasetScans(const Dataset& dataset, const std::string& run, int first, int frame,
                              bool use_odometry, ObservationBuilder& builder,
                              const ScanProgress& progress = {});

}  // namespace coral
