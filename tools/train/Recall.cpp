#include "tools/train/Recall.hpp"

#include <algorithm>
#include <map>

namespace coral::train {

RecallResult CrossRunRecallAt1(const torch::Tensor& descriptors,
                               const std::vector<SampleMeta>& meta,
                               const std::vector<std::string>& query_runs, double distance_m) {
    std::map<std::pair<int, std::string>, std::vector<int>> runs;
    for (size_t i = 0; i < meta.size(); ++i)
        runs[{meta[i].dataset, meta[i].run}].push_back(static_cast<int>(i));
    torch::Tensor d = torch::cdist(descriptors, descriptors).contiguous();
    const float* p = d.data_ptr<float>();
    const int n = static_cast<int>(meta.size());
    RecallResult result;
    double sum = 0.0;
    for (const auto& [qkey, queries] : runs) {
        if (!query_runs.empty() &&
            std::find(query_runs.begin(), query_runs.end(), qkey.second) == query_runs.end())
            continue;
        for (const auto& [dkey, db] : runs) {
            if (dkey == qkey || dkey.first != qkey.first) continue;
            int hits = 0, valid = 0;
            for (int q : queries) {
                const Eigen::Vector3d pq = meta[q].T_world_lidar.translation();
                bool has_true = false;
                int best = -1;
                float best_d = 0.f;
                for (int j : db) {
                    if ((meta[j].T_world_lidar.translation() - pq).head<2>().norm() <= distance_m)
                        has_true = true;
                    const float dj = p[static_cast<size_t>(q) * n + j];
                    if (best < 0 || dj < best_d) {
                        best = j;
                        best_d = dj;
                    }
                }
                if (!has_true) continue;
                ++valid;
                if ((meta[best].T_world_lidar.translation() - pq).head<2>().norm() <= distance_m)
                    ++hits;
            }
            if (valid == 0) continue;
            sum += double(hits) / valid;
            ++result.pairs;
            result.queries += valid;
        }
    }
    result.recall_at_1 = result.pairs > 0 ? sum / result.pairs : 0.0;
    return result;
}

}  // namespace coral::train
