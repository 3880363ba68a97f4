#pragma once
// Admission control of the recognition queue (docs/reliability.md, "Overload"): a request that
// cannot be answered before its deadline is answered OVERLOADED at once, at submission, instead
// of waiting in the queue until after its client has given up. The expected wait comes from the
// requests queued ahead of it, the workers, max_batch and a running mean of the time a worker
// spends on one batch, measured by the workers.
#include <cstddef>
#include <mutex>

#include "common/core/Status.hpp"

namespace coral::server {

// Exponentially weighted mean of the time one batch takes a worker [ms]; 0 (unknown) until the
// first batch is measured. Thread-safe.
class ServiceTimeEstimate {
  public:
    explicit ServiceTimeEstimate(double weight = 0.2) : weight_(weight) {}
    // A measured batch; the first sets the mean, later ones move it by `weight` of the step (a
    // sample above twice the mean counts as twice the mean).
    void Record(double batch_ms);
    // A batch refused whole on the estimate halves it: an estimate left high by a past overload
    // cannot refuse every request for ever (the next batch is served and measured again).
    void Relax();
    double batch_ms() const;

  private:
    const double weight_;
    mutable std::mutex mutex_;
    double mean_ms_ = 0.0;
};

// The recognition queue as a new request finds it.
struct QueueState {
    size_t ahead = 0;      // requests queued before it
    int idle_workers = 0;  // workers waiting for work
    int workers = 1;
    int max_batch = 4;
};

// The expected wait is stretched by this much before it is compared with the deadline.
inline constexpr double kAdmissionMargin = 1.25;

// Expected time from submission to reply [ms], margin not included: one batch of its own, one
// more for each full round of batches ahead of it (workers x max_batch requests), and half a
// batch when no worker is idle (the running batches end on average half-way).
double ExpectedWaitMs(const QueueState& queue, double batch_ms);

// OVERLOADED with the reason ("expected wait 850 ms exceeds the remaining deadline 400 ms ...;
// retry later") when the expected wait times kAdmissionMargin exceeds remaining_ms; OK when it
// does not, when nothing is measured yet, and when the request starts at once (nothing queued,
// a worker idle), so that the estimate is never the only reason to refuse work.
Status AdmitRequest(const QueueState& queue, double batch_ms, double remaining_ms);

// At the worker, just before the work: OVERLOADED when the remaining deadline is shorter than
// one batch (the reply would come after the client gave up); OK otherwise or when unknown.
Status AdmitAtWorker(double batch_ms, double remaining_ms, double queued_ms);

}  // namespace coral::server
