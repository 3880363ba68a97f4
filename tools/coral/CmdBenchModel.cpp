// coral bench-model: parameters, GFLOPs and measured milliseconds per descriptor of a preset or a
// model file, with the machine's SGEMM rate measured in the same run and, with --profile, the
// milliseconds of each stage.
#include <torch/torch.h>
#include <nlohmann/json.hpp>

#include <torch/csrc/autograd/profiler_legacy.h>
#include <fstream>
#include <iostream>

#include "common/core/Blas.hpp"
#include "common/core/InputFile.hpp"
#include "common/net/BenchInput.hpp"
#include "common/net/CoralVlad.hpp"
#include "common/net/DescriptorModel.hpp"
#include "common/net/ModelFile.hpp"
#include "common/net/NetYaml.hpp"
#include "common/net/SgemmRate.hpp"
#include "tools/coral/Command.hpp"
#include "tools/coral/ModelProfile.hpp"

namespace {

struct Options {
    std::string preset = "lite";
    std::string config;
    std::string variant;
    std::string model;
    std::string trace;
    bool profile = false;
    bool fold = true;
    int batch = 1;
    int threads = 0;
    double seconds = 3.0;
    bool json = false;
};

int Run(const Options& o) {
    coral::WarnIfNotOpenBlas();
    coral::Result<coral::NetConfig> config = coral::NetPreset(o.preset);
    if (!o.config.empty()) {
        auto text = coral::ReadFileToString(o.config, coral::net::kMaxModelBytes);
        if (!text.ok()) {
            std::cerr << "coral bench-model: " << text.status().ToString() << "\n";
            return 2;
        }
        config = coral::NetConfigFromYamlText(text.value());
    }
    if (config.ok() && !o.variant.empty()) {
        auto v = coral::ParseFusionVariant(o.variant);
        if (!v.ok())
            config = v.status();
        else
            config->variant = v.value();
    }
    if (!config.ok()) {
        std::cerr << "coral bench-model: " << config.status().ToString() << "\n";
        return 2;
    }
    coral::SetTorchThreads(o.threads);  // as the server's model_threads (OpenBLAS at 1)
    torch::manual_seed(1);
    coral::net::CoralVlad net(config.value());
    if (!o.model.empty()) {
        auto loaded = coral::net::LoadModelFile(o.model);
        if (!loaded.ok()) {
            std::cerr << "coral bench-model: " << loaded.status().ToString() << "\n";
            return 2;
        }
        net = loaded->net;
        config = net->config;
    }
    net->eval();
    if (o.fold) coral::net::FoldBatchNorms(*net);
    const coral::net::SgemmRate sgemm = coral::net::MeasureSgemm(at::get_num_threads());
    const int64_t params = coral::net::CountParameters(*net);
    c10::InferenceMode guard;
    double flops = 0;
    {
        coral::net::FlopScope scope;
        net->forward(coral::net::RandomInput(config.value(), 1, 1));
        flops = scope.flops();
    }
    const coral::net::NetInput input = coral::net::RandomInput(config.value(), o.batch, 2);
    const coral::tools::Repeated timed =
        coral::tools::RepeatFor([&] { net->forward(input); }, o.seconds, /*warmups=*/2);
    const int iters = timed.runs;
    const double ms = timed.ms / o.batch;
    if (!o.trace.empty()) {  // libtorch's per-op profile of 20 passes (chrome://tracing)
        torch::autograd::profiler::RecordProfile profile(o.trace);
        for (int i = 0; i < 20; ++i) net->forward(input);
    }
    std::vector<coral::tools::StageTime> stages;
    if (o.profile) stages = coral::tools::ProfileStages(*net, input, std::min(o.seconds, 1.0));
    nlohmann::json j = {{"preset", config->preset},
                        {"variant", coral::ToString(config->variant)},
                        {"batch", o.batch},
                        {"folded", o.fold},
                        {"threads", at::get_num_threads()},
                        {"parameters", params},
                        {"gflops_per_descriptor", flops / 1e9},
                        {"ms_per_descriptor", ms},
                        {"gflops_per_s", flops / 1e9 / (ms / 1000.0)},
                        {"iterations", iters},
                        {"share_of_sgemm", flops / 1e9 / (ms / 1000.0) / sgemm.gflops},
                        {"sgemm", coral::net::SgemmJson(sgemm)}};
    if (!o.model.empty()) j["model"] = o.model;
    for (const auto& s : stages) j["stages_ms_per_batch"][s.stage] = s.ms;
    if (o.json) {
        std::cout << j.dump(2) << "\n";
    } else {
        std::cout << "preset " << config->preset << " (" << coral::ToString(config->variant)
                  << "), batch " << o.batch << ", " << at::get_num_threads()
                  << " libtorch threads, " << coral::BlasThreads() << " OpenBLAS\n"
                  << "parameters:          " << params << "\n"
                  << "GFLOPs / descriptor: " << flops / 1e9 << "\n"
                  << "ms / descriptor:     " << ms << "\n"
                  << "GFLOP/s:             " << flops / 1e9 / (ms / 1000.0) << " ("
                  << flops / 1e9 / (ms / 1000.0) / sgemm.gflops << " of SGEMM)\n"
                  << coral::net::SgemmLine(sgemm) << "\n";
        for (const auto& s : stages)
            std::cout << "  " << s.stage << ": " << s.ms << " ms per batch of " << o.batch << "\n";
    }
    return 0;
}

coral::tools::Registration reg{
    "bench-model", [](CLI::App& app, int& exit_code) {
        auto opts = std::make_shared<Options>();
        auto* sub = app.add_subcommand(
            "bench-model",
            "Measure a network preset: parameters, GFLOPs and ms per descriptor (fp32, CPU)");
        sub->add_option("--preset", opts->preset, "Model preset: paper or lite")
            ->check(CLI::IsMember({"paper", "lite"}))
            ->capture_default_str();
        sub->add_option("--config", opts->config,
                        "Training/model YAML whose `model:` map to measure (instead of --preset)")
            ->check(CLI::ExistingFile);
        sub->add_option("--model", opts->model,
                        "Model file to measure (its network and weights; instead of --preset)")
            ->check(CLI::ExistingFile);
        sub->add_flag("--profile", opts->profile,
                      "Also time each stage (visual, projection, structural, NetVLAD, MLP)");
        sub->add_option("--trace", opts->trace,
                        "Write libtorch's per-op profile of 20 forward passes to this JSON file "
                        "(chrome://tracing format)");
        sub->add_flag("--fold,!--no-fold", opts->fold,
                      "Fold batch norms into the convolutions, as the server does (default on)");
        sub->add_option("--variant", opts->variant,
                        "Override the fusion variant (con-four, sum-four, con-first, sum-first, "
                        "ele-only, vis-only)");
        sub->add_option("--batch", opts->batch, "Descriptors per forward pass")
            ->check(CLI::Range(1, 256))
            ->capture_default_str();
        sub->add_option("--threads", opts->threads,
                        "libtorch intra-op threads (0 = libtorch default)")
            ->check(CLI::Range(0, 256));
        sub->add_option("--seconds", opts->seconds, "Minimum measuring time [s]")
            ->check(CLI::Range(0.0, 600.0))
            ->capture_default_str();
        sub->add_flag("--json", opts->json, "Print JSON instead of text");
        sub->callback([opts, &exit_code] { exit_code = Run(*opts); });
    }};

}  // namespace
