// coral train: trains CORAL-VLAD on simulated or KITTI-layout datasets (tools/train).
#include <nlohmann/json.hpp>

#include <fstream>
#include <iostream>

#include "common/core/Blas.hpp"
#include "tools/coral/Command.hpp"
#include "tools/train/TrainLoop.hpp"
#include "tools/train/TrainYaml.hpp"

namespace {

struct Options {
    std::vector<std::string> datasets;
    std::string val_dataset;
    std::string config;
    std::string out;
    std::string cache_dir;
    std::string json;
    std::string init_from;
    bool resume = false;
    bool quiet = false;
    int epochs = 0;
    long long seed = -1;
    int threads = 0;
};

int Run(const Options& o, const std::string& command_line) {
    coral::WarnIfNotOpenBlas();
    coral::Result<coral::train::TrainConfig> config = coral::train::LoadTrainConfig(o.config);
    if (!config.ok()) {
        std::cerr << "coral train: " << config.status().ToString() << "\n";
        return 2;
    }
    coral::train::TrainConfig c = config.value();
    if (o.epochs > 0) c.epochs = o.epochs;
    if (o.seed >= 0) c.seed = static_cast<uint64_t>(o.seed);
    if (o.threads > 0) c.threads = o.threads;
    if (coral::Status s = coral::train::Validate(c); !s.ok()) {
        std::cerr << "coral train: " << s.ToString() << "\n";
        return 2;
    }
    coral::train::TrainOptions opts;
    opts.datasets = o.datasets;
    opts.val_dataset = o.val_dataset;
    opts.out = o.out;
    opts.cache_dir = o.cache_dir;
    opts.resume = o.resume;
    opts.init_from = o.init_from;
    opts.progress = !o.quiet;
    opts.command_line = command_line;
    coral::Result<coral::train::TrainSummary> r = coral::train::RunTraining(c, opts);
    if (!r.ok()) {
        std::cerr << "coral train: " << r.status().ToString() << "\n";
        return 1;
    }
    const coral::train::TrainState& st = r->state;
    nlohmann::json j = {{"model", o.out},
                        {"train_samples", r->train_samples},
                        {"val_samples", r->val_samples},
                        {"anchors", r->anchors},
                        {"load_seconds", r->cache_seconds},
                        {"train_seconds", st.train_seconds},
                        {"initial_val_recall_at_1", st.initial_recall_at_1},
                        {"best_val_recall_at_1", st.best_recall_at_1},
                        {"best_epoch", st.best_epoch}};
    for (const auto& e : st.history)
        j["epochs"].push_back({{"epoch", e.epoch},
                               {"loss", e.loss},
                               {"seconds", e.seconds},
                               {"tuples", e.tuples},
                               {"hard_negatives", e.hard_negatives},
                               {"val_recall_at_1", e.val_recall_at_1}});
    if (!o.json.empty()) {
        std::ofstream out(o.json);
        out << j.dump(2) << "\n";
        if (!out) {
            std::cerr << "coral train: cannot write " << o.json << "\n";
            return 1;
        }
    }
    std::cout << "model " << o.out << ": validation recall@1 " << st.initial_recall_at_1
              << (o.init_from.empty() ? " untrained -> " : " initial -> ") << st.best_recall_at_1
              << " (epoch " << st.best_epoch << "), " << st.train_seconds << " s training\n";
    return 0;
}

coral::tools::Registration reg{
    "train", [](CLI::App& app, int& exit_code) {
        auto o = std::make_shared<Options>();
        auto* sub = app.add_subcommand(
            "train",
            "Train CORAL-VLAD with the lazy quadruplet loss on datasets with ground-truth poses.\n"
            "Tuples come from poses (positives < 10 m and 30 deg in other runs, negatives > 50 m); "
            "each\n"
            "batch is embedded once and its tuples formed inside it; epochs 1..stage1_epochs use "
            "random\n"
            "negatives, later ones hard negatives mined with the latest model. Writes MODEL (best\n"
            "validation recall@1) and MODEL.ckpt (last epoch, for --resume) after every epoch.");
        sub->add_option(
               "--dataset", o->datasets,
               "Training dataset directory (repeat for several; different seeds = different towns)")
            ->required()
            ->check(CLI::ExistingDirectory);
        sub->add_option("--config", o->config,
                        "Training YAML (configs/train/lite.yaml or paper.yaml)")
            ->required()
            ->check(CLI::ExistingFile);
        sub->add_option("--out", o->out, "Output model file")->required();
        sub->add_option(
               "--val-dataset", o->val_dataset,
               "Validate on all runs of this dataset (default: hold out training.val_runs, or the "
               "last run of the first dataset)")
            ->check(CLI::ExistingDirectory);
        sub->add_flag("--resume", o->resume, "Continue from MODEL.ckpt (same config required)");
        sub->add_option("--init", o->init_from,
                        "Start from the weights of this model file (same model config and "
                        "elevation window; optimiser and schedule start afresh)")
            ->check(CLI::ExistingFile)
            ->excludes("--resume");
        sub->add_option("--epochs", o->epochs, "Override training.epochs")
            ->check(CLI::Range(1, 100000));
        sub->add_option("--seed", o->seed, "Override training.seed")->check(CLI::NonNegativeNumber);
        sub->add_option("--threads", o->threads, "Override training.threads")
            ->check(CLI::Range(1, 256));
        sub->add_option(
            "--cache", o->cache_dir,
            "Sample cache directory for the first dataset (default DATASET/.coral_cache)");
        sub->add_option("--json", o->json,
                        "Write a JSON summary (per-epoch loss, time, recall) to this file");
        sub->add_flag("--quiet", o->quiet, "No progress bars");
        sub->callback([o, sub, &exit_code] {
            std::string line = "coral train";
            for (const auto& d : o->datasets) line += " --dataset " + d;
            line += " --config " + o->config + " --out " + o->out;
            if (!o->val_dataset.empty()) line += " --val-dataset " + o->val_dataset;
            if (o->epochs > 0) line += " --epochs " + std::to_string(o->epochs);
            if (o->seed >= 0) line += " --seed " + std::to_string(o->seed);
            (void)sub;
            exit_code = Run(*o, line);
        });
    }};

}  // namespace
