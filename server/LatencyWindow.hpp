#pragma once
// Latencies of the requests answered in the last window_s seconds, for ServerStatus.
#include <deque>
#include <mutex>

#include "server/Session.hpp"

namespace coral::server {

struct LatencySummary {
    float p50_ms = 0.f, p90_ms = 0.f, p99_ms = 0.f, max_ms = 0.f;
    uint32_t count = 0;
};

// Nearest-rank percentile of unsorted values (copy sorted inside); 0 for none.
float Percentile(std::vector<float> values, double q);

class LatencyWindow {
  public:
    explicit LatencyWindow(double window_s = 60.0)
        : window_(std::chrono::duration<double>(window_s)) {}
    void Add(float ms, SteadyClock::time_point at = SteadyClock::now());
    LatencySummary Summary(SteadyClock::time_point now = SteadyClock::now());

  private:
    const std::chrono::duration<double> window_;
    std::mutex mutex_;
    std::deque<std::pair<SteadyClock::time_point, float>> samples_;
};

}  // namespace coral::server
