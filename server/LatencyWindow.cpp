#include "server/LatencyWindow.hpp"

#include <algorithm>
#include <cmath>

namespace coral::server {

float Percentile(std::vector<float> values, double q) {
    if (values.empty()) return 0.f;
    std::sort(values.begin(), values.end());
    const double rank = std::ceil(q * static_cast<double>(values.size()));
    const size_t index = static_cast<size_t>(std::clamp(rank, 1.0, double(values.size()))) - 1;
    return values[index];
}

void LatencyWindow::Add(float ms, SteadyClock::time_point at) {
    std::lock_guard<std::mutex> lock(mutex_);
    samples_.emplace_back(at, ms);
}

LatencySummary LatencyWindow::Summary(SteadyClock::time_point now) {
    std::lock_guard<std::mutex> lock(mutex_);
    while (!samples_.empty() && now - samples_.front().first > window_) samples_.pop_front();
    std::vector<float> values;
    values.reserve(samples_.size());
    for (const auto& s : samples_) values.push_back(s.second);
    LatencySummary out;
    out.count = static_cast<uint32_t>(values.size());
    if (values.empty()) return out;
    out.p50_ms = Percentile(values, 0.50);
    out.p90_ms = Percentile(values, 0.90);
    out.p99_ms = Percentile(values, 0.99);
    out.max_ms = *std::max_element(values.begin(), values.end());
    return out;
}

}  // namespace coral::server
