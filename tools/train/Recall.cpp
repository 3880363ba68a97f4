#include "tools/train/Recall.hpp"

#include <algorithm>
#include <cmath>
#include <map>

namespace coral::train {

RecallResult CrossRunRecallAt1(const torch::Tensor& descriptors,
                               const std::vector<SampleMeta>& meta,
                               const std::vector<std::pair<int, std::string>>& query_runs,
                               double distance_m) {
    std::map<std::pair<int, std::string>, std::vector<int>> runs;
    for (size_t i = 0; i < meta.size(); ++i)
        runs[{meta[i].dataset, meta[i].run}].push_back(static_cast<int>(i));
    torch::Tensor d = torch::cdist(descriptors, descriptors).contiguous();
    const float* p = d.data_ptr<float>();
    const int n = static_cast<int>(meta.size());
    RecallResult result;
    if (descriptors.size(0) > 0)
        result.spread =
            (descriptors - descriptors.mean(0, true)).pow(2).sum(1).mean().item<double>();
    double sum = 0.0, same_sum = 0.0, reverse_sum = 0.0;
    for (const auto& [qkey, queries] : runs) {
        if (!query_runs.empty() &&
            std::find(query_runs.begin(), query_runs.end(), qkey) == query_runs.end())
            continue;
        for (const auto& [dkey, db] : runs) {
            if (dkey == qkey || dkey.first != qkey.first) continue;
            int hits = 0, valid = 0, opposite = 0;
            for (int q : queries) {
                const Eigen::Vector3d pq = meta[q].T_world_lidar.translation();
                bool has_true = false;
                int best = -1, nearest = -1;
                float best_d = 0.f;
                double nearest_m = 0.0;
                for (int j : db) {
                    const double m = (meta[j].T_world_lidar.translation() - pq).head<2>().norm();
                    if (m <= distance_m) has_true = true;
                    if (nearest < 0 || m < nearest_m) {
                        nearest = j;
                        nearest_m = m;
                    }
                    const float dj = p[static_cast<size_t>(q) * n + j];
                    if (best < 0 || dj < best_d) {
                        best = j;
                        best_d = dj;
                    }
                }
                if (!has_true) continue;
                ++valid;
                const Eigen::Vector3d fq = meta[q].T_world_lidar.linear().col(0);
                const Eigen::Vector3d fd = meta[nearest].T_world_lidar.linear().col(0);
                if (fq.head<2>().dot(fd.head<2>()) < 0.0) ++opposite;
                if ((meta[best].T_world_lidar.translation() - pq).head<2>().norm() <= distance_m)
                    ++hits;
            }
            if (valid == 0) continue;
            sum += double(hits) / valid;
            ++result.pairs;
            if (2 * opposite > valid) {
                reverse_sum += double(hits) / valid;
                ++result.reverse_pairs;
            } else {
                same_sum += double(hits) / valid;
                ++result.same_pairs;
            }
            result.queries += valid;
        }
    }
    result.recall_at_1 = result.pairs > 0 ? sum / result.pairs : 0.0;
    if (result.same_pairs > 0) result.same_recall_at_1 = same_sum / result.same_pairs;
    if (result.reverse_pairs > 0) result.reverse_recall_at_1 = reverse_sum / result.reverse_pairs;
    return result;
}

}  // namespace coral::train
