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
    // The same split by pair direction: runs driven the same way (query and its nearest database
    // frame head within 90 degrees, by majority of queries) or opposite ways; -1 = no such pair.
    double same_recall_at_1 = -1.0;
    double reverse_recall_at_1 = -1.0;
    // Mean squared distance of the descriptors to their mean (1 - |mean|^2 for unit vectors):
    // near 0 = collapsed, all descriptors alike.
    double spread = 0.0;
    int same_pairs = 0;
    int reverse_pairs = 0;
};

// descriptors [meta.size(), D]; query_runs: (dataset index, run name) of the query runs (run
// names repeat across datasets); empty = every run is a query run.
RecallResult CrossRunRecallAt1(const torch::Tensor& descriptors,
                               const std::vector<SampleMeta>& meta,
                               const std::vector<std::pair<int, std::string>>& query_runs,
                               double distance_m);

}  // namespace coral::train
