#pragma once
// Evaluation protocols over a set of runs (FACTS Sec. 4):
//  - cross-run (PointNetVLAD): every ordered pair of different runs, database = one run,
//    queries = the other; recall averaged over pairs, broken down by the query run's condition
//    and by direction ("same": both runs driven the same way, "reverse": opposite ways);
//  - kitti (paper Sec. IV-A): per run, the first database_s seconds are the database and the
//    rest the queries; averaged over runs.
// Both also break recall down by the direction of each revisit (per_revisit_direction: "same"
// when a true database place heads within 90 degrees of the query, "reverse" when all of them
// head the other way;
// runs that pass streets both ways, coral sim --route tour, need this rather than the runs'
// directions); each direction's open-set samples also hold the queries with no true place (the
// negatives), so precision per direction is meaningful.
// The descriptor is hidden behind a RankFn so learned descriptors and Scan Context share it.
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "common/eval/Recall.hpp"

namespace coral {

struct EvalRun {
    std::string name;
    std::string condition = "unknown";
    std::string direction = "forward";
};

// One evaluated frame.
struct EvalItem {
    int run = 0;  // index into the runs
    int frame = 0;
    Eigen::Vector2d xy{0, 0};       // ground-truth horizontal position [m]
    double time_s = 0.0;            // since the run's first frame [s]
    Eigen::Vector2d heading{1, 0};  // horizontal forward direction (unit) of the LiDAR
};

// For each query item, database matches (Match::place indexes `db`), best first, k long.
using RankFn = std::function<std::vector<std::vector<Match>>(
    const std::vector<int>& db, const std::vector<int>& queries, int k)>;

struct PairRecall {
    int db_run = 0;
    int query_run = 0;
    RecallResult recall;
};

struct ProtocolConfig {
    RecallConfig recall;
    double kitti_database_s = 170.0;  // kitti protocol: database = the first this many seconds
};

struct ProtocolResult {
    std::string protocol;  // cross-run | kitti
    RecallResult overall;
    std::vector<PairRecall> pairs;
    std::map<std::string, RecallResult> per_condition;
    std::map<std::string, RecallResult> per_direction;          // by the runs' directions
    std::map<std::string, RecallResult> per_revisit_direction;  // by each revisit's heading
    std::vector<OpenSetSample> open_set;  // top-1 outcome of every query, skipped ones included
    // Per revisit direction: its queries' and the no-true-place queries' top-1 outcomes.
    std::map<std::string, std::vector<OpenSetSample>> open_set_per_direction;
};

ProtocolResult EvaluateCrossRun(const std::vector<EvalRun>& runs,
                                const std::vector<EvalItem>& items, const RankFn& rank,
                                const ProtocolConfig& config);
ProtocolResult EvaluateKitti(const std::vector<EvalRun>& runs, const std::vector<EvalItem>& items,
                             const RankFn& rank, const ProtocolConfig& config);

}  // namespace coral
