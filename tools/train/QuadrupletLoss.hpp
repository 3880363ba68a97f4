#pragma once
// Lazy quadruplet loss (paper Eq. 5, after PointNetVLAD): only the farthest positive and the
// hardest negative of a tuple contribute; squared Euclidean distances between descriptors.
#include <torch/torch.h>

#include <vector>

#include "tools/train/TrainConfig.hpp"

namespace coral::train {

// Indices into the rows of a batch's descriptor matrix.
struct Tuple {
    int64_t anchor = 0;
    std::vector<int64_t> positives;
    std::vector<int64_t> negatives;
    int64_t other = -1;  // neg*: dissimilar to the whole tuple; -1 = no second term
};

// Mean over tuples of
//   max_j [alpha + d(a, p+) - d(a, n_j)]+  +  max_k [beta + d(a, p+) - d(n*, n_k)]+
// with p+ the farthest positive (second term per LossConfig::second_term).
torch::Tensor LazyQuadrupletLoss(const torch::Tensor& descriptors, const std::vector<Tuple>& tuples,
                                 const LossConfig& config);

}  // namespace coral::train
