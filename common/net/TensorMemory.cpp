#include "common/net/TensorMemory.hpp"

#include <c10/core/Allocator.h>
#include <c10/core/CPUAllocator.h>

#include <malloc.h>

#include <cstdlib>
#include <list>
#include <map>
#include <mutex>
#include <new>
#include <string>

namespace coral::net {
namespace {

// A block's data is aligned as libtorch's own allocator aligns it, with the block's size and
// allocation in the 64 bytes before it.
constexpr size_t kAlignment = 64;
constexpr size_t kGranule = size_t{64} << 10;  // cached sizes are rounded up to this

struct Header {
    size_t size;  // what the block serves: data + size - kAlignment is its end
    void* allocation;
};

class TensorMemoryCache final : public c10::Allocator {
  public:
    c10::DataPtr allocate(size_t n) const override {
        if (n == 0) return {nullptr, nullptr, &Release, c10::Device(c10::DeviceType::CPU)};
        void* data = Take(n);
        return {data, data, &Release, c10::Device(c10::DeviceType::CPU)};
    }
    c10::DeleterFnPtr raw_deleter() const override { return &Release; }

    static TensorMemoryCache& Instance() {
        static TensorMemoryCache* cache = new TensorMemoryCache;  // outlives static tensors
        return *cache;
    }

    TensorMemoryStats Stats() const {
        std::lock_guard<std::mutex> lock(mutex_);
        TensorMemoryStats s = stats_;
        s.idle_blocks = by_size_.size();
        return s;
    }

  private:
    static Header& HeaderOf(void* data) {
        return *reinterpret_cast<Header*>(static_cast<char*>(data) - kAlignment);
    }
    static size_t SizeOf(void* data) { return HeaderOf(data).size; }
    static void FreeBlock(void* data) { std::free(HeaderOf(data).allocation); }

    // A block serving `size` bytes (its header and the tensor's data).
    static void* NewBlock(size_t size) {
        void* base = nullptr;
        if (posix_memalign(&base, kAlignment, size) != 0) throw std::bad_alloc();
        void* data = static_cast<char*>(base) + kAlignment;
        HeaderOf(data) = {size, base};
        return data;
    }

    void* Take(size_t n) const {
        const size_t need = n + kAlignment;
        if (need < kMinCachedBytes) return NewBlock(need);
        const size_t rounded = (need + kGranule - 1) / kGranule * kGranule;
        {
            std::lock_guard<std::mutex> lock(mutex_);
            // The smallest idle block that fits, if it wastes at most a quarter of itself; of
            // equal ones the latest freed (the warmest in the caches).
            auto it = by_size_.lower_bound(rounded);
            if (it != by_size_.end()) it = std::prev(by_size_.upper_bound(it->first));
            if (it != by_size_.end() && it->first - rounded <= it->first / 4) {
                void* data = *it->second;
                Forget(it);
                ++stats_.hits;
                return data;
            }
            ++stats_.misses;
        }
        return NewBlock(rounded);
    }

    static void Release(void* data) {
        if (!data) return;
        const size_t total = SizeOf(data);
        if (total >= kMinCachedBytes && total <= kMaxIdleBytes) {
            TensorMemoryCache& cache = Instance();
            std::lock_guard<std::mutex> lock(cache.mutex_);
            // Room is made by giving back the blocks that have been idle longest.
            while (cache.stats_.idle_bytes + total > kMaxIdleBytes) {
                void* oldest = cache.order_.front();
                auto range = cache.by_size_.equal_range(SizeOf(oldest));
                for (auto it = range.first; it != range.second; ++it)
                    if (*it->second == oldest) {
                        cache.Forget(it);
                        break;
                    }
                FreeBlock(oldest);
            }
            cache.order_.push_back(data);
            cache.by_size_.emplace(total, std::prev(cache.order_.end()));
            cache.stats_.idle_bytes += total;
            return;
        }
        FreeBlock(data);
    }

    // Takes an idle block out of the cache (under the lock).
    void Forget(std::multimap<size_t, std::list<void*>::iterator>::iterator it) const {
        stats_.idle_bytes -= it->first;
        order_.erase(it->second);
        by_size_.erase(it);
    }

    mutable std::mutex mutex_;
    mutable std::list<void*> order_;  // idle blocks, longest idle first
    mutable std::multimap<size_t, std::list<void*>::iterator> by_size_;  // block size -> order_
    mutable TensorMemoryStats stats_;
};

}  // namespace

void UseTensorMemoryCache() {
    if (const char* env = std::getenv("CORAL_TENSOR_CACHE"); env && std::string(env) == "off")
        return;  // libtorch's allocator and malloc's defaults, for comparison
    static std::once_flag once;
    std::call_once(once, [] {
        // Below the cache's blocks, malloc's heap: a fixed threshold (no longer the dynamic one
        // that starts at 128 KiB) and a heap top kept up to kMallocTrimBytes, so that freed
        // tensors are taken again warm instead of being unmapped and faulted in afresh.
        mallopt(M_MMAP_THRESHOLD, static_cast<int>(kMinCachedBytes));
        mallopt(M_TRIM_THRESHOLD, static_cast<int>(kMallocTrimBytes));
        c10::SetCPUAllocator(&TensorMemoryCache::Instance(), 1);
    });
}

TensorMemoryStats GetTensorMemoryStats() { return TensorMemoryCache::Instance().Stats(); }

}  // namespace coral::net
