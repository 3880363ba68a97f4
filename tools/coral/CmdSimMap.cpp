// coral sim-map: a reference map of a simulated town built straight from the simulator, every
// frame rendered, fused and embedded in memory (tools/sim/LiveDataset) instead of written to disk
// by `coral sim` and read back by `coral build-map`: the same places, without the 1.1 MB per
// frame of disk (scripts/bench-real-map builds its city maps this way).
#include <tbb/global_control.h>

#include <chrono>
#include <iostream>
#include <memory>

#include "tools/coral/Command.hpp"
#include "tools/coral/DatasetInputs.hpp"
#include "tools/coral/MapOfRuns.hpp"
#include "tools/coral/SimArgs.hpp"
#include "tools/sim/LiveDataset.hpp"

namespace coral {
namespace {

struct SimMapOptions {
    tools::SimArgs scene;
    tools::DatasetArgs inputs;
    std::string out;
    std::string index = "auto";
    int render_threads = 0;
};

int RunSimMap(const SimMapOptions& o) {
    const auto start = std::chrono::steady_clock::now();
    auto fail = [](const Status& s) {
        std::cerr << "coral sim-map: error: " << s.ToString() << "\n";
        return 2;
    };
    auto options = tools::ToSimOptions(o.scene);
    if (!options.ok()) return fail(options.status());
    std::unique_ptr<tbb::global_control> limit;
    if (o.render_threads > 0)
        limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                      o.render_threads);
    auto dataset = sim::OpenLiveDataset(*options);
    if (!dataset.ok()) return fail(dataset.status());
    auto in = tools::OpenDatasetInputs(o.inputs, std::move(dataset).value());
    if (!in.ok()) return fail(in.status());
    return tools::WriteMapOfRuns(*in, o.out, o.index, start);
}

tools::Registration reg{
    "sim-map", [](CLI::App& app, int& exit_code) {
        auto o = std::make_shared<SimMapOptions>();
        auto* sub = app.add_subcommand(
            "sim-map",
            "Build a reference map of a simulated town without writing its frames: the runs "
            "`coral sim` would write with the same options, rendered, fused and embedded in "
            "memory as `coral build-map` does from disk");
        tools::AddSimOptions(sub, o->scene);
        tools::AddDatasetOptions(sub, o->inputs, /*model_required=*/true, "Keep",
                                 /*with_dataset=*/false);
        sub->add_option("--out", o->out,
                        "Map file to write (atomically); its index goes to MAP.index")
            ->required();
        tools::AddIndexKindOption(sub, o->index);
        sub->add_option("--render-threads", o->render_threads,
                        "Threads rendering each frame (0 = all cores)")
            ->capture_default_str()
            ->check(CLI::Range(0, 256));
        sub->callback([o, &exit_code] { exit_code = RunSimMap(*o); });
    }};

}  // namespace
}  // namespace coral
