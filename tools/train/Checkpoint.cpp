#include "tools/train/Checkpoint.hpp"

#include <cstring>
#include <sstream>

#include "common/core/AtomicFile.hpp"
#include "common/core/InputFile.hpp"
#include "common/net/ModelFile.hpp"
#include "common/net/NetYaml.hpp"

namespace coral::train {
namespace {

constexpr char kMagic[8] = {'C', 'O', 'R', 'A', 'L', 'C', 'K', '1'};

void PutBlob(std::string& out, const std::string& blob) {
    const uint64_t n = blob.size();
    out.append(reinterpret_cast<const char*>(&n), 8);
    out += blob;
}

bool GetBlob(const std::string& in, size_t& pos, size_t end, std::string& blob) {
    uint64_t n = 0;
    if (end - pos < 8) return false;
    std::memcpy(&n, in.data() + pos, 8);
    pos += 8;
    if (end - pos < n) return false;
    blob.assign(in.data() + pos, n);
    pos += n;
    return true;
}

template <typename T>
void Put(std::string& s, const T& v) {
    s.append(reinterpret_cast<const char*>(&v), sizeof(T));
}
template <typename T>
bool Get(const std::string& s, size_t& pos, T& v) {
    if (s.size() - pos < sizeof(T)) return false;
    std::memcpy(&v, s.data() + pos, sizeof(T));
    pos += sizeof(T);
    return true;
}

std::string EncodeState(const TrainState& st) {
    std::string s;
    Put(s, st.epochs_done);
    Put(s, st.initial_recall_at_1);
    Put(s, st.best_recall_at_1);
    Put(s, st.best_epoch);
    Put(s, st.train_seconds);
    Put<uint32_t>(s, static_cast<uint32_t>(st.history.size()));
    for (const auto& r : st.history) {
        Put(s, r.epoch);
        Put(s, r.loss);
        Put(s, r.seconds);
        Put(s, r.val_recall_at_1);
        Put(s, r.tuples);
        Put<uint8_t>(s, r.hard_negatives ? 1 : 0);
    }
    return s;
}

bool DecodeState(const std::string& s, TrainState& st) {
    size_t pos = 0;
    uint32_t n = 0;
    if (!Get(s, pos, st.epochs_done) || !Get(s, pos, st.initial_recall_at_1) ||
        !Get(s, pos, st.best_recall_at_1) || !Get(s, pos, st.best_epoch) ||
        !Get(s, pos, st.train_seconds) || !Get(s, pos, n))
        return false;
    st.history.resize(n);
    for (auto& r : st.history) {
        uint8_t hard = 0;
        if (!Get(s, pos, r.epoch) || !Get(s, pos, r.loss) || !Get(s, pos, r.seconds) ||
            !Get(s, pos, r.val_recall_at_1) || !Get(s, pos, r.tuples) || !Get(s, pos, hard))
            return false;
        r.hard_negatives = hard != 0;
    }
    return pos == s.size();
}

}  // namespace

Status SaveCheckpoint(const std::string& path, Trainer& trainer, const TrainState& state) {
    ModelInfo info = net::MakeModelInfo(trainer.net()->config);
    info.notes = "checkpoint";
    std::ostringstream opt;
    torch::serialize::OutputArchive archive;
    trainer.optimizer().save(archive);
    archive.save_to(opt);
    std::string bytes(kMagic, 8);
    PutBlob(bytes, net::EncodeModel(trainer.net(), info));
    PutBlob(bytes, opt.str());
    PutBlob(bytes, EncodeState(state));
    const uint64_t sum = net::Fnv1a64(bytes.data(), bytes.size());
    bytes.append(reinterpret_cast<const char*>(&sum), 8);
    return WriteFileAtomically(path, bytes.data(), bytes.size());
}

namespace {
bool SameModelConfig(const net::LoadedModel& loaded, Trainer& trainer) {
    return NetConfigToYamlText(loaded.net->config) == NetConfigToYamlText(trainer.net()->config);
}

// The same weights up to structural_turns (it adds none, so a model may start from one with
// another count: the rotation-pooled default starts from the plain same-direction model), and
// with `same_variant` false also up to the fusion variant.
bool SameWeightsConfig(const net::LoadedModel& loaded, Trainer& trainer, bool same_variant) {
    NetConfig a = loaded.net->config, b = trainer.net()->config;
    a.structural_turns = b.structural_turns = 1;
    if (!same_variant) a.variant = b.variant;
    return NetConfigToYamlText(a) == NetConfigToYamlText(b);
}

// Copies every parameter and buffer of the trainer's network that the loaded one has under the
// same name and shape; returns {copied, total} over the trainer's tensors.
std::pair<size_t, size_t> CopyMatchingWeights(const net::LoadedModel& loaded, Trainer& trainer) {
    torch::NoGradGuard no_grad;
    size_t copied = 0, total = 0;
    auto take = [&](const torch::OrderedDict<std::string, torch::Tensor>& src,
                    const torch::OrderedDict<std::string, torch::Tensor>& dst) {
        for (const auto& d : dst) {
            ++total;
            const torch::Tensor* s = src.find(d.key());
            if (s == nullptr || !s->sizes().equals(d.value().sizes())) continue;
            d.value().copy_(*s);
            ++copied;
        }
    };
    take(loaded.net->named_parameters(true), trainer.net()->named_parameters(true));
    take(loaded.net->named_buffers(true), trainer.net()->named_buffers(true));
    return {copied, total};
}
}  // namespace

Result<InitialWeights> LoadInitialWeights(const std::string& model_path, Trainer& trainer) {
    Result<net::LoadedModel> loaded = net::LoadModelFile(model_path);
    if (!loaded.ok()) return loaded.status();
    const bool same_variant = loaded->net->config.variant == trainer.net()->config.variant;
    if (!SameWeightsConfig(*loaded, trainer, same_variant))
        return Status::BadInput("--init: " + model_path +
                                " has a different model config (model: and the elevation window "
                                "must match the training config; only structural_turns and the "
                                "variant may differ)");
    // Another variant (e.g. the vis-only baseline from the fused model): the streams it shares.
    const auto [copied, total] = CopyMatchingWeights(*loaded, trainer);
    if (same_variant && copied != total)
        return Status::BadInput("--init: " + model_path + " lacks weights of its own config");
    if (copied == 0)
        return Status::BadInput("--init: " + model_path + " (variant " +
                                std::string(ToString(loaded->net->config.variant)) +
                                ") shares no weights with this variant");
    return InitialWeights{copied, total};
}

Status LoadCheckpoint(const std::string& path, Trainer& trainer, TrainState& state) {
    Result<std::string> read = ReadFileToString(path, net::kMaxModelBytes);
    if (!read.ok()) return read.status();
    const std::string& bytes = read.value();
    if (bytes.size() < 16 || std::memcmp(bytes.data(), kMagic, 8) != 0)
        return Status::BadInput(path + " is not a CORAL training checkpoint");
    uint64_t sum = 0;
    std::memcpy(&sum, bytes.data() + bytes.size() - 8, 8);
    if (net::Fnv1a64(bytes.data(), bytes.size() - 8) != sum)
        return Status::BadInput(path + " is truncated or corrupt (checksum mismatch)");
    size_t pos = 8;
    const size_t end = bytes.size() - 8;
    std::string model, opt, st;
    if (!GetBlob(bytes, pos, end, model) || !GetBlob(bytes, pos, end, opt) ||
        !GetBlob(bytes, pos, end, st) || pos != end)
        return Status::BadInput(path + ": malformed checkpoint sections");
    Result<net::LoadedModel> loaded = net::DecodeModel(model, path);
    if (!loaded.ok()) return loaded.status();
    if (!SameModelConfig(*loaded, trainer))
        return Status::BadInput(
            path +
            " was made with a different model config; start without --resume or use its config");
    CopyMatchingWeights(*loaded, trainer);  // the same config: every tensor
    try {
        std::istringstream in(opt);
        torch::serialize::InputArchive archive;
        archive.load_from(in);
        trainer.optimizer().load(archive);
    } catch (const std::exception& e) {
        return Status::BadInput(path + ": optimiser state does not load: " + e.what());
    }
    if (!DecodeState(st, state)) return Status::BadInput(path + ": malformed trainer state");
    return Status::Ok();
}

}  // namespace coral::train
