#include "common/net/TensorMemory.hpp"

#include <c10/core/Allocator.h>
#include <c10/core/CPUAllocator.h>

#include <cstdlib>
#include <list>
#include <map>
#include <mutex>
#include <new>

namespace coral::net {
namespace {

// Every block starts with this many bytes holding its whole size; the tensor's data follows,
// aligned as libtorch's own allocator aligns it.
constexpr size_t kAlignment = 64;
constexpr size_t kGranule = size_t{64} << 10;  // cached sizes are rounded up to this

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
    static size_t& SizeOf(void* data) {
        return *reinterpret_cast<size_t*>(static_cast<char*>(data) - kAlignment);
    }

    static void* NewBlock(size_t total) {
        void* base = nullptr;
        if (posix_memalign(&base, kAlignment, total) != 0) throw std::bad_alloc();
        *static_cast<size_t*>(base) = total;
        return static_cast<char*>(base) + kAlignment;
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
                std::free(static_cast<char*>(oldest) - kAlignment);
            }
            cache.order_.push_back(data);
            cache.by_size_.emplace(total, std::prev(cache.order_.end()));
            cache.stats_.idle_bytes += total;
            return;
        }
        std::free(static_cast<char*>(data) - kAlignment);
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
    static std::once_flag once;
    std::call_once(once, [] { c10::SetCPUAllocator(&TensorMemoryCache::Instance(), 1); });
}

TensorMemoryStats GetTensorMemoryStats() { return TensorMemoryCache::Instance().Stats(); }

}  // namespace coral::net
