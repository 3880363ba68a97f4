#include "common/eval/Recall.hpp"

#include <algorithm>
#include <cmath>

namespace coral {

int OnePercentN(size_t db_size) {
    return std::max(1, static_cast<int>(std::lround(static_cast<double>(db_size) / 100.0)));
}

RecallResult ComputeRecall(const std::vector<Eigen::Vector2d>& db_xy,
                           const std::vector<Eigen::Vector2d>& query_xy,
                           const std::vector<std::vector<Match>>& ranked,
                           const RecallConfig& config, std::vector<OpenSetSample>* open_set) {
    RecallResult r;
    r.db_size = static_cast<int>(db_xy.size());
    r.one_percent_n = OnePercentN(db_xy.size());
    r.recall_at_n.assign(std::max(config.max_n, 1), 0.0);
    const double r2 = config.positive_radius_m * config.positive_radius_m;
    std::vector<int> hits_at(r.recall_at_n.size(), 0);
    int hits_1pct = 0;
    for (size_t q = 0; q < query_xy.size() && q < ranked.size(); ++q) {
        const auto is_true = [&](int place) {
            return place >= 0 && place < r.db_size &&
                   (db_xy[place] - query_xy[q]).squaredNorm() <= r2;
        };
        bool has_positive = false;
        for (size_t i = 0; i < db_xy.size() && !has_positive; ++i)
            has_positive = is_true(static_cast<int>(i));
        const std::vector<Match>& list = ranked[q];
        if (open_set && !list.empty())
            open_set->push_back({list[0].distance, is_true(list[0].place), has_positive});
        if (!has_positive) {
            ++r.num_skipped;
            continue;
        }
        ++r.num_queries;
        int first_hit = -1;  // rank (0-based) of the first true place in the list
        for (size_t i = 0; i < list.size(); ++i)
            if (is_true(list[i].place)) {
                first_hit = static_cast<int>(i);
                break;
            }
        if (first_hit < 0) continue;
        for (size_t n = first_hit; n < hits_at.size(); ++n) ++hits_at[n];
        hits_1pct += first_hit < r.one_percent_n;
    }
    if (r.num_queries > 0) {
        for (size_t n = 0; n < hits_at.size(); ++n)
            r.recall_at_n[n] = double(hits_at[n]) / r.num_queries;
        r.recall_at_1pct = double(hits_1pct) / r.num_queries;
    }
    return r;
}

RecallResult MeanRecall(const std::vector<RecallResult>& results) {
    RecallResult mean;
    int used = 0;
    double db = 0;
    for (const RecallResult& r : results) {
        mean.num_queries += r.num_queries;
        mean.num_skipped += r.num_skipped;
        if (r.num_queries == 0) continue;
        if (mean.recall_at_n.size() < r.recall_at_n.size())
            mean.recall_at_n.resize(r.recall_at_n.size(), 0.0);
        for (size_t n = 0; n < r.recall_at_n.size(); ++n) mean.recall_at_n[n] += r.recall_at_n[n];
        mean.recall_at_1pct += r.recall_at_1pct;
        db += r.db_size;
        ++used;
    }
    if (used > 0) {
        for (double& v : mean.recall_at_n) v /= used;
        mean.recall_at_1pct /= used;
        mean.db_size = static_cast<int>(std::lround(db / used));
        mean.one_percent_n = OnePercentN(mean.db_size);
    }
    return mean;
}

}  // namespace coral
