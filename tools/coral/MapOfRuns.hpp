#pragma once
// The second half of `coral build-map` and `coral sim-map`: every run of the inputs described
// as the server does (common/eval/RunDescriptors), the places saved as a map file and its index
// built (and saved when it is not exact search), with a summary on stdout.
#include <CLI/CLI.hpp>
#include <chrono>
#include <string>

#include "tools/coral/DatasetInputs.hpp"

namespace coral::tools {

// --index: auto, linear, ivf, kmeans or kdtree.
void AddIndexKindOption(CLI::App* sub, std::string& index_kind);

// Exit code: 0, or 1 with the error on stderr. `start` is when the command began (for the total).
int WriteMapOfRuns(const DatasetInputs& in, const std::string& out, const std::string& index_kind,
                   std::chrono::steady_clock::time_point start);

}  // namespace coral::tools
