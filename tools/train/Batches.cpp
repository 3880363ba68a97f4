#include "tools/train/Batches.hpp"

#include <algorithm>
#include <map>
#include <numeric>

namespace coral::train {

BatchSampler::BatchSampler(const PlaceGraph& graph, const TrainConfig& config)
    : graph_(graph), config_(config) {}

std::vector<Batch> BatchSampler::Epoch(std::mt19937_64& rng) const {
    std::vector<int> anchors = graph_.Anchors();
    std::vector<Batch> batches;
    if (anchors.empty()) return batches;
    std::shuffle(anchors.begin(), anchors.end(), rng);
    size_t next = 0;
    std::uniform_int_distribution<int> any(0, static_cast<int>(anchors.size()) - 1);
    for (int b = 0; b < config_.batches_per_epoch; ++b) {
        Batch batch;
        std::map<int, int> slot;
        auto add = [&](int sample) {
            auto it = slot.find(sample);
            if (it != slot.end()) return it->second;
            const int s = static_cast<int>(batch.samples.size());
            batch.samples.push_back(sample);
            slot[sample] = s;
            return s;
        };
        // Anchors of one batch are different places, so they can be each other's negatives;
        // anchors too close to an earlier one wait for a later batch.
        for (int tries = 0; static_cast<int>(batch.groups.size()) < config_.groups_per_batch &&
                            tries < 4 * config_.groups_per_batch;
             ++tries) {
            if (next == anchors.size()) {
                std::shuffle(anchors.begin(), anchors.end(), rng);
                next = 0;
            }
            const int a = anchors[next++];
            bool clash = false;
            for (const Group& other : batch.groups)
                if (!graph_.IsNegative(batch.samples[other.anchor], a)) clash = true;
            if (clash) continue;
            Group group;
            group.anchor = add(a);
            std::vector<int> pos = graph_.Positives(a);
            std::shuffle(pos.begin(), pos.end(), rng);
            if (static_cast<int>(pos.size()) > config_.tuples.positives)
                pos.resize(config_.tuples.positives);
            for (int p : pos) group.positives.push_back(add(p));
            std::vector<int> tuple = pos;
            tuple.push_back(a);
            if (!hard_.empty() && !hard_[a].empty()) {
                std::vector<int> hard = hard_[a];
                std::shuffle(hard.begin(), hard.end(), rng);
                const int h =
                    std::min<int>(config_.hard_negatives_per_group, static_cast<int>(hard.size()));
                for (int i = 0; i < h; ++i) {
                    add(hard[i]);
                    tuple.push_back(hard[i]);
                }
            }
            // neg*: a random sample far from everything in the tuple.
            for (int attempt = 0; attempt < 64; ++attempt) {
                const int candidate = anchors[any(rng)];
                bool far = true;
                for (int t : tuple) far = far && graph_.IsNegative(candidate, t);
                if (far) {
                    group.other = add(candidate);
                    break;
                }
            }
            batch.groups.push_back(group);
        }
        batches.push_back(std::move(batch));
    }
    return batches;
}

std::vector<Tuple> BatchSampler::FormTuples(const Batch& batch, const torch::Tensor& descriptors,
                                            std::mt19937_64& rng) const {
    std::vector<Tuple> tuples;
    const int n = static_cast<int>(batch.samples.size());
    torch::Tensor dist;
    if (hard_mining()) dist = torch::cdist(descriptors, descriptors).contiguous();
    for (const Group& g : batch.groups) {
        const int a = batch.samples[g.anchor];
        Tuple t;
        t.anchor = g.anchor;
        t.positives.assign(g.positives.begin(), g.positives.end());
        if (t.positives.empty()) continue;
        std::vector<int> candidates;
        for (int s = 0; s < n; ++s) {
            if (s == g.other || !graph_.IsNegative(a, batch.samples[s])) continue;
            if (g.other >= 0 && !graph_.IsNegative(batch.samples[g.other], batch.samples[s]))
                continue;
            candidates.push_back(s);
        }
        t.other = g.other;
        if (candidates.empty()) {
            // Too few far frames in this batch for the second term: anchor-negative term only.
            t.other = -1;
            for (int s = 0; s < n; ++s)
                if (graph_.IsNegative(a, batch.samples[s])) candidates.push_back(s);
            if (candidates.empty()) continue;
        }
        if (hard_mining()) {
            const float* row = dist[g.anchor].data_ptr<float>();
            std::sort(candidates.begin(), candidates.end(),
                      [row](int x, int y) { return row[x] < row[y]; });
        } else {
            std::shuffle(candidates.begin(), candidates.end(), rng);
        }
        if (static_cast<int>(candidates.size()) > config_.tuples.negatives)
            candidates.resize(config_.tuples.negatives);
        t.negatives.assign(candidates.begin(), candidates.end());
        tuples.push_back(std::move(t));
    }
    return tuples;
}

std::vector<std::vector<int>> MineHardNegatives(const torch::Tensor& descriptors,
                                                const PlaceGraph& graph, int pool) {
    const int n = static_cast<int>(descriptors.size(0));
    std::vector<std::vector<int>> hard(n);
    if (n == 0 || pool <= 0) return hard;
    torch::Tensor d = torch::cdist(descriptors, descriptors).contiguous();
    const float* p = d.data_ptr<float>();
    std::vector<int> order(n);
    for (int a : graph.Anchors()) {
        std::iota(order.begin(), order.end(), 0);
        const float* row = p + static_cast<size_t>(a) * n;
        std::partial_sort(order.begin(), order.begin() + std::min(n, 4 * pool + 64), order.end(),
                          [row](int x, int y) { return row[x] < row[y]; });
        for (int j : order) {
            if (!graph.IsNegative(a, j)) continue;
            hard[a].push_back(j);
            if (static_cast<int>(hard[a].size()) == pool) break;
        }
    }
    return hard;
}

}  // namespace coral::train
