#include "common/net/Precision.hpp"

#include <memory>
#include <vector>

#include "common/net/BenchInput.hpp"
#include "common/net/Int8Linear.hpp"
#include "common/net/onednn/OnednnLinear.hpp"

namespace coral::net {

bool CpuHasAvx512Bf16() {
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
    // Also checks that the OS saves the AVX-512 state (XCR0).
    return __builtin_cpu_supports("avx512bf16");
#else
    return false;
#endif
}

namespace {

// The MLP's linear layers, each with the ReLU that follows it: on int8 weights (Int8Linear) with
// `int8` where the layer's inputs fit it, else on oneDNN in bf16; empty for an MLP of other
// layers.
std::vector<std::shared_ptr<const InferenceLinear>> LowPrecisionMlp(torch::nn::SequentialImpl& mlp,
                                                                    bool int8) {
    std::vector<std::shared_ptr<const InferenceLinear>> layers;
    const auto children = mlp.children();
    for (size_t i = 0; i < children.size(); ++i) {
        auto* linear = children[i]->as<torch::nn::LinearImpl>();
        if (!linear) {
            const bool after_linear = i > 0 && children[i - 1]->as<torch::nn::LinearImpl>();
            if (children[i]->as<torch::nn::ReLUImpl>() && after_linear) continue;  // fused
            return {};
        }
        const bool relu =
            i + 1 < children.size() && children[i + 1]->as<torch::nn::ReLUImpl>() != nullptr;
        const torch::Tensor bias = linear->options.bias() ? linear->bias : torch::Tensor();
        if (int8 && linear->weight.size(1) <= Int8Linear::kMaxInputs)
            layers.push_back(std::make_shared<const Int8Linear>(linear->weight, bias, relu));
        else
            layers.push_back(std::make_shared<const OnednnLinear>(linear->weight, bias, relu));
    }
    return layers;
}

}  // namespace

bool CpuHasAvx512Vnni() {
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
    return __builtin_cpu_supports("avx512vnni");
#else
    return false;
#endif
}

Status SetPrecision(CoralVladImpl& net, const std::string& precision, bool channels_last,
                    bool onednn) {
    if (precision != "fp32" && precision != "bf16" && precision != "int8")
        return Status::BadInput("model precision must be fp32, bf16 or int8, not '" + precision +
                                "'");
    if (net.is_training()) return Status::BadInput("model precision needs eval mode");
    if (precision != "fp32" && !CpuHasAvx512Bf16())
        return Status::BadInput(
            "model precision " + precision +
            " needs a CPU with AVX512-BF16 (cpuinfo flag avx512_bf16); this one has none and "
            "would emulate it slower than fp32: use fp32");
    const bool int8 = precision == "int8";
    if (int8 && !CpuHasAvx512Vnni())
        return Status::BadInput(
            "model precision int8 needs a CPU with AVX512-VNNI (cpuinfo flag avx512_vnni); this "
            "one has none: use bf16 or fp32");
    if (int8 && !(channels_last && onednn))
        return Status::BadInput("model precision int8 runs on oneDNN's NHWC convolutions only");
    const torch::ScalarType dtype = precision == "fp32" ? torch::kFloat : torch::kBFloat16;
    try {
        ConvertFoldedConvs(net, dtype, channels_last, onednn, int8);
    } catch (const std::exception& e) {
        return Status::BadInput(std::string("model precision ") + precision + ": " + e.what());
    }
    net.streams.dtype = dtype;
    net.streams.channels_last = channels_last;
    net.low_mlp.clear();
    if (dtype != torch::kFloat && onednn) net.low_mlp = LowPrecisionMlp(*net.mlp, int8);
    return Status::Ok();
}

double MinRowCosine(const torch::Tensor& a, const torch::Tensor& b) {
    namespace F = torch::nn::functional;
    const torch::Tensor cos = F::cosine_similarity(a.to(torch::kDouble), b.to(torch::kDouble),
                                                   F::CosineSimilarityFuncOptions().dim(1));
    return cos.min().item<double>();
}

double PrecisionAgreement(CoralVladImpl& net) {
    const StreamFormat format = net.streams;
    if (format.dtype == torch::kFloat) return 1.0;
    c10::InferenceMode guard;
    const NetInput input = RandomInput(net.config, 4, /*seed=*/15);
    const torch::Tensor low = net.forward(input);
    // The fp32 fold and MLP are kept beside the low-precision ones.
    net.streams = StreamFormat{};
    std::vector<std::shared_ptr<const InferenceLinear>> low_mlp;
    low_mlp.swap(net.low_mlp);
    torch::Tensor full;
    try {
        full = net.forward(input);
    } catch (...) {
        net.streams = format;
        net.low_mlp.swap(low_mlp);
        throw;
    }
    net.streams = format;
    net.low_mlp.swap(low_mlp);
    return MinRowCosine(low, full);
}

}  // namespace coral::net
