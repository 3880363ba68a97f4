#include "server/ModelLoad.hpp"

#include <sstream>

namespace coral::server {

Result<std::shared_ptr<DescriptorModel>> LoadServerModel(const ServerConfig& config) {
    ModelLoadOptions options;
    options.threads = config.model_threads;
    options.precision = config.model_precision;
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
