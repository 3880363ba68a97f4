#pragma once
// `coral train` without the command line: samples, schedule, validation, checkpoints.
#include <string>
#include <vector>

#include "common/core/Status.hpp"
#include "tools/train/Checkpoint.hpp"
#include "tools/train/TrainConfig.hpp"

namespace coral::train {

struct TrainOptions {
    std::vector<std::string> datasets;  // training datasets (different seeds = different towns)
    std::string val_dataset;            // optional: validate on all runs of this dataset instead
    std::string out;        // model file (best validation recall); OUT.ckpt = last epoch
    std::string cache_dir;  // empty = <dataset>/.coral_cache
    bool resume = false;
    std::string
        init_from;  // optional model file whose weights start the training (not with resume)
    bool progress = true;
    std::string command_line;  // stored in the model's notes
};

struct TrainSummary {
    TrainState state;
    int train_samples = 0;
    int val_samples = 0;
    int anchors = 0;
    double cache_seconds = 0.0;
};

Result<TrainSummary> RunTraining(const TrainConfig& config, const TrainOptions& options);

}  // namespace coral::train
