#include "common/core/Blas.hpp"

#include <dlfcn.h>
#include <link.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

namespace coral {
namespace {

int CollectBlas(struct dl_phdr_info* info, size_t, void* data) {
    auto* out = static_cast<std::string*>(data);
    if (!info->dlpi_name || !*info->dlpi_name) return 0;
    const std::string path = info->dlpi_name;
    const std::string file = std::filesystem::path(path).filename().string();
    if (file.rfind("libblas.so", 0) == 0 || file.rfind("libopenblas", 0) == 0) {
        std::error_code ec;
        auto resolved = std::filesystem::canonical(path, ec);
        *out = ec ? path : resolved.string();
        return file.rfind("libopenblas", 0) == 0 ? 1 : 0;  // an explicit OpenBLAS wins
    }
    return 0;
}

}  // namespace

std::string LoadedBlasLibrary() {
    std::string found;
    dl_iterate_phdr(CollectBlas, &found);
    return found;
}

bool WarnIfNotOpenBlas() {
    const std::string blas = LoadedBlasLibrary();
    if (blas.find("openblas") != std::string::npos) return true;
    std::fprintf(stderr,
                 "\n**********************************************************************\n"
                 "WARNING: BLAS is not OpenBLAS (%s).\n"
                 "libtorch will run convolutions up to 30x slower. Install it with:\n"
                 "    apt-get install libopenblas0-pthread\n"
                 "**********************************************************************\n\n",
                 blas.empty() ? "no BLAS library loaded" : blas.c_str());
    return false;
}

namespace {
template <typename Fn>
Fn BlasSymbol(const char* name) {
    // The process's global scope: libtorch pulled the BLAS in, so its symbols are there.
    return reinterpret_cast<Fn>(dlsym(RTLD_DEFAULT, name));
}
}  // namespace

bool SetBlasThreads(int n) {
    using SetFn = void (*)(int);
    static const SetFn set = BlasSymbol<SetFn>("openblas_set_num_threads");
    if (!set || n < 1) return false;
    set(n);
    return true;
}

int BlasThreads() {
    using GetFn = int (*)();
    static const GetFn get = BlasSymbol<GetFn>("openblas_get_num_threads");
    return get ? get() : 0;
}

}  // namespace coral
