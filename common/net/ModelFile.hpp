#pragma once
// The one-file model format: config (YAML text), free-text training notes, calibration fields,
// weights, a fingerprint (hash of config and weights) and a checksum over the whole file.
// Layout (little-endian): "CORALNN1" | u32 version | u64 file size | u64 n + config YAML |
// u64 n + notes | f64 accept_distance | f64 confidence_scale | f64 confidence_centre (version 2;
// version 1 files, without it, load with the centre at accept_distance) | u64 n + weights |
// 16 hex chars fingerprint | u64 FNV-1a checksum of every byte before it.
// Weights: u64 count, then per tensor u32 name length, name, u8 dtype (0 f32, 1 i64),
// u32 ndim, i64 dims, raw data.
#include <cstdint>
#include <string>

#include "common/core/Status.hpp"
#include "common/net/CoralVlad.hpp"
#include "common/net/DescriptorModel.hpp"

namespace coral::net {

struct LoadedModel {
    CoralVlad net{nullptr};
    ModelInfo info;
};

ModelInfo MakeModelInfo(const NetConfig& config);

// Largest model file LoadModelFile reads (it holds the file and its sections in memory).
constexpr uint64_t kMaxModelBytes = 4ull << 30;

// Writes atomically (common/core/AtomicFile.hpp: temp file, fsync, rename, folder fsync). Fills
// info.fingerprint.
Status SaveModelFile(const std::string& path, CoralVlad& net, ModelInfo& info);
// NOT_FOUND for a missing file; BAD_INPUT for one over kMaxModelBytes or damaged in any way.
Result<LoadedModel> LoadModelFile(const std::string& path);
// The same format in memory (checkpoints embed it); `name` appears in error messages.
std::string EncodeModel(CoralVlad& net, ModelInfo& info);
Result<LoadedModel> DecodeModel(const std::string& bytes, const std::string& name);

// Lower-level pieces, for tests that forge files: the weights section of a network and a
// complete file from its parts (valid fingerprint and checksum).
std::string SerializeWeights(CoralVlad& net);
std::string EncodeParts(const std::string& config_text, const std::string& weights,
                        const ModelInfo& info);

// Fingerprint of a network in memory (what SaveModelFile would store).
std::string Fingerprint(CoralVlad& net);

// 64-bit FNV-1a.
uint64_t Fnv1a64(const void* data, size_t size, uint64_t seed = 0xcbf29ce484222325ull);

}  // namespace coral::net
