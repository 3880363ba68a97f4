#pragma once
// One training session of CORAL-VLAD: the network, its Adam optimiser, the training and
// validation samples, and the two-stage schedule (paper Sec. III-C).
#include <torch/torch.h>

#include <memory>
#include <random>

#include "common/net/CoralVlad.hpp"
#include "tools/train/Batches.hpp"
#include "tools/train/PlaceGraph.hpp"
#include "tools/train/Recall.hpp"
#include "tools/train/Samples.hpp"

namespace coral {
class ProgressBar;
}

namespace coral::train {

struct EpochStats {
    double loss = 0.0;  // mean lazy quadruplet loss over the epoch's batches
    int tuples = 0;
    int frames = 0;  // frames embedded with gradients
    double seconds = 0.0;
};

class Trainer {
  public:
    // `val` holds held-out samples; when `val_with_train` the validation databases may also be
    // training runs of the same dataset (held-out runs of the training dataset).
    Trainer(const TrainConfig& config, SampleSet train, SampleSet val, bool val_with_train);

    net::CoralVlad& net() { return net_; }
    torch::optim::Adam& optimizer() { return *optimizer_; }
    const SampleSet& train_samples() const { return train_; }
    const PlaceGraph& graph() const { return *graph_; }

    // Descriptors of samples (eval mode, no gradients), [n, D].
    torch::Tensor Embed(const SampleSet& set, const std::vector<int>& indices, int batch = 64);
    torch::Tensor EmbedAll(const SampleSet& set, int batch = 64);
    // Refreshes descriptors of the training set with the current model: validation recall and,
    // from stage 2 on, the hard negatives of the next epoch.
    RecallResult Refresh(int next_epoch);
    // One epoch of training (learning rate lr * lr_decay^epoch, seeds from (seed, epoch)).
    EpochStats TrainEpoch(int epoch, ProgressBar* progress);
    // Loss of one fixed batch without updating (tests, diagnostics).
    double BatchLoss(const Batch& batch, std::mt19937_64& rng, bool augment);
    BatchSampler& sampler() { return sampler_; }

  private:
    torch::Tensor Forward(const Batch& batch, std::mt19937_64& rng, bool augment);
    void InitNetVlad();
    void RecalibrateBatchNorm(int max_samples);
    TrainConfig config_;
    SampleSet train_, val_;
    bool val_with_train_;
    std::unique_ptr<PlaceGraph> graph_;
    BatchSampler sampler_;
    net::CoralVlad net_{nullptr};
    std::unique_ptr<torch::optim::Adam> optimizer_;
};

uint64_t EpochSeed(uint64_t seed, int epoch);

}  // namespace coral::train
