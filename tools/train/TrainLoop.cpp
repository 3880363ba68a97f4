#include "tools/train/TrainLoop.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>

#include "common/core/ProgressBar.hpp"
#include "common/net/ModelFile.hpp"
#include "tools/train/Trainer.hpp"

namespace coral::train {
namespace {

double Seconds(std::chrono::steady_clock::time_point since) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

std::string Notes(const TrainConfig& c, const TrainOptions& o, const TrainState& st, int epoch) {
    char buf[256];
    std::string notes = "trained_by: \"" + o.command_line + "\"\ndatasets: [";
    for (size_t i = 0; i < o.datasets.size(); ++i)
        notes += (i ? ", \"" : "\"") + o.datasets[i] + "\"";
    notes += "]\n";
    if (!o.val_dataset.empty()) notes += "val_dataset: \"" + o.val_dataset + "\"\n";
    std::snprintf(buf, sizeof(buf),
                  "seed: %llu\nepoch: %d\nepochs: %d\ntrain_seconds: %.0f\nval_recall_at_1: %.4f\n",
                  static_cast<unsigned long long>(c.seed), epoch, c.epochs, st.train_seconds,
                  st.history.empty() ? st.initial_recall_at_1 : st.history.back().val_recall_at_1);
    notes += buf;
    if (!c.elevation_yaml.empty()) notes += "elevation: " + c.elevation_yaml + "\n";
    return notes;
}

}  // namespace

Result<TrainSummary> RunTraining(const TrainConfig& config, const TrainOptions& o) {
    if (o.datasets.empty()) return Status::BadInput("no training dataset given");
    if (o.out.empty()) return Status::BadInput("no output model path given");
    if (o.resume && !o.init_from.empty())
        return Status::BadInput(
            "--init and --resume exclude each other (--resume continues "
            "MODEL.ckpt with its own weights)");
    at::set_num_threads(config.threads);
    const auto cache_start = std::chrono::steady_clock::now();
    // Validation runs: a separate dataset, or held-out runs of the first training dataset.
    std::vector<std::string> val_runs = config.val_runs;
    if (o.val_dataset.empty() && val_runs.empty()) {
        Result<std::vector<std::string>> runs = DatasetRuns(o.datasets[0]);
        if (!runs.ok()) return runs.status();
        if (runs->size() >= 3) val_runs.push_back(runs->back());
    }
    SampleSet train, val;
    for (size_t d = 0; d < o.datasets.size(); ++d) {
        Result<std::vector<std::string>> runs = DatasetRuns(o.datasets[d]);
        if (!runs.ok()) return runs.status();
        SampleSource src{o.datasets[d], static_cast<int>(d), {}};
        for (const auto& r : runs.value())
            if (d != 0 || std::find(val_runs.begin(), val_runs.end(), r) == val_runs.end())
                src.runs.push_back(r);
        if (d == 0)
            for (const auto& v : val_runs)
                if (std::find(runs->begin(), runs->end(), v) == runs->end())
                    return Status::BadInput("validation run '" + v + "' is not in " +
                                            o.datasets[0]);
        if (src.runs.empty())
            return Status::BadInput(o.datasets[d] + ": no training runs left after holding out " +
                                    "the validation runs");
        Result<SampleSet> s =
            LoadOrBuildSamples(src, config, d == 0 ? o.cache_dir : "", o.progress);
        if (!s.ok()) return s.status();
        train.Append(std::move(s).value());
    }
    if (!o.val_dataset.empty()) {
        Result<SampleSet> s = LoadOrBuildSamples({o.val_dataset, 1000, {}}, config, "", o.progress);
        if (!s.ok()) return s.status();
        val = std::move(s).value();
    } else if (!val_runs.empty()) {
        Result<SampleSet> s =
            LoadOrBuildSamples({o.datasets[0], 0, val_runs}, config, o.cache_dir, o.progress);
        if (!s.ok()) return s.status();
        val = std::move(s).value();
    }
    TrainSummary summary;
    summary.cache_seconds = Seconds(cache_start);
    summary.train_samples = static_cast<int>(train.size());
    summary.val_samples = static_cast<int>(val.size());
    Trainer trainer(config, std::move(train), std::move(val), o.val_dataset.empty());
    summary.anchors = static_cast<int>(trainer.graph().Anchors().size());
    if (summary.anchors == 0)
        return Status::BadInput(
            "no training anchors: no frame has a positive in another run within " +
            std::to_string(config.tuples.positive_distance_m) + " m (need >= 2 runs of one route)");
    std::fprintf(
        stderr,
        "coral train: %d training samples (%d anchors), %d validation samples, %.1f s to load\n",
        summary.train_samples, summary.anchors, summary.val_samples, summary.cache_seconds);
    TrainState& st = summary.state;
    const std::string ckpt = o.out + ".ckpt";
    if (o.resume) {
        if (!std::filesystem::exists(ckpt))
            return Status::NotFound("--resume: no checkpoint " + ckpt);
        if (Status s = LoadCheckpoint(ckpt, trainer, st); !s.ok()) return s;
        std::fprintf(stderr, "coral train: resumed from %s after epoch %d\n", ckpt.c_str(),
                     st.epochs_done);
    }
    if (!o.init_from.empty()) {
        Result<InitialWeights> init = LoadInitialWeights(o.init_from, trainer);
        if (!init.ok()) return init.status();
        std::fprintf(stderr, "coral train: starting from the weights of %s (%zu of %zu tensors)\n",
                     o.init_from.c_str(), init->copied, init->total);
    }
    RecallResult recall = trainer.Refresh(st.epochs_done);
    const bool has_val = recall.pairs > 0;
    if (!o.resume) {
        st.initial_recall_at_1 = has_val ? recall.recall_at_1 : -1.0;
        std::fprintf(stderr,
                     "coral train: %s validation recall@1 %.4f (same direction %.4f, "
                     "reverse %.4f; spread %.4f; %d run pairs, %d queries)\n",
                     o.init_from.empty() ? "untrained" : "initial (--init)", recall.recall_at_1,
                     recall.same_recall_at_1, recall.reverse_recall_at_1, recall.spread,
                     recall.pairs, recall.queries);
    }
    for (int epoch = st.epochs_done; epoch < config.epochs; ++epoch) {
        const bool hard = trainer.sampler().hard_mining();
        char label[64];
        std::snprintf(label, sizeof(label), "epoch %d/%d%s", epoch + 1, config.epochs,
                      hard ? " (hard)" : "");
        ProgressBar progress(label, config.batches_per_epoch, "batches");
        const auto start = std::chrono::steady_clock::now();
        EpochStats stats = trainer.TrainEpoch(epoch, o.progress ? &progress : nullptr);
        recall = trainer.Refresh(epoch + 1);
        EpochRecord rec;
        rec.epoch = epoch + 1;
        rec.loss = stats.loss;
        rec.tuples = stats.tuples;
        rec.seconds = Seconds(start);
        rec.val_recall_at_1 = has_val ? recall.recall_at_1 : -1.0;
        rec.hard_negatives = hard;
        st.history.push_back(rec);
        st.epochs_done = epoch + 1;
        st.train_seconds += rec.seconds;
        if (o.progress) {
            char tail[128];
            std::snprintf(tail, sizeof(tail), "loss %.4f, val recall@1 %.4f, %.1f s", rec.loss,
                          rec.val_recall_at_1, rec.seconds);
            progress.Finish(tail);
        }
        std::fprintf(stderr,
                     "epoch %d: loss %.4f, %d tuples, %.1f s (%.1f s training), val recall@1 %.4f "
                     "(same direction %.4f, reverse %.4f), spread %.4f\n",
                     rec.epoch, rec.loss, rec.tuples, rec.seconds, stats.seconds,
                     rec.val_recall_at_1, recall.same_recall_at_1, recall.reverse_recall_at_1,
                     recall.spread);
        const double selected = config.select_on == "same" && recall.same_recall_at_1 >= 0
                                    ? recall.same_recall_at_1
                                    : rec.val_recall_at_1;
        if (!has_val || selected >= st.best_recall_at_1) {
            st.best_recall_at_1 = selected;
            st.best_epoch = rec.epoch;
            ModelInfo info = net::MakeModelInfo(config.model);
            info.notes = Notes(config, o, st, rec.epoch);
            if (Status s = net::SaveModelFile(o.out, trainer.net(), info); !s.ok()) return s;
        }
        if (Status s = SaveCheckpoint(ckpt, trainer, st); !s.ok()) return s;
    }
    return summary;
}

}  // namespace coral::train
