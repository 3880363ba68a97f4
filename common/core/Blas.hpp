#pragma once
#include <string>

namespace coral {

// Path of the BLAS library loaded into this process (resolved through symlinks and Debian
// alternatives), or "" if none is loaded.
std::string LoadedBlasLibrary();

// Warns loudly on stderr when the process's BLAS is not OpenBLAS: libtorch then runs on the
// reference BLAS, up to 30x slower (FACTS.md section 7). Returns true when OpenBLAS is in use.
bool WarnIfNotOpenBlas();

// OpenBLAS's own thread pool (openblas_set_num_threads; false when the BLAS is not OpenBLAS).
// libtorch's intra-op threads do not govern it: with both at 2 on 2 cores they oversubscribe
// the cores and the lite network ran 3x slower than on one thread (bench/README.md), so
// SetTorchThreads keeps OpenBLAS at one thread per caller.
bool SetBlasThreads(int n);
int BlasThreads();  // 0 when unknown

}  // namespace coral
