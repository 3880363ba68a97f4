#pragma once
// Where the milliseconds of one forward pass go (`coral bench-model --profile`): each stage of
// CoralVladImpl::forward run alone on the previous stage's output, repeated for a minimum time.
#include <string>
#include <utility>
#include <vector>

#include "common/net/CoralVlad.hpp"

namespace coral::tools {

struct StageTime {
    std::string stage;
    double ms = 0.0;  // per forward pass of the whole batch
};

// visual stream, projection to the BEV grid, structural stream (with its rotation-pooling copies),
// NetVLAD, MLP with the final normalisation; stages the variant lacks are left out.
std::vector<StageTime> ProfileStages(net::CoralVladImpl& net, const net::NetInput& input,
                                     double seconds_per_stage);

}  // namespace coral::tools
