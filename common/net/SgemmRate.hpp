#pragma once
// The machine's single-precision matrix-multiply rate through the BLAS libtorch uses (a
// 2048 x 2048 x 2048 product by default), printed by every benchmark beside its own figures so
// that they can be read as ratios on a shared, noisy machine (bench/README.md).
#include <nlohmann/json.hpp>
#include <string>

namespace coral::net {

struct SgemmRate {
    int n = 2048;
    int threads = 1;
    double gflops = 0.0;  // best of a few repeats
};

// Measured on `threads` threads of libtorch and of OpenBLAS (whose pool runs the product); the
// previous counts are restored.
SgemmRate MeasureSgemm(int threads, int n = 2048);
std::string SgemmLine(const SgemmRate& r);  // "SGEMM 2048^3: 95.2 GFLOP/s on 1 thread (...)"
nlohmann::json SgemmJson(const SgemmRate& r);

}  // namespace coral::net
