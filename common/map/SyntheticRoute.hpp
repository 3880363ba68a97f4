#pragma once
// Route-like synthetic descriptor maps for index tests and benchmarks: a random walk on the unit
// sphere (neighbouring places alike, distant ones unrelated), and queries that are noisy copies
// of stored places. Uniform random 256-D data has no structure any index could use.
#include <cstddef>
#include <vector>

#include "common/core/Types.hpp"

namespace coral {

struct SyntheticRouteConfig {
    int dim = 256;
    double step_per_dim = 0.02;  // random-walk step (std. dev. per dimension, before normalising)
    double query_noise_per_dim = 0.01;
    unsigned seed = 7;
};

std::vector<Descriptor> MakeRouteDescriptors(size_t count, const SyntheticRouteConfig& config);

// count queries, each a re-normalised noisy copy of a random stored place (its index in source).
std::vector<Descriptor> MakeNoisyQueries(const std::vector<Descriptor>& places, size_t count,
                                         const SyntheticRouteConfig& config,
                                         std::vector<int>* source = nullptr);

}  // namespace coral
