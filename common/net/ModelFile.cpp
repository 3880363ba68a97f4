#include "common/net/ModelFile.hpp"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <map>
#include <new>

#include "common/core/AtomicFile.hpp"
#include "common/core/InputFile.hpp"
#include "common/net/NetYaml.hpp"

namespace coral::net {
namespace {

constexpr char kMagic[8] = {'C', 'O', 'R', 'A', 'L', 'N', 'N', '1'};
// 2 added confidence_centre, 3 verify_min_score; versions 1 and 2 still load.
constexpr uint32_t kVersion = 3;

class Writer {
  public:
    template <typename T>
    void Pod(const T& v) {
        bytes.append(reinterpret_cast<const char*>(&v), sizeof(T));
    }
    void Raw(const void* p, size_t n) { bytes.append(static_cast<const char*>(p), n); }
    void Str(const std::string& s) {
        Pod<uint64_t>(s.size());
        bytes += s;
    }
    std::string bytes;
};

// Bounds-checked cursor over bytes[begin, end): pos <= end <= bytes.size() always (the
// constructor clamps), and every read checks what is left first, so a damaged length or offset
// can never read past the buffer.
class Reader {
  public:
    Reader(const std::string& b, size_t begin, size_t end)
        : bytes_(b), end_(std::min(end, b.size())), pos_(std::min(begin, end_)) {}
    template <typename T>
    bool Pod(T& v) {
        return Raw(&v, sizeof(T));
    }
    bool Raw(void* p, size_t n) {
        if (n > left()) return false;
        if (n > 0) std::memcpy(p, bytes_.data() + pos_, n);
        pos_ += n;
        return true;
    }
    bool Str(std::string& s, size_t max = size_t(1) << 40) {
        uint64_t n = 0;
        if (!Pod(n) || n > max || n > left()) return false;
        s.assign(bytes_.data() + pos_, n);
        pos_ += n;
        return true;
    }
    size_t left() const { return end_ - pos_; }
    bool at_end() const { return pos_ == end_; }

