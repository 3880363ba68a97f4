#pragma once
// libtorch's CPU tensors from a cache of freed blocks instead of fresh memory per forward pass.
//
// glibc serves allocations above its mmap threshold (dynamic, from 128 KiB up to 32 MiB) with a
// fresh mapping that the kernel fills page by page on first touch and unmaps at free, and gives
// the heap's top back above its trim threshold. From batch 3 the lite network's rotation-pooled
// structural stream holds tensors of many MiB, and every forward pass page-faulted through them:
// 12.4 - 13.6 ms per descriptor at batch 3 - 16 in `coral build-map` against 3.8 - 3.9 ms at
// batch 1 - 2 (bench/README.md). Now blocks of at least kMinCachedBytes (malloc would map each
// afresh) go back to a free list when a tensor dies and serve the next request of about their
// size; at most kMaxIdleBytes stay idle, the longest idle going back first. Below that, malloc's
// heap with a fixed mmap threshold of kMinCachedBytes and a trim threshold of kMallocTrimBytes
// (process-wide mallopt), so that smaller tensors are taken again warm from the heap. (A cache
// of every block from 1 MiB made the paper preset at batch 1 0.8x as fast: each size's block,
// last used elsewhere in the network, came back cold from the caches.)
// CORAL_TENSOR_CACHE=off in the environment leaves both libtorch's allocator and malloc alone.
#include <cstddef>
#include <cstdint>

namespace coral::net {

inline constexpr size_t kMinCachedBytes = size_t{32} << 20;  // glibc's largest mmap threshold
inline constexpr size_t kMaxIdleBytes = size_t{1} << 30;
inline constexpr size_t kMallocTrimBytes = size_t{256} << 20;

// Makes the cache libtorch's CPU allocator and sets malloc's thresholds for the rest of the
// process (once; later calls do nothing). Tensors allocated before keep their own deleter, so
// installing it late is safe. The network's constructor calls it.
void UseTensorMemoryCache();

struct TensorMemoryStats {
    uint64_t hits = 0;    // requests served by a cached block
    uint64_t misses = 0;  // cacheable requests that needed a new block
    size_t idle_bytes = 0;
    size_t idle_blocks = 0;
};
TensorMemoryStats GetTensorMemoryStats();

}  // namespace coral::net
