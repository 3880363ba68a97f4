#pragma once
// A network input made from one real dataset frame (for `coral bench-model --input-dataset`):
// the frame's observation built as the server builds it (the scans up to it fused at their
// poses, its camera image and projection), at the network's own geometry, repeated `batch`
// times. Random inputs (BenchInput.hpp) sample the whole image; a real camera's projection reads
// a band of it (CoralVladImpl::sampled_rows).
#include <string>

#include "common/core/Status.hpp"
#include "common/net/CoralVlad.hpp"

namespace coral::tools {

// run "" = the dataset's first run; frame < 0 = the run's middle frame. BAD_INPUT / NOT_FOUND
// naming the dataset, run or frame.
Result<net::NetInput> FrameInput(const NetConfig& config, const std::string& dataset_dir,
                                 const std::string& run, int frame, int batch);

}  // namespace coral::tools
