#pragma once
// Random network inputs of the configured sizes (benchmarks and tests).
#include "common/net/CoralVlad.hpp"

namespace coral::net {

NetInput RandomInput(const NetConfig& config, int64_t batch, uint64_t seed);

}  // namespace coral::net
