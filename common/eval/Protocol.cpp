#include "common/eval/Protocol.hpp"

#include <algorithm>

namespace coral {
namespace {

PairRecall EvaluatePair(int db_run, int query_run, const std::vector<int>& db,
                        const std::vector<int>& queries, const std::vector<EvalItem>& items,
                        const RankFn& rank, const ProtocolConfig& config,
                        std::vector<OpenSetSample>* open_set) {
    PairRecall pr{db_run, query_run, {}};
    std::vector<Eigen::Vector2d> db_xy, q_xy;
    for (int i : db) db_xy.push_back(items[i].xy);
    for (int i : queries) q_xy.push_back(items[i].xy);
    const int k = std::min<int>(static_cast<int>(db.size()),
                                std::max(config.recall.max_n, OnePercentN(db.size())));
    std::vector<std::vector<Match>> ranked;
    if (!db.empty() && !queries.empty()) ranked = rank(db, queries, k);
    pr.recall = ComputeRecall(db_xy, q_xy, ranked, config.recall, open_set);
    return pr;
}

// The pair's queries split by the direction of their revisit: "same" when a true database place
// heads within 90 degrees of the query, "reverse" when all its true places head the other way;
// those without a true place go with both directions (the negatives of each direction's
// open-set curve). A direction with no revisit in this pair adds nothing.
void EvaluateRevisits(int db_run, int query_run, const std::vector<int>& db,
                      const std::vector<int>& queries, const std::vector<EvalItem>& items,
                      const RankFn& rank, const ProtocolConfig& config,
                      std::map<std::string, std::vector<RecallResult>>& by_revisit,
                      ProtocolResult& out) {
    std::map<std::string, std::vector<int>> split;
    std::map<std::string, int> revisits;
    const double r2 = config.recall.positive_radius_m * config.recall.positive_radius_m;
    for (int q : queries) {
        // "same" when some true place was driven the query's way; "reverse" when every true
        // place was driven the other way (only then must the descriptor match across directions).
        bool same = false, reverse = false;
        for (int i : db) {
            if ((items[i].xy - items[q].xy).squaredNorm() > r2) continue;
            (items[q].heading.dot(items[i].heading) >= 0 ? same : reverse) = true;
        }
        if (!same && !reverse) {
            split["same"].push_back(q);
            split["reverse"].push_back(q);
        } else {
            const char* direction = same ? "same" : "reverse";
            split[direction].push_back(q);
            ++revisits[direction];
        }
    }
    for (const auto& [direction, qs] : split)
        if (revisits[direction] > 0)
            by_revisit[direction].push_back(EvaluatePair(db_run, query_run, db, qs, items, rank,
                                                         config,
                                                         &out.open_set_per_direction[direction])
                                                .recall);
}

void Summarise(const std::vector<EvalRun>& runs, ProtocolResult& out) {
    std::vector<RecallResult> all;
    std::map<std::string, std::vector<RecallResult>> by_condition, by_direction;
    for (const PairRecall& p : out.pairs) {
        all.push_back(p.recall);
        by_condition[runs[p.query_run].condition].push_back(p.recall);
        const bool same = runs[p.query_run].direction == runs[p.db_run].direction;
        by_direction[same ? "same" : "reverse"].push_back(p.recall);
    }
    out.overall = MeanRecall(all);
    for (const auto& [c, v] : by_condition) out.per_condition[c] = MeanRecall(v);
    for (const auto& [d, v] : by_direction) out.per_direction[d] = MeanRecall(v);
}

std::vector<std::vector<int>> ItemsByRun(size_t num_runs, const std::vector<EvalItem>& items) {
    std::vector<std::vector<int>> by_run(num_runs);
    for (size_t i = 0; i < items.size(); ++i)
        if (items[i].run >= 0 && static_cast<size_t>(items[i].run) < num_runs)
            by_run[items[i].run].push_back(static_cast<int>(i));
    return by_run;
}

}  // namespace

ProtocolResult EvaluateCrossRun(const std::vector<EvalRun>& runs,
                                const std::vector<EvalItem>& items, const RankFn& rank,
                                const ProtocolConfig& config) {
    ProtocolResult out;
    out.protocol = "cross-run";
    const auto by_run = ItemsByRun(runs.size(), items);
    std::map<std::string, std::vector<RecallResult>> by_revisit;
    for (size_t d = 0; d < runs.size(); ++d)
        for (size_t q = 0; q < runs.size(); ++q)
            if (d != q && !by_run[d].empty() && !by_run[q].empty()) {
                out.pairs.push_back(EvaluatePair(static_cast<int>(d), static_cast<int>(q),
                                                 by_run[d], by_run[q], items, rank, config,
                                                 &out.open_set));
                EvaluateRevisits(static_cast<int>(d), static_cast<int>(q), by_run[d], by_run[q],
                                 items, rank, config, by_revisit, out);
            }
    Summarise(runs, out);
    for (const auto& [d, v] : by_revisit) out.per_revisit_direction[d] = MeanRecall(v);
    return out;
}

ProtocolResult EvaluateKitti(const std::vector<EvalRun>& runs, const std::vector<EvalItem>& items,
                             const RankFn& rank, const ProtocolConfig& config) {
    ProtocolResult out;
    out.protocol = "kitti";
    const auto by_run = ItemsByRun(runs.size(), items);
    std::map<std::string, std::vector<RecallResult>> by_revisit;
    for (size_t r = 0; r < runs.size(); ++r) {
        std::vector<int> db, queries;
        for (int i : by_run[r])
            (items[i].time_s < config.kitti_database_s ? db : queries).push_back(i);
        if (db.empty() || queries.empty()) continue;
        out.pairs.push_back(EvaluatePair(static_cast<int>(r), static_cast<int>(r), db, queries,
                                         items, rank, config, &out.open_set));
        EvaluateRevisits(static_cast<int>(r), static_cast<int>(r), db, queries, items, rank, config,
                         by_revisit, out);
    }
    Summarise(runs, out);
    for (const auto& [d, v] : by_revisit) out.per_revisit_direction[d] = MeanRecall(v);
    return out;
}

}  // namespace coral
