#pragma once
// libtorch's CPU tensors from a cache of freed blocks instead of fresh memory per forward pass.
//
// glibc serves allocations above its mmap threshold (at most 32 MiB) with a fresh mapping that
// the kernel fills page by page on first touch and unmaps at free. From batch 3 the lite
// network's rotation-pooled structural stream holds tensors above that, and every forward pass
// then page-faulted through them: 12.5 - 13.6 ms per descriptor at batch 3 - 16 in
// `coral build-map` against 3.8 - 4.1 ms at batch 1 - 2 (bench/README.md). Blocks of at least
// kMinCachedBytes go back to a free list when a tensor dies and serve the next request of about
// their size; the idle ones are capped (kMaxIdleBytes), above which a freed block goes back to
// the system. Smaller blocks are plain aligned malloc, as libtorch's own allocator does.
#include <cstddef>
#include <cstdint>

namespace coral::net {

inline constexpr size_t kMinCachedBytes = size_t{1} << 20;
inline constexpr size_t kMaxIdleBytes = size_t{1} << 30;

// Makes the cache libtorch's CPU allocator for the rest of the process (once; later calls do
// nothing). Tensors allocated before keep their own deleter, so installing it late is safe.
void UseTensorMemoryCache();

struct TensorMemoryStats {
    uint64_t hits = 0;    // requests served by a cached block
    uint64_t misses = 0;  // cacheable requests that needed a new block
    size_t idle_bytes = 0;
    size_t idle_blocks = 0;
};
TensorMemoryStats GetTensorMemoryStats();

}  // namespace coral::net
