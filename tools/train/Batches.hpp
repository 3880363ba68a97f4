#pragma once
// Batches that are embedded once and hold many tuples (FACTS.md section 7): a batch is a set of
// anchors, each with its positives, its neg* and (stage 2) its mined hard negatives; every other
// frame of the batch that is far from an anchor serves as one of its negatives.
#include <torch/torch.h>

#include <random>
#include <vector>

#include "tools/train/PlaceGraph.hpp"
#include "tools/train/QuadrupletLoss.hpp"

namespace coral::train {

struct Group {
    int anchor = 0;  // slots in Batch::samples
    std::vector<int> positives;
    int other = -1;  // neg*
};

struct Batch {
    std::vector<int> samples;  // sample indices, each once
    std::vector<Group> groups;
};

class BatchSampler {
  public:
    BatchSampler(const PlaceGraph& graph, const TrainConfig& config);

    // Stage 2: per sample its nearest negatives in descriptor space (empty = stage 1).
    void SetHardNegatives(std::vector<std::vector<int>> hard) { hard_ = std::move(hard); }
    bool hard_mining() const { return !hard_.empty(); }

    std::vector<Batch> Epoch(std::mt19937_64& rng) const;
    // Negatives per tuple: random (stage 1) or the hardest by the batch's own descriptors
    // (stage 2, `descriptors` detached [batch, D]).
    std::vector<Tuple> FormTuples(const Batch& batch, const torch::Tensor& descriptors,
                                  std::mt19937_64& rng) const;

  private:
    const PlaceGraph& graph_;
    TrainConfig config_;
    std::vector<std::vector<int>> hard_;
};

// Per anchor the `pool` nearest samples in descriptor space that are negatives by pose
// (descriptors [n, D] of the graph's n samples).
std::vector<std::vector<int>> MineHardNegatives(const torch::Tensor& descriptors,
                                                const PlaceGraph& graph, int pool);

}  // namespace coral::train
