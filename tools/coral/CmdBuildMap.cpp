// coral build-map: a reference map (places with descriptors and poses) from dataset runs,
// computed with the server's observation and model code, plus its FLANN index when large.
#include <chrono>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "common/elevation/ElevationYaml.hpp"
#include "common/eval/RunDescriptors.hpp"
#include "common/map/PlaceIndex.hpp"
#include "common/map/PlaceMap.hpp"
#include "tools/coral/Command.hpp"
#include "tools/coral/ProgressBar.hpp"

namespace coral {
namespace {

struct BuildMapOptions {
    std::string model, dataset, runs, out, config;
    double every_m = 2.0;
    int first_frame = 0;
    int batch = 8;
    int threads = 0;
    bool odometry = false;
    std::string index = "auto";
};

std::vector<std::string> SplitList(const std::string& s) {
    std::vector<std::string> out;
    std::stringstream ss(s);
    for (std::string item; std::getline(ss, item, ',');)
        if (!item.empty()) out.push_back(item);
    return out;
}

int RunBuildMap(const BuildMapOptions& o) {
    const auto start = std::chrono::steady_clock::now();
    ModelLoadOptions load;
    load.threads = o.threads;
    auto model = DescriptorModel::Load(o.model, load);
    if (!model.ok()) {
        std::cerr << "error: " << model.status().ToString() << "\n";
        return 2;
    }
    auto dataset = Dataset::Open(o.dataset);
    if (!dataset.ok()) {
        std::cerr << "error: " << dataset.status().ToString() << "\n";
        return 2;
    }
    DescribeOptions d;
    d.selection.every_m = o.every_m;
    d.selection.first_frame = o.first_frame;
    d.batch = o.batch;
    d.odometry_poses = o.odometry;
    if (!o.config.empty()) {
        auto c = LoadObservationConfig(o.config);
        if (!c.ok()) {
            std::cerr << "error: " << c.status().ToString() << "\n";
            return 2;
        }
        d.observation = *c;
    }
    std::vector<RunInfo> runs;
    for (const std::string& name :
         o.runs.empty() ? std::vector<std::string>{} : SplitList(o.runs)) {
        auto r = (*dataset)->Run(name);
        if (!r.ok()) {
            std::cerr << "error: " << r.status().ToString() << "\n";
            return 2;
        }
        runs.push_back(*r);
    }
    if (o.runs.empty()) runs = (*dataset)->runs();
    if (runs.empty()) {
        std::cerr << "error: dataset " << o.dataset << " has no runs\n";
        return 2;
    }
    const ModelInfo& info = (*model)->info();
    PlaceMap map;
    map.descriptor_dim = info.descriptor_dim;
    map.model_fingerprint = info.fingerprint;
    map.created_unix_s = static_cast<int64_t>(std::time(nullptr));
    DescribeTiming total;
    for (const RunInfo& run : runs) {
        tools::ProgressBar bar("build-map " + run.name + " (" + run.condition + ")", run.num_frames,
                               "frames");
        DescribeTiming t;
        auto frames = DescribeRun(
            **dataset, run, **model, d, [&bar](int done) { bar.Set(done); }, &t);
        if (!frames.ok()) {
            bar.Finish("failed");
            std::cerr << "error: " << frames.status().ToString() << "\n";
            return 1;
        }
        bar.Finish(std::to_string(frames->size()) + " places");
        for (DescribedFrame& f : *frames)
            map.places.push_back({std::move(f.descriptor), f.T_world_lidar, run.name, f.frame,
                                  f.stamp, run.condition});
        total.observation_ms += t.observation_ms;
        total.embed_ms += t.embed_ms;
        total.descriptors += t.descriptors;
    }
    if (Status s = SavePlaceMap(map, o.out); !s.ok()) {
        std::cerr << "error: " << s.ToString() << "\n";
        return 1;
    }
    IndexConfig ic;
    ic.kind = o.index;
    auto index = LoadOrBuildIndex(map, o.out, ic, /*save_if_built=*/true);
    if (!index.ok()) {
        std::cerr << "error: index: " << index.status().ToString() << "\n";
        return 1;
    }
    const double secs =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::error_code ec;
    std::cout << "wrote " << o.out << ": " << map.places.size() << " places from " << runs.size()
              << " run(s), " << map.descriptor_dim << "-D, model " << map.model_fingerprint << ", "
              << std::filesystem::file_size(o.out, ec) / 1024 << " KiB\n"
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
            "Build a reference map file from dataset runs: every scan is fused into the elevation "
            "map "
            "exactly as the server does, and a place is kept every --every-m metres");
        sub->add_option("--model", o->model, "Model file (coral train)")
            ->required()
            ->check(CLI::ExistingFile);
        sub->add_option("--dataset", o->dataset, "Dataset folder (coral sim or KITTI layout)")
            ->required()
            ->check(CLI::ExistingDirectory);
        sub->add_option("--runs", o->runs, "Comma-separated run names (default: every run)");
        sub->add_option("--out", o->out,
                        "Map file to write (atomically); its index goes to MAP.index")
            ->required();
        sub->add_option("--every-m", o->every_m, "Keep a place every this many metres of travel")
            ->check(CLI::Range(0.0, 1000.0));
        sub->add_option("--first-frame", o->first_frame,
                        "Frames before this one are fused but not kept")
            ->check(CLI::NonNegativeNumber);
        sub->add_option("--config", o->config,
                        "YAML with an `elevation:` section (e.g. configs/server.yaml)")
            ->check(CLI::ExistingFile);
        sub->add_option("--batch", o->batch, "Observations per network call")
            ->check(CLI::Range(1, 256));
        sub->add_option("--threads", o->threads, "libtorch threads (0 = default)")
            ->check(CLI::Range(0, 256));
        sub->add_flag("--odometry", o->odometry,
                      "Fuse scans at the drifting odometry poses instead of ground truth");
        sub->add_option(
               "--index", o->index,
               "Index kind: auto (FLANN k-means from 20000 places), linear, kmeans, kdtree")
            ->check(CLI::IsMember({"auto", "linear", "kmeans", "kdtree"}));
        sub->callback([o, &exit_code] { exit_code = RunBuildMap(*o); });
    }};

}  // namespace
}  // namespace coral
