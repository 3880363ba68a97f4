#pragma once
// Training samples: one network-ready PreparedSample per used frame, with its pose, built by
// the server's ObservationBuilder and cached per dataset and run so later epochs and later
// runs of `coral train` do not recompute elevation images, projection grids or resized images.
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "common/core/Status.hpp"
#include "common/net/Preprocess.hpp"
#include "tools/train/TrainConfig.hpp"

namespace coral::train {

struct SampleMeta {
    int dataset = 0;  // index into the dataset list (different datasets = different worlds)
    std::string run;
    std::string condition;
    int frame = 0;
    Eigen::Isometry3d T_world_lidar = Eigen::Isometry3d::Identity();
};

struct SampleSet {
    std::vector<SampleMeta> meta;
    std::vector<PreparedSample> samples;
    size_t size() const { return meta.size(); }
    void Append(SampleSet&& other);
};

struct SampleSource {
    std::string dataset_dir;
    int dataset_index = 0;
    std::vector<std::string> runs;  // empty = all runs
};

// Cache directory default: <dataset>/.coral_cache. `progress` draws a bar on stderr.
Result<SampleSet> LoadOrBuildSamples(const SampleSource& source, const TrainConfig& config,
                                     const std::string& cache_dir, bool progress);

// Run names of a dataset (in file order).
Result<std::vector<std::string>> DatasetRuns(const std::string& dataset_dir);

}  // namespace coral::train
