#pragma once
// The end-to-end latency of a run of queries as a cumulative distribution (`coral-client bench
// --plot`): for every latency x, the share of the queries sent that were answered OK within x.
// Queries without a reply (or refused, e.g. OVERLOADED) never count, so a curve that stops below
// 1 shows the share not served.
#include <string>
#include <vector>

#include "common/core/Status.hpp"

namespace coral {

struct LatencySamples {
    std::string label;               // e.g. a robot id, or "all"
    std::vector<double> latency_ms;  // one per query answered OK
    size_t sent = 0;                 // queries sent (>= answered OK)
};

// The nearest-rank percentile (q in [0, 1]) of v; 0 when v is empty.
double NearestRankPercentile(std::vector<double> v, double q);

// The share of `s.sent` answered within each of `x_ms` (0 when nothing was sent).
std::vector<double> CumulativeShare(const LatencySamples& s, const std::vector<double>& x_ms);

// A log-latency axis from the fastest to the slowest reply; the legend gives each series' p50,
// p99 and how many of those sent were not answered OK. BAD_INPUT when no series has a finite,
// positive latency.
Status WriteLatencyCdf(const std::vector<LatencySamples>& series, const std::string& title,
                       const std::string& png_path);

}  // namespace coral
