#pragma once
// The descriptor model as coral-server loads it (main and --check-config): model_threads and
// model_precision applied, a low precision checked against fp32 before it may serve.
#include <memory>

#include "common/net/DescriptorModel.hpp"
#include "server/ServerConfig.hpp"

namespace coral::server {

// Least cosine between a low-precision model's descriptors and its fp32 ones on the synthetic
// check batch (ModelInfo::precision_cosine) for the server to use it.
inline constexpr double kMinPrecisionCosine = 0.995;

// Loads config.model_path; with model_precision bf16 refuses a model whose check cosine lies
// below kMinPrecisionCosine, naming the key and the cosine found. auto: bf16 on a CPU with
// AVX512-BF16 when that load and its check pass, else fp32 (logged).
Result<std::shared_ptr<DescriptorModel>> LoadServerModel(const ServerConfig& config);

}  // namespace coral::server
