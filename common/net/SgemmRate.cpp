#include "common/net/SgemmRate.hpp"

#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cstdio>

#include "common/core/Blas.hpp"

namespace coral::net {

SgemmRate MeasureSgemm(int threads, int n) {
    const int previous = at::get_num_threads(), previous_blas = BlasThreads();
    at::set_num_threads(std::max(1, threads));
    SetBlasThreads(std::max(1, threads));  // torch::mm runs in OpenBLAS's own pool
    c10::InferenceMode guard;
    const torch::Tensor a = torch::rand({n, n}), b = torch::rand({n, n});
    torch::Tensor c = torch::mm(a, b);  // warm-up (and the BLAS's thread start)
    double best = 1e30;
    for (int i = 0; i < 3; ++i) {
        const auto start = std::chrono::steady_clock::now();
        c = torch::mm(a, b);
        best = std::min(
            best, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    }
    SgemmRate r;
    r.n = n;
    r.threads = at::get_num_threads();
    r.gflops = 2.0 * n * n * static_cast<double>(n) / best / 1e9;
    at::set_num_threads(previous);
    if (previous_blas > 0) SetBlasThreads(previous_blas);
    return r;
}

std::string SgemmLine(const SgemmRate& r) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "SGEMM %d^3: %.1f GFLOP/s on %d thread%s (", r.n, r.gflops,
                  r.threads, r.threads == 1 ? "" : "s");
    return buf + LoadedBlasLibrary() + ")";
}

nlohmann::json SgemmJson(const SgemmRate& r) {
    return {{"n", r.n},
            {"threads", r.threads},
            {"gflops_per_s", r.gflops},
            {"blas", LoadedBlasLibrary()}};
}

}  // namespace coral::net
