#pragma once
// Latencies of the requests served in the last window_s seconds, for ServerStatus. Bounded
// whatever the request rate: percentiles come from the newest `capacity` samples inside the
// window (a ring buffer), the count from per-second buckets; Add is O(1) and Summary copies at
// most `capacity` values under the lock and sorts them outside it.
#include <chrono>
#include <mutex>
#include <vector>

namespace coral::server {

using LatencyClock = std::chrono::steady_clock;

struct LatencySummary {
    float p50_ms = 0.f, p90_ms = 0.f, p99_ms = 0.f, max_ms = 0.f;
    uint32_t count = 0;  // samples added in the window (all of them, not only those kept)
};

// Nearest-rank percentile of unsorted values (copy sorted inside); 0 for none.
float Percentile(std::vector<float> values, double q);

class LatencyWindow {
  public:
    explicit LatencyWindow(double window_s = 60.0, size_t capacity = 4096);
    void Add(float ms, LatencyClock::time_point at = LatencyClock::now());
    LatencySummary Summary(LatencyClock::time_point now = LatencyClock::now()) const;
    size_t stored() const;  // samples held (at most capacity)

  private:
    struct Sample {
        LatencyClock::time_point at;
        float ms = 0.f;
    };
    struct Second {
        int64_t second = -1;  // whole seconds since the clock's epoch
        uint32_t count = 0;
    };
    const std::chrono::duration<double> window_;
    mutable std::mutex mutex_;
    std::vector<Sample> ring_;  // capacity slots, next_ is the oldest once full
    size_t next_ = 0, size_ = 0;
    std::vector<Second> seconds_;  // one bucket per second of the window (+1)
};

}  // namespace coral::server
