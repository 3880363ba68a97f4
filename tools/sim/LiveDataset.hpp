#pragma once
// A Dataset (common/dataset) whose frames are rendered by the simulator when they are loaded and
// never written: the runs, poses, stamps, calibration, scans and images that `coral sim` would
// write with the same options and Dataset::Open would read back (the same scan and image bytes;
// poses and stamps without the rounding of the text files). `coral sim-map` builds maps from it
// without the 1.1 MB per frame of disk a written dataset takes.
#include <memory>

#include "common/dataset/Dataset.hpp"
#include "tools/sim/SimDataset.hpp"

namespace coral::sim {

// Builds the town and its runs (SimScene::Build; bad options are BadInput). Frames render on the
// calling thread, Load is thread-safe.
Result<std::shared_ptr<Dataset>> OpenLiveDataset(const SimOptions& options);

}  // namespace coral::sim
