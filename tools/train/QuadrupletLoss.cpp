#include "tools/train/QuadrupletLoss.hpp"

namespace coral::train {

torch::Tensor LazyQuadrupletLoss(const torch::Tensor& d, const std::vector<Tuple>& tuples,
                                 const LossConfig& config) {
    if (tuples.empty()) return torch::zeros({}, d.options());
    std::vector<torch::Tensor> losses;
    losses.reserve(tuples.size());
    const bool squared = config.distance != "euclidean";
    auto sq = [squared](const torch::Tensor& a, const torch::Tensor& b) {
        torch::Tensor d2 = (a - b).pow(2).sum(-1);
        return squared ? d2 : (d2 + 1e-12).sqrt();
    };
    for (const Tuple& t : tuples) {
        const torch::Tensor a = d[t.anchor];
        const torch::Tensor pos = d.index_select(0, torch::tensor(t.positives, torch::kLong));
        const torch::Tensor neg = d.index_select(0, torch::tensor(t.negatives, torch::kLong));
        const torch::Tensor d_pos = sq(pos, a.unsqueeze(0)).max();  // farthest positive
        torch::Tensor loss = torch::relu(config.alpha + d_pos - sq(neg, a.unsqueeze(0))).max();
        if (t.other >= 0) {
            const torch::Tensor o = d[t.other];
            if (config.second_term == "anchor") {
                loss = loss + torch::relu(config.beta + d_pos - sq(o, a));
            } else {
                loss = loss + torch::relu(config.beta + d_pos - sq(neg, o.unsqueeze(0))).max();
            }
        }
        losses.push_back(loss);
    }
    return torch::stack(losses).mean();
}

}  // namespace coral::train
