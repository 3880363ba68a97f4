#include "server/Admission.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace coral::server {

namespace {

std::string Ms(double ms) { return std::to_string(static_cast<long long>(std::lround(ms))); }

}  // namespace

void ServiceTimeEstimate::Record(double batch_ms) {
    if (!(batch_ms >= 0) || !std::isfinite(batch_ms)) return;
    std::lock_guard<std::mutex> lock(mutex_);
    if (mean_ms_ <= 0) {
        mean_ms_ = batch_ms;
        return;
    }
    // One stall (a page-in, a burst of scans) counts as twice the mean at most, so it does not
    // refuse the requests queued behind it; a lasting slow-down still doubles the mean within
    // four batches.
    mean_ms_ += weight_ * (std::min(batch_ms, 2.0 * mean_ms_) - mean_ms_);
}

void ServiceTimeEstimate::Relax() {
    std::lock_guard<std::mutex> lock(mutex_);
    mean_ms_ *= 0.5;
}

double ServiceTimeEstimate::batch_ms() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return mean_ms_;
}

double ExpectedWaitMs(const QueueState& q, double batch_ms) {
    const size_t per_round =
        static_cast<size_t>(std::max(1, q.workers)) * static_cast<size_t>(std::max(1, q.max_batch));
    const double rounds_ahead = static_cast<double>(q.ahead / per_round);
    const double running = q.idle_workers > 0 ? 0.0 : 0.5;
    return batch_ms * (rounds_ahead + running + 1.0);
}

Status AdmitRequest(const QueueState& q, double batch_ms, double remaining_ms) {
    if (!(batch_ms > 0)) return Status::Ok();
    if (q.ahead == 0 && q.idle_workers > 0) return Status::Ok();
    const double expected = kAdmissionMargin * ExpectedWaitMs(q, batch_ms);
    if (expected <= remaining_ms) return Status::Ok();
    return Status::Overloaded(
        "expected wait " + Ms(expected) + " ms exceeds the remaining deadline " +
        Ms(std::max(0.0, remaining_ms)) + " ms (" + std::to_string(q.ahead) + " queued ahead, " +
        std::to_string(q.workers) + (q.workers == 1 ? " worker" : " workers") + " x batch " +
        std::to_string(q.max_batch) + ", " + Ms(batch_ms) + " ms a batch, " +
        Ms((kAdmissionMargin - 1.0) * 100.0) + "% margin); retry later");
}

Status AdmitAtWorker(double batch_ms, double remaining_ms, double queued_ms) {
    if (!(batch_ms > 0) || remaining_ms >= batch_ms) return Status::Ok();
    return Status::Overloaded("remaining deadline " + Ms(std::max(0.0, remaining_ms)) +
                              " ms is shorter than the expected service time " + Ms(batch_ms) +
                              " ms (after " + Ms(queued_ms) + " ms in the queue); retry later");
}

}  // namespace coral::server
