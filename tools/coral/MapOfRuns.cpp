#include "tools/coral/MapOfRuns.hpp"

#include <ctime>
#include <filesystem>
#include <iostream>

#include "common/core/ProgressBar.hpp"
#include "common/map/PlaceIndex.hpp"
#include "common/map/PlaceMap.hpp"

namespace coral::tools {
namespace {

int Fail(const Status& s) {
    std::cerr << "error: " << s.ToString() << "\n";
    return 1;
}

}  // namespace

void AddIndexKindOption(CLI::App* sub, std::string& index_kind) {
    sub->add_option("--index", index_kind,
                    "Index kind: auto (the inverted file from 20000 places), linear, ivf, "
                    "kmeans, kdtree")
        ->capture_default_str()
        ->check(CLI::IsMember({"auto", "linear", "ivf", "kmeans", "kdtree"}));
}

int WriteMapOfRuns(const DatasetInputs& in, const std::string& out, const std::string& index_kind,
                   std::chrono::steady_clock::time_point start) {
    const ModelInfo& info = in.model->info();
    PlaceMap map;
    map.descriptor_dim = info.descriptor_dim;
    map.model_fingerprint = info.fingerprint;
    map.created_unix_s = static_cast<int64_t>(std::time(nullptr));
    DescribeTiming total;
    for (const RunInfo& run : in.runs) {
        ProgressBar bar("build-map " + run.name + " (" + run.condition + ")", run.num_frames,
                        "frames");
        DescribeTiming t;
        auto frames = DescribeRun(
            *in.dataset, run, *in.model, in.describe, [&bar](int done) { bar.Set(done); }, &t);
        if (!frames.ok()) {
            bar.Finish("failed");
            return Fail(frames.status());
        }
        bar.Finish(std::to_string(frames->size()) + " places");
        if (Status s = AppendPlaces(map, run, std::move(frames).value()); !s.ok()) return Fail(s);
        total.observation_ms += t.observation_ms;
        total.embed_ms += t.embed_ms;
        total.descriptors += t.descriptors;
    }
    if (Status s = SavePlaceMap(map, out); !s.ok()) return Fail(s);
    IndexConfig ic;
    ic.kind = index_kind;
    auto index = LoadOrBuildIndex(map, out, ic, /*save_if_built=*/true);
    if (!index.ok()) return Fail(index.status());
    const double secs =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::error_code ec;
    std::cout << "wrote " << out << ": " << map.places.size() << " places from " << in.runs.size()
              << " run(s), " << map.descriptor_dim << "-D, model " << map.model_fingerprint << ", "
              << std::filesystem::file_size(out, ec) / 1024 << " KiB\n"
              << "index: " << index->kind()
              << (index->kind() == "linear" ? " (exact search, nothing saved)"
                                            : ", saved to " + IndexPathFor(out))
              << "\n";
    if (total.descriptors > 0)
        std::cout << "per descriptor: " << total.embed_ms / total.descriptors << " ms network, "
                  << total.observation_ms / total.descriptors
                  << " ms observations (all scans fused); total " << secs << " s\n";
    return 0;
}

}  // namespace coral::tools
