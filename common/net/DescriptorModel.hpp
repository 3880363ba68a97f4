#pragma once
// The model interface seen by the server and the tools: batches of observations in,
// L2-normalised descriptors out. No torch types here (common/net/*.cpp hold them).
#include <memory>
#include <string>
#include <vector>

#include "common/core/Status.hpp"
#include "common/core/Types.hpp"
#include "common/elevation/Observation.hpp"

namespace coral {

struct ModelInfo {
    std::string preset;   // paper | lite
    std::string variant;  // con-four, sum-four, con-first, sum-first, ele-only, vis-only
    int descriptor_dim = 256;
    int image_width = 112;  // network input size of the camera image
    int image_height = 112;
    int elevation_rows = 80;
    int elevation_cols = 80;
    std::string fingerprint;  // hash of config and weights
    // Open-set decision (set by `coral eval --calibrate`); threshold <= 0 means uncalibrated.
    double accept_distance = 0.0;
    double confidence_scale = 0.0;  // logistic slope used to map distance to 0..1
};

class DescriptorModel {
  public:
    // Loads a model file; a mismatched config, truncated data or bad checksum is an error.
    static Result<std::shared_ptr<DescriptorModel>> Load(const std::string& path);
    virtual ~DescriptorModel() = default;

    virtual const ModelInfo& info() const = 0;
    // One descriptor per observation, computed in one batched network call. Thread-safe.
    virtual Result<std::vector<Descriptor>> Embed(
        const std::vector<const PlaceObservation*>& batch) const = 0;
};

}  // namespace coral
