#include "tools/coral/DatasetInputs.hpp"

#include <sstream>

#include "common/elevation/ElevationYaml.hpp"

namespace coral::tools {

void AddDatasetOptions(CLI::App* sub, DatasetArgs& a, bool model_required, const std::string& verb,
                       bool with_dataset) {
    auto* model =
        sub->add_option("--model", a.model,
                        model_required ? "Model file (coral train)"
                                       : "Model file (not needed for --descriptor scancontext)");
    model->check(CLI::ExistingFile);
    if (model_required) model->required();
    if (with_dataset)
        sub->add_option("--dataset", a.dataset, "Dataset folder (coral sim or KITTI layout)")
            ->required()
            ->check(CLI::ExistingDirectory);
    sub->add_option("--runs", a.runs, "Comma-separated run names (default: every run)");
    sub->add_option("--every-m", a.every_m, verb + " a frame every this many metres of travel")
        ->capture_default_str()
        ->check(CLI::Range(0.0, 1000.0));
    sub->add_option("--first-frame", a.first_frame,
                    "Frames before this one are fused into the map but not used")
        ->capture_default_str()
        ->check(CLI::NonNegativeNumber);
    sub->add_option("--config", a.config,
                    "YAML with an `elevation:` section (e.g. configs/server.yaml)")
        ->check(CLI::ExistingFile);
    sub->add_option("--batch", a.batch, "Observations per network call")
        ->capture_default_str()
        ->check(CLI::Range(1, 256));
    sub->add_option("--threads", a.threads, "libtorch threads (0 = libtorch default)")
        ->capture_default_str()
        ->check(CLI::Range(0, 256));
    sub->add_option("--precision", a.precision,
                    "Arithmetic of the model: fp32, bf16 (needs AVX512-BF16) or int8 (needs "
                    "AVX512-VNNI too), as the server's model_precision")
        ->capture_default_str()
        ->check(CLI::IsMember({"fp32", "bf16", "int8"}));
    sub->add_flag("--odometry", a.odometry,
                  "Fuse scans at the drifting odometry poses instead of ground truth");
}

Result<DatasetInputs> OpenDatasetInputs(const DatasetArgs& a, std::shared_ptr<Dataset> dataset) {
    DatasetInputs in;
    if (!a.model.empty()) {
        ModelLoadOptions load;
        load.threads = a.threads;
        load.precision = a.precision;
        auto model = DescriptorModel::Load(a.model, load);
        if (!model.ok()) return model.status();
        in.model = *model;
    }
    if (dataset) {
        in.dataset = std::move(dataset);
    } else {
        auto opened = Dataset::Open(a.dataset);
        if (!opened.ok()) return opened.status();
        in.dataset = *opened;
    }
    std::stringstream names(a.runs);
    for (std::string name; std::getline(names, name, ',');) {
        if (name.empty()) continue;
        auto run = in.dataset->Run(name);
        if (!run.ok()) return run.status();
        in.runs.push_back(*run);
    }
    if (in.runs.empty()) in.runs = in.dataset->runs();
    if (in.runs.empty()) return Status::BadInput("dataset " + in.dataset->root() + " has no runs");
    in.describe.selection.every_m = a.every_m;
    in.describe.selection.first_frame = a.first_frame;
    in.describe.batch = a.batch;
    in.describe.odometry_poses = a.odometry;
    if (!a.config.empty()) {
        auto c = LoadObservationConfig(a.config);
        if (!c.ok()) return c.status();
        in.describe.observation = *c;
    }
    return in;
}

}  // namespace coral::tools