  private:
    const std::string& bytes_;
    size_t end_, pos_;
};

std::vector<std::pair<std::string, torch::Tensor>> NamedTensors(CoralVlad& net) {
    std::vector<std::pair<std::string, torch::Tensor>> out;
    for (const auto& p : net->named_parameters(true)) out.emplace_back(p.key(), p.value());
    for (const auto& b : net->named_buffers(true)) out.emplace_back(b.key(), b.value());
    return out;
}

std::string ShapeText(at::IntArrayRef shape) {
    std::string s = "[";
    for (size_t i = 0; i < shape.size(); ++i) s += (i ? "," : "") + std::to_string(shape[i]);
    return s + "]";
}

}  // namespace

std::string SerializeWeights(CoralVlad& net) {
    Writer w;
    auto tensors = NamedTensors(net);
    w.Pod<uint64_t>(tensors.size());
    for (auto& [name, t] : tensors) {
        torch::Tensor c = t.detach().contiguous();
        const bool is_long = c.scalar_type() == torch::kLong;
        if (!is_long) c = c.to(torch::kFloat);
        w.Pod<uint32_t>(static_cast<uint32_t>(name.size()));
        w.Raw(name.data(), name.size());
        w.Pod<uint8_t>(is_long ? 1 : 0);
        w.Pod<uint32_t>(static_cast<uint32_t>(c.dim()));
        for (int64_t d : c.sizes()) w.Pod<int64_t>(d);
        w.Raw(c.data_ptr(), c.numel() * c.element_size());
    }
    return w.bytes;
}

namespace {

std::string Hex16(uint64_t v) {
    char buf[17];
    std::snprintf(buf, sizeof(buf), "%016llx", static_cast<unsigned long long>(v));
    return buf;
}

std::string FingerprintOf(const std::string& config_text, const std::string& weights) {
    uint64_t h = Fnv1a64(config_text.data(), config_text.size());
    h = Fnv1a64(weights.data(), weights.size(), h);
    return Hex16(h);
}

Status LoadWeights(const std::string& weights, CoralVlad& net, const std::string& path) {
    Reader r(weights, 0, weights.size());
    uint64_t count = 0;
    const Status truncated = Status::BadInput(path + ": weights section is truncated");
    if (!r.Pod(count)) return truncated;
    std::map<std::string, torch::Tensor> want;
    for (auto& [name, t] : NamedTensors(net)) want[name] = t;
    size_t loaded = 0;
    torch::NoGradGuard no_grad;
    for (uint64_t i = 0; i < count; ++i) {
        uint32_t name_len = 0, ndim = 0;
        uint8_t dtype = 0;
        if (!r.Pod(name_len) || name_len > 4096) return truncated;
        std::string name(name_len, '\0');
        if (!r.Raw(name.data(), name_len) || !r.Pod(dtype) || !r.Pod(ndim) || ndim > 8)
            return truncated;
        std::vector<int64_t> dims(ndim);
        int64_t numel = 1;
        for (auto& d : dims) {
            // The elements must fit in what is left, which also keeps the product from
            // overflowing.
            if (!r.Pod(d) || d < 0 || (d > 0 && numel > static_cast<int64_t>(r.left()) / d))
                return truncated;
            numel *= d;
        }
        auto it = want.find(name);
        if (it == want.end())
            return Status::BadInput(
                path + ": weights hold tensor '" + name +
                "' that the model config does not have (config and weights disagree)");
        torch::Tensor& target = it->second;
        if (target.sizes() != at::IntArrayRef(dims))
            return Status::BadInput(path + ": tensor '" + name + "' has shape " + ShapeText(dims) +
                                    " in the file but the config needs " +
                                    ShapeText(target.sizes()));
        const bool is_long = dtype == 1;
        if (is_long != (target.scalar_type() == torch::kLong))
            return Status::BadInput(path + ": tensor '" + name + "' has the wrong element type");
        torch::Tensor data = torch::empty(dims, is_long ? torch::kLong : torch::kFloat);
        if (!r.Raw(data.data_ptr(), static_cast<size_t>(numel) * data.element_size()))
            return truncated;
        target.copy_(data);
        ++loaded;
    }
    if (loaded != want.size())
        return Status::BadInput(path + ": file holds " + std::to_string(loaded) +
                                " tensors but the config needs " + std::to_string(want.size()) +
                                " (config and weights disagree)");
    if (!r.at_end()) return Status::BadInput(path + ": trailing bytes after the weights");
    return Status::Ok();
}

}  // namespace

uint64_t Fnv1a64(const void* data, size_t size, uint64_t h) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (size_t i = 0; i < size; ++i) {
        h ^= p[i];
        h *= 0x100000001b3ull;
    }
    return h;
}

ModelInfo MakeModelInfo(const NetConfig& c) {
    ModelInfo info;
    info.preset = c.preset;
    info.variant = ToString(c.variant);
    info.descriptor_dim = c.descriptor_dim;
    info.image_width = c.image_width;
    info.image_height = c.image_height;
    info.elevation_rows = c.elevation_rows;
    info.elevation_cols = c.elevation_cols;
    info.elevation_cell_size_m = c.elevation_cell_size_m;
    info.elevation_forward = c.elevation_forward;
    info.structural_turns = c.structural_turns;
    return info;
}

std::string Fingerprint(CoralVlad& net) {
    return FingerprintOf(NetConfigToYamlText(net->config), SerializeWeights(net));
}

