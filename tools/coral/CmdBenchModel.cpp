// coral bench-model: parameters, GFLOPs and measured milliseconds per descriptor of a preset or a
// model file, with the machine's SGEMM rate measured in the same run and, with --profile, the
// milliseconds of each stage; --precision bf16 measures the low-precision streams, and
// --agreement-dataset the cosine between fp32 and low-precision descriptors of real frames.
#include <torch/torch.h>
#include <nlohmann/json.hpp>

#include <torch/csrc/autograd/profiler_legacy.h>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <iostream>

#include "common/core/Blas.hpp"
#include "common/core/InputFile.hpp"
#include "common/eval/RunDescriptors.hpp"
#include "common/net/BenchInput.hpp"
#include "common/net/BevGather.hpp"
#include "common/net/CoralVlad.hpp"
#include "common/net/DescriptorModel.hpp"
#include "common/net/ModelFile.hpp"
#include "common/net/NetYaml.hpp"
#include "common/net/Precision.hpp"
#include "common/net/SgemmRate.hpp"
#include "tools/coral/Command.hpp"
#include "tools/coral/FrameInput.hpp"
#include "tools/coral/ModelProfile.hpp"

namespace {

struct Options {
    std::string preset = "lite";
    std::string config;
    std::string variant;
    std::string model;
    std::string trace;
    std::string precision = "fp32";
    std::string memory_format = "auto";   // auto (as DescriptorModel), nchw, nhwc
    std::string convolutions = "onednn";  // onednn (as DescriptorModel) or libtorch
    std::string agreement_dataset;
    std::string input_dataset, input_run;
    int input_frame = -1;
    bool sampled_rows = true;
    bool profile = false;
    bool fold = true;
    bool bev_pyramid = true;
    int batch = 1;
    int threads = 0;
    double seconds = 3.0;
    double idle_ms = 0.0;
    bool json = false;
};

// The cosine between fp32 and --precision descriptors of every frame eval would use (every 2 m of
// each run), both through DescriptorModel::Embed as the server computes them.
int RunAgreement(const Options& o) {
    coral::SetTorchThreads(o.threads);
    coral::ModelLoadOptions full, low;
    low.precision = o.precision;
    auto a = coral::DescriptorModel::Load(o.model, full);
    auto b = a.ok() ? coral::DescriptorModel::Load(o.model, low) : a;
    auto dataset = coral::Dataset::Open(o.agreement_dataset);
    for (const coral::Status& s : {a.status(), b.status(), dataset.status()}) {
        if (!s.ok()) {
            std::cerr << "coral bench-model: " << s.ToString() << "\n";
            return 2;
        }
    }
    coral::DescribeOptions describe;
    describe.batch = o.batch;
    std::vector<double> cosines;
    for (const coral::RunInfo& run : (*dataset)->runs()) {
        auto fa = coral::DescribeRun(**dataset, run, **a, describe, nullptr);
        auto fb = fa.ok() ? coral::DescribeRun(**dataset, run, **b, describe, nullptr) : fa;
        if (!fb.ok()) {
            std::cerr << "coral bench-model: run " << run.name << ": " << fb.status().ToString()
                      << "\n";
            return 2;
        }
        for (size_t i = 0; i < fa->size() && i < fb->size(); ++i) {
            const coral::Descriptor& x = (*fa)[i].descriptor;
            const coral::Descriptor& y = (*fb)[i].descriptor;
            double dot = 0, xx = 0, yy = 0;
            for (size_t k = 0; k < x.size() && k < y.size(); ++k) {
                dot += double(x[k]) * y[k];
                xx += double(x[k]) * x[k];
                yy += double(y[k]) * y[k];
            }
            cosines.push_back(dot / std::sqrt(std::max(xx * yy, 1e-30)));
        }
    }
    if (cosines.empty()) {
        std::cerr << "coral bench-model: no frames in " << o.agreement_dataset << "\n";
        return 2;
    }
    std::sort(cosines.begin(), cosines.end());
    double sum = 0;
    for (double c : cosines) sum += c;
    const double p01 = cosines[cosines.size() / 100];
    nlohmann::json j = {{"model", o.model},
                        {"dataset", o.agreement_dataset},
                        {"precision", o.precision},
                        {"frames", cosines.size()},
                        {"synthetic_check_cosine", (*b)->info().precision_cosine},
                        {"min_cosine", cosines.front()},
                        {"p01_cosine", p01},
                        {"mean_cosine", sum / cosines.size()}};
    if (o.json) {
        std::cout << j.dump(2) << "\n";
    } else {
        std::cout << "fp32 vs " << o.precision << " descriptors of " << cosines.size()
                  << " frames: cosine min " << cosines.front() << ", 1st percentile " << p01
                  << ", mean " << sum / cosines.size() << " (synthetic check "
                  << (*b)->info().precision_cosine << ")\n";
    }
    return 0;
}

int Run(const Options& o) {
    coral::WarnIfNotOpenBlas();
    if (!o.agreement_dataset.empty()) return RunAgreement(o);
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
    if (o.fold) {
        const bool channels_last = o.memory_format != "nchw";  // auto: NHWC, as DescriptorModel
        if (coral::Status s = coral::net::SetPrecision(*net, o.precision, channels_last,
                                                       o.convolutions == "onednn");
            !s.ok()) {
            std::cerr << "coral bench-model: " << s.ToString() << "\n";
            return 2;
        }
    } else if (o.precision != "fp32" || o.memory_format != "auto" || o.convolutions != "onednn") {
        std::cerr << "coral bench-model: --precision, --memory-format and --convolutions need "
                     "folded batch norms (no --no-fold)\n";
        return 2;
    }
    const std::string convolutions =
        o.fold && net->streams.channels_last && o.convolutions == "onednn" ? "onednn" : "libtorch";
    net->bev_pyramid = o.bev_pyramid;
    net->sampled_rows = o.sampled_rows;
    // The timed input: random (the projection samples the whole image) or a dataset frame's.
    coral::net::NetInput input, one;
    if (o.input_dataset.empty()) {
        one = coral::net::RandomInput(config.value(), 1, 1);
        input = coral::net::RandomInput(config.value(), o.batch, 2);
    } else {
        auto frame = coral::tools::FrameInput(config.value(), o.input_dataset, o.input_run,
                                              o.input_frame, o.batch);
        if (!frame.ok()) {
            std::cerr << "coral bench-model: --input-dataset: " << frame.status().ToString()
                      << "\n";
            return 2;
        }
        input = *frame;
        one = {input.image.narrow(0, 0, 1), input.elevation.narrow(0, 0, 1),
               input.grid.narrow(0, 0, 1), input.mask.narrow(0, 0, 1)};
    }
    // The share of the visual stream's output rows the projection reads (1: every row), which
    // sampled_rows computes alone.
    double rows_read = 1.0;
    if (net->visual && net->structural) {
        // The FPN's output: stage 1's size, the stem's (7x7, stride 2, padding 3).
        const int64_t height = (config->image_height + 1) / 2,
                      width = (config->image_width + 1) / 2;
        double read = 0;
        for (const auto& band : coral::net::TappedRows(input.grid, input.mask, height, width))
            read += static_cast<double>(band.end - band.begin) / height;
        rows_read = read / o.batch;
    }
    const double agreement = coral::net::PrecisionAgreement(*net);
    const coral::net::SgemmRate sgemm = coral::net::MeasureSgemm(at::get_num_threads());
    const int64_t params = coral::net::CountParameters(*net);
    c10::InferenceMode guard;
    double flops = 0;
    double first_ms = 0;  // the first pass at batch 1: oneDNN makes its primitives in it
    {
        coral::net::FlopScope scope;
        const auto start = std::chrono::steady_clock::now();
        net->forward(one);
        first_ms =
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
                .count();
        flops = scope.flops();
    }
    const coral::tools::Repeated timed =
        coral::tools::RepeatFor([&] { net->forward(input); }, o.seconds, /*warmups=*/2, o.idle_ms);
    const int iters = timed.runs;
    const double ms = timed.ms / o.batch;
    const double median_ms = timed.median_ms / o.batch, p10_ms = timed.p10_ms / o.batch;
    if (!o.trace.empty()) {  // libtorch's per-op profile of 20 passes (chrome://tracing)
        torch::autograd::profiler::RecordProfile profile(o.trace);
        for (int i = 0; i < 20; ++i) net->forward(input);
    }
    std::vector<coral::tools::StageTime> stages;
    if (o.profile)
        stages = coral::tools::ProfileStages(
            *net, input, o.idle_ms > 0 ? o.seconds : std::min(o.seconds, 1.0), o.idle_ms);
    nlohmann::json j = {{"preset", config->preset},
                        {"variant", coral::ToString(config->variant)},
                        {"batch", o.batch},
                        {"folded", o.fold},
                        {"bev_pyramid", o.bev_pyramid},
                        {"input", o.input_dataset.empty() ? "random" : o.input_dataset},
                        {"sampled_rows", o.sampled_rows},
                        {"visual_rows_read", rows_read},
                        {"precision", o.precision},
                        {"channels_last", net->streams.channels_last},
                        {"convolutions", convolutions},
                        {"synthetic_check_cosine", agreement},
                        {"threads", at::get_num_threads()},
                        {"parameters", params},
                        {"gflops_per_descriptor", flops / 1e9},
                        {"ms_per_descriptor", ms},
                        {"median_ms_per_descriptor", median_ms},
                        {"p10_ms_per_descriptor", p10_ms},
                        {"first_pass_ms", first_ms},
                        {"gflops_per_s", flops / 1e9 / (ms / 1000.0)},
                        {"iterations", iters},
                        {"idle_ms", o.idle_ms},
                        {"share_of_sgemm", flops / 1e9 / (ms / 1000.0) / sgemm.gflops},
                        {"sgemm", coral::net::SgemmJson(sgemm)}};
    if (!o.model.empty()) j["model"] = o.model;
    for (const auto& s : stages) j["stages_ms_per_batch"][s.stage] = s.ms;
    if (o.json) {
        std::cout << j.dump(2) << "\n";
    } else {
        std::cout << "preset " << config->preset << " (" << coral::ToString(config->variant)
                  << "), batch " << o.batch << ", " << at::get_num_threads()
                  << " libtorch threads, " << coral::BlasThreads() << " OpenBLAS, " << o.precision
                  << (net->streams.channels_last ? " NHWC" : " NCHW")
                  << " streams, convolutions on " << convolutions << " (cosine to fp32 "
                  << agreement << ")\n"
                  << "input:               "
                  << (o.input_dataset.empty() ? "random" : "a frame of " + o.input_dataset)
                  << ", the projection reads " << 100.0 * rows_read
                  << "% of the visual map's rows, "
                  << (o.sampled_rows ? "computed alone"
                                     : "the whole map computed (--no-sampled-rows)")
                  << "\n"
                  << "parameters:          " << params << "\n"
                  << "GFLOPs / descriptor: " << flops / 1e9 << "\n"
                  << "ms / descriptor:     " << ms << " (mean; median pass " << median_ms
                  << ", fastest tenth " << p10_ms << ")\n"
                  << "first pass (batch 1): " << first_ms << " ms\n"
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
            "Measure a network preset: parameters, GFLOPs and ms per descriptor (CPU)");
        sub->add_option("--preset", opts->preset, "Model preset: paper or lite")
            ->check(CLI::IsMember({"paper", "lite"}))
            ->capture_default_str();
        sub->add_option("--config", opts->config,
                        "Training/model YAML whose `model:` map to measure (instead of --preset)")
            ->check(CLI::ExistingFile);
        auto* model =
            sub->add_option("--model", opts->model,
                            "Model file to measure (its network and weights; instead of --preset)");
        model->check(CLI::ExistingFile);
        sub->add_flag("--profile", opts->profile,
                      "Also time each stage (visual, projection, structural, NetVLAD, MLP)");
        sub->add_option("--trace", opts->trace,
                        "Write libtorch's per-op profile of 20 forward passes to this JSON file "
                        "(chrome://tracing format)");
        sub->add_flag("--fold,!--no-fold", opts->fold,
                      "Fold batch norms into the convolutions, as the server does (default on)");
        sub->add_flag("--bev-pyramid,!--no-bev-pyramid", opts->bev_pyramid,
                      "The fused groups' camera features made in one pass (BevPyramid), as the "
                      "server does (default on; off: as tensor operations)");
        sub->add_option("--variant", opts->variant,
                        "Override the fusion variant (con-four, sum-four, con-first, sum-first, "
                        "ele-only, vis-only)");
        sub->add_option("--batch", opts->batch, "Descriptors per forward pass")
            ->check(CLI::Range(1, 256))
            ->capture_default_str();
        sub->add_option("--threads", opts->threads,
                        "libtorch intra-op threads (0 = libtorch default)")
            ->check(CLI::Range(0, 256));
        sub->add_option("--precision", opts->precision,
                        "Arithmetic of the network: fp32; bf16 (the streams and the MLP's "
                        "weights, needs AVX512-BF16); int8 (as bf16, the convolutions in int8, "
                        "needs AVX512-VNNI too), as model_precision")
            ->check(CLI::IsMember({"fp32", "bf16", "int8"}))
            ->capture_default_str();
        sub->add_option("--memory-format", opts->memory_format,
                        "Layout of the streams' weights and activations: auto (as the server: "
                        "NHWC), nchw or nhwc")
            ->check(CLI::IsMember({"auto", "nchw", "nhwc"}))
            ->capture_default_str();
        sub->add_option("--convolutions", opts->convolutions,
                        "What runs the folded convolutions of NHWC streams: onednn (as the "
                        "server: oneDNN primitives made once per shape) or libtorch (its "
                        "convolution, for comparison)")
            ->check(CLI::IsMember({"onednn", "libtorch"}))
            ->capture_default_str();
        sub->add_option("--agreement-dataset", opts->agreement_dataset,
                        "With --model: embed the frames of this dataset (every 2 m of each run) "
                        "at fp32 and at --precision and print the min / mean cosine between them "
                        "(instead of timing)")
            ->check(CLI::ExistingDirectory)
            ->needs(model);
        auto* input = sub->add_option(
            "--input-dataset", opts->input_dataset,
            "Time the network on a frame of this dataset (its observation built as the server "
            "builds it, repeated --batch times) instead of random inputs, whose projection "
            "samples the whole image");
        input->check(CLI::ExistingDirectory);
        sub->add_option("--input-run", opts->input_run,
                        "With --input-dataset: the run (default: the first)")
            ->needs(input);
        sub->add_option("--input-frame", opts->input_frame,
                        "With --input-dataset: the frame (default: the run's middle one)")
            ->check(CLI::Range(0, 100000000))
            ->needs(input);
        sub->add_flag("--sampled-rows,!--no-sampled-rows", opts->sampled_rows,
                      "The visual stream's last convolution only at the rows the projection "
                      "reads, as the server does (default on; off: the whole map)");
        sub->add_option("--seconds", opts->seconds, "Minimum measuring time [s]")
            ->check(CLI::Range(0.0, 600.0))
            ->capture_default_str();
        sub->add_option("--idle-ms", opts->idle_ms,
                        "Sleep this long before each timed pass (not counted; --seconds then "
                        "counts the sleeps): a pass after an idle core, as the server's worker "
                        "makes one between a robot's queries")
            ->check(CLI::Range(0.0, 10000.0))
            ->capture_default_str();
        sub->add_flag("--json", opts->json, "Print JSON instead of text");
        sub->callback([opts, &exit_code] { exit_code = Run(*opts); });
    }};

}  // namespace
