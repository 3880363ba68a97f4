#pragma once
// Validation recall@1 across runs (as the PointNetVLAD protocol, FACTS.md section 4): for every
// ordered pair of different runs of one dataset whose query run is a validation run, the
// database is the other run; a top-1 match within `distance_m` is a hit; queries without any
// database frame within `distance_m` are skipped; recall is averaged over pairs.
#include <torch/torch.h>

#include <string>
#include <vector>

#include "tools/train/Samples.hpp"

namespace coral::train {

struct RecallResult {
    double recall_at_1 = 0.0;
    int pairs = 0;
    int queries = 0;
};

// descriptors [meta.size(), D]; query_runs empty = every run is a query run.
RecallResult CrossRunRecallAt1(const torch::Tensor& descriptors,
                               const std::vector<SampleMeta>& meta,
                               const std::vector<std::string>& query_runs, double distance_m);

}  // namespace coral::train
