#pragma once
// Place-recognition recall (PointNetVLAD protocol, FACTS Sec. 4): a query is a hit at N when one of
// its N best database places lies within positive_radius_m; queries with no database place that
// close are skipped; recall@1% uses N = max(round(|db| / 100), 1).
#include <Eigen/Core>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "common/map/PlaceIndex.hpp"

namespace coral {

struct RecallConfig {
    double positive_radius_m = 25.0;  // horizontal (x, y) distance of a true revisit
    int max_n = 25;                   // recall@1 .. recall@max_n
};

struct RecallResult {
    std::vector<double> recall_at_n;  // [0] = recall@1 ... [max_n - 1]
    double recall_at_1pct = 0.0;
    int one_percent_n = 1;  // the N of recall@1%
    int num_queries = 0;    // queries with at least one true place
    int num_skipped = 0;    // queries without one (not counted)
    int db_size = 0;
    double recall_at_1() const { return recall_at_n.empty() ? 0.0 : recall_at_n[0]; }
};

int OnePercentN(size_t db_size);

// Top-1 outcome of one query, for the open-set decision (is the best match a revisit at all?).
struct OpenSetSample {
    float top1_distance = 0.f;
    bool top1_correct = false;  // the best match is within the radius
    bool has_positive = false;  // some database place is within the radius
};

// ranked[q]: database indices for query q, best first (at least max(max_n, 1%) long when the
// database is that large). Positions are horizontal (x, y) [m].
RecallResult ComputeRecall(const std::vector<Eigen::Vector2d>& db_xy,
                           const std::vector<Eigen::Vector2d>& query_xy,
                           const std::vector<std::vector<Match>>& ranked,
                           const RecallConfig& config,
                           std::vector<OpenSetSample>* open_set = nullptr);

// Mean of several results (each pair of runs weighs the same, as in PointNetVLAD); pairs with no
// query are left out. num_queries and num_skipped are sums, db_size the mean.
RecallResult MeanRecall(const std::vector<RecallResult>& results);

}  // namespace coral
