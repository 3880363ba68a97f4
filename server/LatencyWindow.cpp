#include "server/LatencyWindow.hpp"

#include <algorithm>
#include <cmath>

namespace coral::server {
namespace {

int64_t WholeSeconds(LatencyClock::time_point t) {
    return std::chrono::duration_cast<std::chrono::seconds>(t.time_since_epoch()).count();
}

}  // namespace

float Percentile(std::vector<float> values, double q) {
    if (values.empty()) return 0.f;
    std::sort(values.begin(), values.end());
    const double rank = std::ceil(q * static_cast<double>(values.size()));
    const size_t index = static_cast<size_t>(std::clamp(rank, 1.0, double(values.size()))) - 1;
    return values[index];
}

LatencyWindow::LatencyWindow(double window_s, size_t capacity)
    : window_(window_s),
      ring_(std::max<size_t>(1, capacity)),
      seconds_(static_cast<size_t>(std::ceil(std::max(1.0, window_s))) + 1) {}

void LatencyWindow::Add(float ms, LatencyClock::time_point at) {
    std::lock_guard<std::mutex> lock(mutex_);
    ring_[next_] = {at, ms};
    next_ = (next_ + 1) % ring_.size();
    size_ = std::min(size_ + 1, ring_.size());
    const int64_t sec = WholeSeconds(at);
    Second& bucket = seconds_[static_cast<size_t>(sec) % seconds_.size()];
    if (bucket.second != sec) bucket = {sec, 0};
    ++bucket.count;
}

LatencySummary LatencyWindow::Summary(LatencyClock::time_point now) const {
    std::vector<float> values;
    LatencySummary out;
    {
        std::lock_guard<std::mutex> lock(mutex_);
        values.reserve(size_);
        for (size_t i = 0; i < size_; ++i) {
            const Sample& s = ring_[(next_ + ring_.size() - 1 - i) % ring_.size()];  // newest first
            if (now - s.at > window_) break;
            values.push_back(s.ms);
        }
        // The count at one-second resolution: the buckets of the window's whole seconds.
        const int64_t newest = WholeSeconds(now);
        const int64_t oldest = newest - static_cast<int64_t>(seconds_.size()) + 2;
        uint64_t count = 0;
        for (const Second& b : seconds_)
            if (b.second >= oldest && b.second <= newest) count += b.count;
        out.count = static_cast<uint32_t>(std::min<uint64_t>(count, UINT32_MAX));
        out.count = std::max<uint32_t>(out.count, static_cast<uint32_t>(values.size()));
    }
    if (values.empty()) return out;
    out.p50_ms = Percentile(values, 0.50);
    out.p90_ms = Percentile(values, 0.90);
    out.p99_ms = Percentile(values, 0.99);
    out.max_ms = *std::max_element(values.begin(), values.end());
    return out;
}

size_t LatencyWindow::stored() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return size_;
}

}  // namespace coral::server
