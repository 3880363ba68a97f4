#include "common/net/Precision.hpp"

#include "common/net/BenchInput.hpp"

namespace coral::net {

bool CpuHasAvx512Bf16() {
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
    // Also checks that the OS saves the AVX-512 state (XCR0).
    return __builtin_cpu_supports("avx512bf16");
#else
    return false;
#endif
}

Status SetPrecision(CoralVladImpl& net, const std::string& precision, bool channels_last,
                    bool onednn) {
    if (precision != "fp32" && precision != "bf16")
        return Status::BadInput("model precision must be fp32 or bf16, not '" + precision + "'");
    if (net.is_training()) return Status::BadInput("model precision needs eval mode");
    if (precision == "bf16" && !CpuHasAvx512Bf16())
        return Status::BadInput(
            "model precision bf16 needs a CPU with AVX512-BF16 (cpuinfo flag avx512_bf16); this "
            "one has none and would emulate it slower than fp32: use fp32");
    const torch::ScalarType dtype = precision == "bf16" ? torch::kBFloat16 : torch::kFloat;
    try {
        ConvertFoldedConvs(net, dtype, channels_last, onednn);
    } catch (const std::exception& e) {
        return Status::BadInput(std::string("model precision ") + precision + ": " + e.what());
    }
    net.streams.dtype = dtype;
    net.streams.channels_last = channels_last;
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
    net.streams = StreamFormat{};  // the fp32 fold is kept beside the low-precision one
    torch::Tensor full;
    try {
        full = net.forward(input);
    } catch (...) {
        net.streams = format;
        throw;
    }
    net.streams = format;
    return MinRowCosine(low, full);
}

}  // namespace coral::net
