#pragma once
// Timing for `coral bench-model` (RepeatFor) and where the milliseconds of one forward pass go
// (`--profile`): each stage of CoralVladImpl::forward run alone on the previous stage's output.
#include <functional>
#include <string>
#include <vector>

#include "common/net/CoralVlad.hpp"

namespace coral::tools {

// Runs fn `warmups` times, then repeatedly until at least `seconds` and 3 runs have passed. With
// idle_ms > 0 the thread sleeps that long before each run (not timed): a pass after an idle core,
// as the server's worker makes one between a robot's queries.
struct Repeated {
    double ms = 0.0;  // per run (the mean)
    // The median and the fastest tenth of the runs: on a shared machine a neighbour's burst
    // lengthens some runs, which moves the mean more than the median.
    double median_ms = 0.0, p10_ms = 0.0;
    int runs = 0;
};
Repeated RepeatFor(const std::function<void()>& fn, double seconds, int warmups = 1,
                   double idle_ms = 0.0);

struct StageTime {
    std::string stage;
    double ms = 0.0;  // per forward pass of the whole batch
};

// visual stream, projection to the BEV grid, structural stream (with its rotation-pooling copies),
// NetVLAD, MLP with the final normalisation; stages the variant lacks are left out.
std::vector<StageTime> ProfileStages(net::CoralVladImpl& net, const net::NetInput& input,
                                     double seconds_per_stage, double idle_ms = 0.0);

}  // namespace coral::tools
