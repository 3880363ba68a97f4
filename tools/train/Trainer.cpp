#include "tools/train/Trainer.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "common/core/ProgressBar.hpp"
#include "tools/train/Augment.hpp"

namespace coral::train {
namespace {
std::unique_ptr<PlaceGraph> MakeGraph(const SampleSet& s, const TupleConfig& t) {
    return std::make_unique<PlaceGraph>(s.meta, t);
}
}  // namespace

uint64_t EpochSeed(uint64_t seed, int epoch) {
    uint64_t x = seed * 0x9e3779b97f4a7c15ull + static_cast<uint64_t>(epoch) + 1;
    x ^= x >> 31;
    x *= 0xbf58476d1ce4e5b9ull;
    return x ^ (x >> 29);
}

Trainer::Trainer(const TrainConfig& config, SampleSet train, SampleSet val, bool val_with_train)
    : config_(config),
      train_(std::move(train)),
      val_(std::move(val)),
      val_with_train_(val_with_train),
      graph_(MakeGraph(train_, config.tuples)),
      sampler_(*graph_, config) {
    torch::manual_seed(config.seed);
    net_ = net::CoralVlad(config.model);
    InitNetVlad();
    optimizer_ = std::make_unique<torch::optim::Adam>(
        net_->parameters(),
        torch::optim::AdamOptions(config.learning_rate).weight_decay(config.weight_decay));
}

void Trainer::InitNetVlad() {
    // Centroids from local features of up to 32 training samples spread over the set.
    if (train_.size() == 0) return;
    std::vector<const PreparedSample*> ptrs;
    const size_t step = std::max<size_t>(1, train_.size() / 32);
    for (size_t i = 0; i < train_.size() && ptrs.size() < 32; i += step)
        ptrs.push_back(&train_.samples[i]);
    net_->eval();
    torch::NoGradGuard no_grad;
    net_->vlad->InitFromFeatures(net_->Features(net::ToTensors(ptrs, config_.model)));
}

torch::Tensor Trainer::Embed(const SampleSet& set, const std::vector<int>& indices, int batch) {
    net_->eval();
    torch::NoGradGuard no_grad;
    std::vector<torch::Tensor> parts;
    for (size_t start = 0; start < indices.size(); start += batch) {
        std::vector<const PreparedSample*> ptrs;
        for (size_t i = start; i < std::min(indices.size(), start + batch); ++i)
            ptrs.push_back(&set.samples[indices[i]]);
        parts.push_back(net_->forward(net::ToTensors(ptrs, config_.model)));
    }
    if (parts.empty()) return torch::zeros({0, config_.model.descriptor_dim});
    return torch::cat(parts, 0);
}

torch::Tensor Trainer::EmbedAll(const SampleSet& set, int batch) {
    std::vector<int> all(set.size());
    for (size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
    return Embed(set, all, batch);
}

void Trainer::RecalibrateBatchNorm(int max_samples) {
    // Eval-mode batch norm uses running statistics; after a few hundred steps those still mix in
    // their initial values, so re-estimate them as exact averages over training samples.
    std::vector<torch::nn::BatchNorm2dImpl*> bns;
    for (auto& m : net_->modules(false))
        if (auto* bn = m->as<torch::nn::BatchNorm2dImpl>()) bns.push_back(bn);
    for (auto* bn : bns) {
        bn->reset_running_stats();
        bn->options.momentum(c10::nullopt);  // cumulative average
    }
    net_->train();
    {
        torch::NoGradGuard no_grad;
        const size_t n = std::min<size_t>(train_.size(), static_cast<size_t>(max_samples));
        const size_t step = std::max<size_t>(1, train_.size() / std::max<size_t>(1, n));
        std::vector<const PreparedSample*> ptrs;
        for (size_t i = 0; i < train_.size() && ptrs.size() < n; i += step) {
            ptrs.push_back(&train_.samples[i]);
            if (ptrs.size() % 32 == 0) {
                net_->forward(net::ToTensors(ptrs, config_.model));
                ptrs.clear();
            }
        }
        if (ptrs.size() > 1) net_->forward(net::ToTensors(ptrs, config_.model));
    }
    for (auto* bn : bns) bn->options.momentum(0.1);
}

RecallResult Trainer::Refresh(int next_epoch) {
    if (next_epoch > 0) RecalibrateBatchNorm(256);
    torch::Tensor train_desc = EmbedAll(train_);
    if (next_epoch >= config_.stage1_epochs && config_.hard_pool > 0)
        sampler_.SetHardNegatives(MineHardNegatives(train_desc, *graph_, config_.hard_pool));
    else
        sampler_.SetHardNegatives({});
    if (val_.size() == 0) return {};
    torch::Tensor val_desc = EmbedAll(val_);
    // Validation runs only: the training datasets reuse the same run names.
    std::vector<std::pair<int, std::string>> query_runs;
    for (const auto& m : val_.meta)
        if (std::find(query_runs.begin(), query_runs.end(), std::make_pair(m.dataset, m.run)) ==
            query_runs.end())
            query_runs.emplace_back(m.dataset, m.run);
    if (!val_with_train_) return CrossRunRecallAt1(val_desc, val_.meta, {}, config_.val_distance_m);
    std::vector<SampleMeta> meta = train_.meta;
    meta.insert(meta.end(), val_.meta.begin(), val_.meta.end());
    return CrossRunRecallAt1(torch::cat({train_desc, val_desc}, 0), meta, query_runs,
                             config_.val_distance_m);
}

torch::Tensor Trainer::Forward(const Batch& batch, std::mt19937_64& rng, bool augment) {
    std::vector<PreparedSample> augmented;
    augmented.reserve(batch.samples.size());
    for (int s : batch.samples)
        augmented.push_back(augment ? Augment(train_.samples[s], config_.augment, rng)
                                    : train_.samples[s]);
    std::vector<const PreparedSample*> ptrs;
    for (const auto& s : augmented) ptrs.push_back(&s);
    return net_->forward(net::ToTensors(ptrs, config_.model));
}

double Trainer::BatchLoss(const Batch& batch, std::mt19937_64& rng, bool augment) {
    net_->train();
    torch::NoGradGuard no_grad;
    torch::Tensor d = Forward(batch, rng, augment);
    return LazyQuadrupletLoss(d, sampler_.FormTuples(batch, d, rng), config_.loss).item<double>();
}

EpochStats Trainer::TrainEpoch(int epoch, ProgressBar* progress) {
    const auto start = std::chrono::steady_clock::now();
    std::mt19937_64 rng(EpochSeed(config_.seed, epoch));
    torch::manual_seed(EpochSeed(config_.seed, epoch));
    const double lr = config_.learning_rate * std::pow(config_.lr_decay, epoch);
    for (auto& group : optimizer_->param_groups())
        static_cast<torch::optim::AdamOptions&>(group.options()).lr(lr);
    net_->train();
    EpochStats stats;
    const std::vector<Batch> batches = sampler_.Epoch(rng);
    double loss_sum = 0.0;
    int counted = 0;
    for (const Batch& batch : batches) {
        torch::Tensor d = Forward(batch, rng, config_.augment.enabled);
        std::vector<Tuple> tuples = sampler_.FormTuples(batch, d.detach(), rng);
        stats.frames += static_cast<int>(batch.samples.size());
        if (!tuples.empty()) {
            torch::Tensor loss = LazyQuadrupletLoss(d, tuples, config_.loss);
            optimizer_->zero_grad();
            loss.backward();
            optimizer_->step();
            loss_sum += loss.item<double>();
            ++counted;
            stats.tuples += static_cast<int>(tuples.size());
        }
        if (progress) {
            char tail[96];
            std::snprintf(tail, sizeof(tail), "loss %.4f, %d tuples, lr %.2g",
                          counted ? loss_sum / counted : 0.0, stats.tuples, lr);
            progress->Advance(1, tail);
        }
    }
    stats.loss = counted ? loss_sum / counted : 0.0;
    stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return stats;
}

}  // namespace coral::train
