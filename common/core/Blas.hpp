#pragma once
#include <string>

namespace coral {

// Path of the BLAS library loaded into this process (resolved through symlinks and Debian
// alternatives), or "" if none is loaded.
std::string LoadedBlasLibrary();

// Warns loudly on stderr when the process's BLAS is not OpenBLAS: libtorch then runs on the
// reference BLAS, up to 30x slower (FACTS.md section 7). Returns true when OpenBLAS is in use.
bool WarnIfNotOpenBlas();

}  // namespace coral