namespace {

struct CalibrationFields {
    double accept = 0, scale = 0, centre = 0, verify = 0;
};

std::string Encode(const std::string& config_text, const std::string& notes,
                   const CalibrationFields& cal, const std::string& weights,
                   const std::string& fingerprint) {
    Writer w;
    w.Raw(kMagic, sizeof(kMagic));
    w.Pod(kVersion);
    const size_t size_pos = w.bytes.size();
    w.Pod<uint64_t>(0);
    w.Str(config_text);
    w.Str(notes);
    w.Pod(cal.accept);
    w.Pod(cal.scale);
    w.Pod(cal.centre);
    w.Pod(cal.verify);
    w.Str(weights);
    w.Raw(fingerprint.data(), 16);
    const uint64_t total = w.bytes.size() + sizeof(uint64_t);
    std::memcpy(w.bytes.data() + size_pos, &total, sizeof(total));
    w.Pod(Fnv1a64(w.bytes.data(), w.bytes.size()));
    return w.bytes;
}

struct Decoded {
    std::string config_text, notes, weights, fingerprint;
    CalibrationFields cal;
};

constexpr size_t kHeaderBytes = sizeof(kMagic) + sizeof(uint32_t) + sizeof(uint64_t);
constexpr size_t kFingerprintBytes = 16;

// The smallest possible file of a version: empty config, notes and weights.
size_t MinFileBytes(uint32_t version) {
    const size_t strings = 3 * sizeof(uint64_t);
    const size_t calibration = (version == 1 ? 2 : version == 2 ? 3 : 4) * sizeof(double);
    return kHeaderBytes + strings + calibration + kFingerprintBytes + sizeof(uint64_t);
}

Result<Decoded> DecodeSections(const std::string& bytes, const std::string& path) {
    if (bytes.size() < sizeof(kMagic) || std::memcmp(bytes.data(), kMagic, sizeof(kMagic)) != 0)
        return Status::BadInput(path + " is not a CORAL model file (bad magic)");
    if (bytes.size() < kHeaderBytes)
        return Status::BadInput(path + " is truncated: " + std::to_string(bytes.size()) +
                                " bytes, the header alone is " + std::to_string(kHeaderBytes));
    uint32_t version = 0;
    uint64_t total = 0;
    std::memcpy(&version, bytes.data() + 8, 4);
    std::memcpy(&total, bytes.data() + 12, 8);
    if (version < 1 || version > kVersion)
        return Status::BadInput(path + ": model format version " + std::to_string(version) +
                                ", this build reads versions 1 to " + std::to_string(kVersion));
    if (bytes.size() < total)
        return Status::BadInput(path + " is truncated: " + std::to_string(bytes.size()) + " of " +
                                std::to_string(total) + " bytes");
    if (bytes.size() > total)
        return Status::BadInput(path + " has " + std::to_string(bytes.size() - total) +
                                " extra bytes");
    // Below this the checksum would overlap the header and the sections would end before
    // they begin.
    if (total < MinFileBytes(version))
        return Status::BadInput(path + " is truncated: its header declares " +
                                std::to_string(total) + " bytes, a version " +
                                std::to_string(version) + " model file has at least " +
                                std::to_string(MinFileBytes(version)));
    uint64_t checksum = 0;
    std::memcpy(&checksum, bytes.data() + total - 8, 8);
    if (Fnv1a64(bytes.data(), total - 8) != checksum)
        return Status::BadInput(path + " is corrupt (checksum mismatch)");
    Decoded d;
    Reader r(bytes, kHeaderBytes, total - 8);
    d.fingerprint.resize(kFingerprintBytes);
    // Version 1 has no confidence centre: its logistic was centred on the accept distance.
    const bool ok = r.Str(d.config_text) && r.Str(d.notes) && r.Pod(d.cal.accept) &&
                    r.Pod(d.cal.scale) && (version == 1 || r.Pod(d.cal.centre)) &&
                    (version <= 2 || r.Pod(d.cal.verify)) && r.Str(d.weights) &&
                    r.Raw(d.fingerprint.data(), kFingerprintBytes) && r.at_end();
    if (!ok) return Status::BadInput(path + ": malformed sections");
    if (version == 1) d.cal.centre = d.cal.accept;
    return d;
}

// The sections are copied out of the file's bytes; running out of memory is a status.
Result<Decoded> Decode(const std::string& bytes, const std::string& path) {
    try {
        return DecodeSections(bytes, path);
    } catch (const std::bad_alloc&) {
        return Status::BadInput(path + ": not enough memory to decode " +
                                std::to_string(bytes.size()) + " bytes");
    }
}

}  // namespace

