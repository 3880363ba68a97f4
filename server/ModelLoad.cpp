#include "server/ModelLoad.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <sstream>

#include "common/net/Precision.hpp"

namespace coral::server {

namespace {

ServerConfig AtPrecision(const ServerConfig& config, const char* precision) {
    ServerConfig c = config;
    c.model_precision = precision;
    return c;
}

}  // namespace

Result<std::shared_ptr<DescriptorModel>> LoadServerModel(const ServerConfig& config) {
    if (config.model_precision == "auto") {
        // bf16 where the CPU runs it and the check passes; fp32 everywhere else.
        if (!net::CpuHasAvx512Bf16()) {
            spdlog::info("model_precision auto: this CPU has no avx512_bf16; serving at fp32");
            return LoadServerModel(AtPrecision(config, "fp32"));
        }
        auto bf16 = LoadServerModel(AtPrecision(config, "bf16"));
        if (bf16.ok()) return bf16;
        // A file that fails at fp32 too (missing, damaged) is reported as that, once, and not
        // as a bf16 refusal followed by an fp32 model that never comes.
        auto fp32 = LoadServerModel(AtPrecision(config, "fp32"));
        if (fp32.ok())
            spdlog::warn("model_precision auto: {}; serving at fp32", bf16.status().message());
        return fp32;
    }
    ModelLoadOptions options;
    options.threads = config.model_threads;
    options.precision = config.model_precision;
    // The batches the recognition workers embed (1 .. max_batch) start warm.
    options.warm_batches = std::max(1, config.queue.max_batch);
    auto loaded = DescriptorModel::Load(config.model_path, options);
    if (!loaded.ok()) {
        const std::string with = config.model_precision == "fp32"
                                     ? ""
                                     : " (model_precision: " + config.model_precision + ")";
        return Status(loaded.status().code(),
                      "model " + config.model_path + with + ": " + loaded.status().message());
    }
    const double cosine = (*loaded)->info().precision_cosine;
    if (config.model_precision != "fp32" && !(cosine >= kMinPrecisionCosine)) {
        std::ostringstream s;
        s << "model_precision: " << config.model_precision << ": the descriptors of "
          << config.model_path << " agree with fp32 only to cosine " << cosine
          << " on the check input (at least " << kMinPrecisionCosine
          << " needed); use model_precision: fp32";
        return Status::BadInput(s.str());
    }
    return loaded;
}

}  // namespace coral::server
