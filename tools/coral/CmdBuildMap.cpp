// coral build-map: a reference map (places with descriptors and poses) from dataset runs,
// computed with the server's observation and model code, plus its FLANN index when large.
#include <chrono>
#include <ctime>
#include <filesystem>
#include <iostream>

#include "common/core/ProgressBar.hpp"
#include "common/map/PlaceIndex.hpp"
#include "common/map/PlaceMap.hpp"
#include "tools/coral/Command.hpp"
#include "tools/coral/DatasetInputs.hpp"

namespace coral {
namespace {

struct BuildMapOptions {
    tools::DatasetArgs inputs;
    std::string out;
    std::string index = "auto";
};

int Fail(const Status& s, int rc) {
    std::cerr << "error: " << s.ToString() << "\n";
    return rc;
}

int RunBuildMap(const BuildMapOptions& o) {
    const auto start = std::chrono::steady_clock::now();
    auto in = tools::OpenDatasetInputs(o.inputs);
    if (!in.ok()) return Fail(in.status(), 2);
    const ModelInfo& info = in->model->info();
    PlaceMap map;
    map.descriptor_dim = info.descriptor_dim;
    map.model_fingerprint = info.fingerprint;
    map.created_unix_s = static_cast<int64_t>(std::time(nullptr));
    DescribeTiming total;
    for (const RunInfo& run : in->runs) {
        ProgressBar bar("build-map " + run.name + " (" + run.condition + ")", run.num_frames,
                        "frames");
        DescribeTiming t;
        auto frames = DescribeRun(
            *in->dataset, run, *in->model, in->describe, [&bar](int done) { bar.Set(done); }, &t);
        if (!frames.ok()) {
            bar.Finish("failed");
            return Fail(frames.status(), 1);
        }
        bar.Finish(std::to_string(frames->size()) + " places");
        if (Status s = AppendPlaces(map, run, std::move(frames).value()); !s.ok())
            return Fail(s, 1);
        total.observation_ms += t.observation_ms;
        total.embed_ms += t.embed_ms;
        total.descriptors += t.descriptors;
    }
    if (Status s = SavePlaceMap(map, o.out); !s.ok()) return Fail(s, 1);
    IndexConfig ic;
    ic.kind = o.index;
    auto index = LoadOrBuildIndex(map, o.out, ic, /*save_if_built=*/true);
    if (!index.ok()) return Fail(index.status(), 1);
    const double secs =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::error_code ec;
    std::cout << "wrote " << o.out << ": " << map.places.size() << " places from "
              << in->runs.size() << " run(s), " << map.descriptor_dim << "-D, model "
              << map.model_fingerprint << ", " << std::filesystem::file_size(o.out, ec) / 1024
              << " KiB\n"
              << "index: " << index->kind()
              << (index->kind() == "linear" ? " (exact search, nothing saved)"
                                            : ", saved to " + IndexPathFor(o.out))
              << "\n";
    if (total.descriptors > 0)
        std::cout << "per descriptor: " << total.embed_ms / total.descriptors << " ms network, "
                  << total.observation_ms / total.descriptors
                  << " ms observations (all scans fused); total " << secs << " s\n";
    return 0;
}

tools::Registration reg{
    "build-map", [](CLI::App& app, int& exit_code) {
        auto o = std::make_shared<BuildMapOptions>();
        auto* sub = app.add_subcommand(
            "build-map",
            "Build a reference map file from dataset runs: every scan is fused into the "
            "elevation map exactly as the server does, and a place is kept every --every-m "
            "metres");
        tools::AddDatasetOptions(sub, o->inputs, /*model_required=*/true, "Keep");
        sub->add_option("--out", o->out,
                        "Map file to write (atomically); its index goes to MAP.index")
            ->required();
        sub->add_option(
               "--index", o->index,
               "Index kind: auto (the inverted file from 20000 places), linear, ivf, kmeans, "
               "kdtree")
            ->capture_default_str()
            ->check(CLI::IsMember({"auto", "linear", "ivf", "kmeans", "kdtree"}));
        sub->callback([o, &exit_code] { exit_code = RunBuildMap(*o); });
    }};

}  // namespace
}  // namespace coral