std::string EncodeModel(CoralVlad& net, ModelInfo& info) {
    const std::string config_text = NetConfigToYamlText(net->config);
    const std::string weights = SerializeWeights(net);
    info.fingerprint = FingerprintOf(config_text, weights);
    return Encode(config_text, info.notes,
                  {info.accept_distance, info.confidence_scale, info.confidence_centre,
                   info.verify_min_score},
                  weights, info.fingerprint);
}

std::string EncodeParts(const std::string& config_text, const std::string& weights,
                        const ModelInfo& info) {
    return Encode(config_text, info.notes,
                  {info.accept_distance, info.confidence_scale, info.confidence_centre,
                   info.verify_min_score},
                  weights, FingerprintOf(config_text, weights));
}

Status SaveModelFile(const std::string& path, CoralVlad& net, ModelInfo& info) {
    const std::string bytes = EncodeModel(net, info);
    return coral::WriteFileAtomically(path, bytes.data(), bytes.size());
}

Result<LoadedModel> LoadModelFile(const std::string& path) {
    Result<std::string> bytes = ReadFileToString(path, kMaxModelBytes);
    if (!bytes.ok()) return bytes.status();
    return DecodeModel(bytes.value(), path);
}

Result<LoadedModel> DecodeModel(const std::string& bytes, const std::string& path) {
    Result<Decoded> d = Decode(bytes, path);
    if (!d.ok()) return d.status();
    if (FingerprintOf(d->config_text, d->weights) != d->fingerprint)
        return Status::BadInput(path + ": fingerprint does not match config and weights");
    Result<NetConfig> config = NetConfigFromYamlText(d->config_text);
    if (!config.ok()) return Status::BadInput(path + ": " + config.status().message());
    // Building the network allocates its weights: a config that needs more than the weights
    // section holds is refused first, so what is allocated stays in proportion to the file.
    const double min_weights = MinParameterCount(config.value());
    if (min_weights * sizeof(float) > static_cast<double>(d->weights.size()))
        return Status::BadInput(path + ": the config needs at least " +
                                std::to_string(static_cast<uint64_t>(std::min(min_weights, 1e19))) +
                                " weights but the weights section holds " +
                                std::to_string(d->weights.size()) + " bytes");
    LoadedModel out;
    out.net = CoralVlad(config.value());
    if (Status s = LoadWeights(d->weights, out.net, path); !s.ok()) return s;
    out.net->eval();
    out.info = MakeModelInfo(config.value());
    out.info.fingerprint = d->fingerprint;
    out.info.notes = d->notes;
    out.info.accept_distance = d->cal.accept;
    out.info.confidence_scale = d->cal.scale;
    out.info.confidence_centre = d->cal.centre;
    out.info.verify_min_score = d->cal.verify;
    return out;
}

}  // namespace coral::net

namespace coral {

Status WriteModelCalibration(const std::string& path, double accept_distance,
                             double confidence_scale, double confidence_centre,
                             double verify_min_score) {
    Result<std::string> bytes = ReadFileToString(path, net::kMaxModelBytes);
    if (!bytes.ok()) return bytes.status();
    Result<net::Decoded> d = net::Decode(bytes.value(), path);
    if (!d.ok()) return d.status();
    const std::string updated =
        net::Encode(d->config_text, d->notes,
                    {accept_distance, confidence_scale, confidence_centre, verify_min_score},
                    d->weights, d->fingerprint);
    return WriteFileAtomically(path, updated.data(), updated.size());
}

}  // namespace coral
