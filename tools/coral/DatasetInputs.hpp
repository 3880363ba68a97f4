#pragma once
// Options and set-up shared by `coral build-map` and `coral eval`: the model, the dataset and its
// runs, and how frames become observations (common/eval/RunDescriptors.hpp).
#include <CLI/CLI.hpp>
#include <memory>
#include <string>
#include <vector>

#include "common/eval/RunDescriptors.hpp"

namespace coral::tools {

struct DatasetArgs {
    std::string model, dataset, runs, config;
    double every_m = 2.0;
    int first_frame = 0;
    int batch = 8;
    int threads = 0;
    std::string precision = "fp32";  // ModelLoadOptions::precision (eval's --precision)
    bool odometry = false;
};

// Adds --model (required when model_required), --dataset (unless the command makes its own
// dataset), --runs, --every-m, --first-frame, --config, --batch, --threads, --precision,
// --odometry.
void AddDatasetOptions(CLI::App* sub, DatasetArgs& args, bool model_required,
                       const std::string& verb, bool with_dataset = true);

struct DatasetInputs {
    std::shared_ptr<DescriptorModel> model;  // null when no --model was given
    std::shared_ptr<Dataset> dataset;
    std::vector<RunInfo> runs;  // --runs in that order, else every run
    DescribeOptions describe;
};

// Opens args.dataset, or takes `dataset` when one is given (a simulated town rendered live).
Result<DatasetInputs> OpenDatasetInputs(const DatasetArgs& args,
                                        std::shared_ptr<Dataset> dataset = nullptr);

}  // namespace coral::tools
