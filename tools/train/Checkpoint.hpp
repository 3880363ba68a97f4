#pragma once
// Per-epoch checkpoint for --resume: "CORALCK1" | u64 n + model file bytes (ModelFile.hpp) |
// u64 n + optimiser archive | u64 n + trainer state | u64 FNV-1a checksum of all before it.
#include <string>
#include <vector>

#include "common/core/Status.hpp"
#include "tools/train/Trainer.hpp"

namespace coral::train {

struct EpochRecord {
    int epoch = 0;  // 1-based
    double loss = 0.0;
    double seconds = 0.0;
    double val_recall_at_1 = -1.0;  // < 0: no validation
    int tuples = 0;
    bool hard_negatives = false;
};

struct TrainState {
    int epochs_done = 0;
    double initial_recall_at_1 = -1.0;
    double best_recall_at_1 = -1.0;
    int best_epoch = 0;
    double train_seconds = 0.0;
    std::vector<EpochRecord> history;
};

Status SaveCheckpoint(const std::string& path, Trainer& trainer, const TrainState& state);
// The checkpoint's model config must equal the trainer's.
Status LoadCheckpoint(const std::string& path, Trainer& trainer, TrainState& state);
// `coral train --init MODEL`: starts from the weights of a model file (same model config, e.g.
// the same-direction model fine-tuned for any heading; or another fusion variant, of which the
// tensors with the same name and shape are taken, e.g. the visual stream of the fused model for
// the vis-only baseline); optimiser and schedule start afresh.
struct InitialWeights {
    size_t copied = 0;  // weight and buffer tensors taken from the file
    size_t total = 0;   // of the trainer's network
};
Result<InitialWeights> LoadInitialWeights(const std::string& model_path, Trainer& trainer);

}  // namespace coral::train
