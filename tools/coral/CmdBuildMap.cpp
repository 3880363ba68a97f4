// coral build-map: a reference map (places with descriptors and poses) from dataset runs,
// computed with the server's observation and model code, plus its FLANN index when large.
#include <chrono>
#include <iostream>

#include "tools/coral/Command.hpp"
#include "tools/coral/DatasetInputs.hpp"
#include "tools/coral/MapOfRuns.hpp"

namespace coral {
namespace {

struct BuildMapOptions {
    tools::DatasetArgs inputs;
    std::string out;
    std::string index = "auto";
};

int RunBuildMap(const BuildMapOptions& o) {
    const auto start = std::chrono::steady_clock::now();
    auto in = tools::OpenDatasetInputs(o.inputs);
    if (!in.ok()) {
        std::cerr << "error: " << in.status().ToString() << "\n";
        return 2;
    }
    return tools::WriteMapOfRuns(*in, o.out, o.index, start);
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
        tools::AddIndexKindOption(sub, o->index);
        sub->callback([o, &exit_code] { exit_code = RunBuildMap(*o); });
    }};

}  // namespace
}  // namespace coral
