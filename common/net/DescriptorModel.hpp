#pragma once
// The model interface seen by the server and the tools: batches of observations in,
// L2-normalised descriptors out. No torch types here (common/net/*.cpp hold them).
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "common/core/Status.hpp"
#include "common/core/Types.hpp"
#include "common/elevation/Observation.hpp"

namespace coral {

// The camera's share of one descriptor (the visual stream's output for one frame), made ahead of
// Embed by EncodeCamera; opaque outside common/net (CameraFeatures.hpp).
struct CameraFeatures;

struct ModelInfo {
    std::string preset;   // paper | lite
    std::string variant;  // con-four, sum-four, con-first, sum-first, ele-only, vis-only
    int descriptor_dim = 256;
    int image_width = 112;  // network input size of the camera image
    int image_height = 112;
    int elevation_rows = 80;
    int elevation_cols = 80;
    double elevation_cell_size_m = 0.5;  // elevation-image geometry the model was trained on
    bool elevation_forward = true;
    int structural_turns =
        1;                    // rotation pooling (NetConfig): 2 = same descriptor turned by 180 deg
    std::string fingerprint;  // hash of config and weights
    // Open-set decision (set by `coral eval --calibrate`); threshold <= 0 means uncalibrated.
    double accept_distance = 0.0;
    double confidence_scale = 0.0;   // logistic slope used to map distance to 0..1
    double confidence_centre = 0.0;  // distance of confidence 0.5 (common/eval/OpenSet.hpp)
    // Geometric verification (set by `coral eval --calibrate --verify-k K`): the least
    // registration score (RegistrationScore) of a verified match; 0 = uncalibrated.
    double verify_min_score = 0.0;
    std::string notes;  // how the model was made (training command, data, time)
    // Set at load, not stored in the file: the arithmetic of the convolution streams
    // (ModelLoadOptions::precision) and the least cosine between the descriptors at it and at
    // fp32 on a fixed synthetic batch (1 for fp32; a low-precision model is usable above ~0.995).
    std::string precision = "fp32";
    double precision_cosine = 1.0;
};

struct ModelLoadOptions {
    int threads = 0;  // libtorch intra-op threads (at::set_num_threads, process-wide); 0 = keep
    // fp32; bf16: the visual and structural streams' convolutions and the MLP's weights in
    // bfloat16 (NetVLAD stays fp32), needs a CPU with AVX512-BF16; int8: as bf16 with the
    // convolutions in int8 (each input quantized at its own step), needs AVX512-VNNI as well.
    // Refused where the CPU lacks them.
    std::string precision = "fp32";
    // At load, embed synthetic inputs at every batch size 1..warm_batches once, so that the
    // first requests of each size do not pay for making the network's oneDNN primitives
    // (20 - 50 ms per size for the lite network, bench-model's first pass). 0 = none.
    int warm_batches = 0;
};

class DescriptorModel {
  public:
    // Loads a model file; a mismatched config, truncated data or bad checksum is an error.
    static Result<std::shared_ptr<DescriptorModel>> Load(const std::string& path);
    static Result<std::shared_ptr<DescriptorModel>> Load(const std::string& path,
                                                         const ModelLoadOptions& options);
    // A randomly initialised model of a preset (paper | lite) or of a YAML text holding a
    // `model:` map; deterministic for a seed. For tests and tools that need a model before one
    // is trained.
    static Result<std::shared_ptr<DescriptorModel>> CreateUntrained(
        const std::string& preset_or_yaml, uint64_t seed);
    static Result<std::shared_ptr<DescriptorModel>> CreateUntrained(
        const std::string& preset_or_yaml, uint64_t seed, const ModelLoadOptions& options);
    virtual ~DescriptorModel() = default;

    virtual const ModelInfo& info() const = 0;
    // One descriptor per observation, computed in one batched network call. Thread-safe.
    virtual Result<std::vector<Descriptor>> Embed(
        const std::vector<const PlaceObservation*>& batch) const = 0;
    // The same descriptors with the camera's share of some already made: cameras[i] (null, or
    // from EncodeCamera of this model) is used for batch[i] when it was made from the very frame
    // batch[i] carries (the same image buffer), else that share is computed here. The result is
    // Embed(batch)'s: the same operations on the same inputs (a camera share made alone may
    // differ from one made inside a larger batch in the last bits, as batches do).
    virtual Result<std::vector<Descriptor>> Embed(
        const std::vector<const PlaceObservation*>& batch,
        const std::vector<std::shared_ptr<const CameraFeatures>>& /*cameras*/) const {
        return Embed(batch);
    }
    // The visual stream on one camera frame (BGR8, the size an observation would carry it at),
    // for a later Embed of an observation carrying this frame: the server runs it while a
    // request waits for its robot's scan. Null when the network has no camera stream or the
    // frame is empty; BAD_INPUT for a frame that is not BGR8.
    virtual Result<std::shared_ptr<const CameraFeatures>> EncodeCamera(
        const cv::Mat& /*image_bgr*/) const {
        return std::shared_ptr<const CameraFeatures>();
    }
    // Writes this model as one file (atomically); the fingerprint stays that of its weights.
    virtual Status Save(const std::string& path) const = 0;
};

// Rewrites the calibration fields of a model file (atomically); config, weights and
// fingerprint are unchanged, so maps built with the model stay valid.
Status WriteModelCalibration(const std::string& path, double accept_distance,
                             double confidence_scale, double confidence_centre,
                             double verify_min_score = 0.0);

// Sets libtorch's intra-op thread count for this process (n > 0).
void SetTorchThreads(int n);

}  // namespace coral
