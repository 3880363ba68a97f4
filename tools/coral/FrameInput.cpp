#include "tools/coral/FrameInput.hpp"

#include <vector>

#include "common/dataset/Dataset.hpp"
#include "common/elevation/DatasetObservation.hpp"
#include "common/eval/RunDescriptors.hpp"
#include "common/net/ModelFile.hpp"
#include "common/net/Preprocess.hpp"

namespace coral::tools {

Result<net::NetInput> FrameInput(const NetConfig& config, const std::string& dataset_dir,
                                 const std::string& run, int frame, int batch) {
    auto dataset = Dataset::Open(dataset_dir);
    if (!dataset.ok()) return dataset.status();
    if ((*dataset)->runs().empty()) return Status::BadInput(dataset_dir + ": no runs");
    const std::string name = run.empty() ? (*dataset)->runs().front().name : run;
    if (auto info = (*dataset)->Run(name); !info.ok()) return info.status();
    const ObservationConfig observation =
        ObservationConfigForModel(ObservationConfig{}, net::MakeModelInfo(config));
    if (Status s = observation.Validate(); !s.ok()) return s;
    int at = frame;
    if (at < 0) {
        const size_t frames = (*dataset)->PosesWorldLidar(name).size();
        if (frames == 0)
            return Status::NotFound(dataset_dir + ": run '" + name + "' has no frames");
        at = static_cast<int>(frames / 2);
    }
    DatasetObservationOptions options;
    options.require_image = true;  // a frame without its camera image measures no projection
    auto built = ObservationFromDataset(**dataset, name, at, options, observation);
    if (!built.ok()) return built.status();
    auto prepared = Prepare(*built, config);
    if (!prepared.ok()) return prepared.status();
    const std::vector<const PreparedSample*> samples(static_cast<size_t>(batch), &*prepared);
    return net::ToTensors(samples, config);
}

}  // namespace coral::tools
