#pragma once
// The worker pool answering recognise requests: a bounded queue (full = OVERLOADED reply) and
// workers that each pop up to max_batch requests, build their observations, embed them in one
// network call and search the current map. Every request gets exactly one reply.
//
// A read-your-writes request whose robot's scan / frame is still on the way never blocks a
// worker: it is parked (at most `capacity` of them) and put back in the queue when the ingest
// side reports progress (Wake) or its sync_wait_ms ends. Requests for robots whose data was
// refused are answered at once with the reason.
//
// Admission control (server/Admission.hpp): with `admission` on, a request whose deadline the
// queue ahead of it cannot meet is answered OVERLOADED at submission, and a worker answers
// OVERLOADED instead of computing a request with less time left than one batch takes.
#include <atomic>
#include <condition_variable>
#include <functional>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "common/net/DescriptorModel.hpp"
#include "server/Admission.hpp"
#include "server/BoundedQueue.hpp"
#include "server/Jobs.hpp"
#include "server/MapManager.hpp"
#include "server/PlaceVerifier.hpp"
#include "server/SessionTable.hpp"

namespace coral::server {

struct RecognizerConfig {
    int worker_threads = 1;
    int max_batch = 4;
    int capacity = 32;
    int sync_wait_ms = 500;
    bool admission = true;  // refuse at once what cannot be answered before its deadline
    // A request that waits for its robot's scan while the robot's frame is there already, with
    // nothing else queued: the worker runs the network's camera share (its visual stream) on
    // the frame then, not after the scan lands (DescriptorModel::EncodeCamera).
    bool camera_ahead = true;
    VerifyConfig verify;
    // Run once by each worker before it serves (server/ThreadWarmUp.hpp); empty = none.
    std::function<void()> warm_up;
};

class Recognizer {
  public:
    using ReplyFn = std::function<void(const RecognizeJob&, const RecognizeOutcome&)>;
    // The clock deadlines and service times are measured with (tests pass a manual one).
    using Clock = std::function<SteadyClock::time_point()>;

    Recognizer(const RecognizerConfig& config, std::shared_ptr<const DescriptorModel> model,
               SessionTable& sessions, MapManager& maps, ReplyFn reply, Clock clock = {});
    ~Recognizer();

    // Queues the job, or answers it at once with OVERLOADED when the queue is full or (with
    // admission on) its deadline cannot be met.
    void Submit(RecognizeJob job);
    // Stops the workers; queued jobs are answered with INTERNAL ("server is shutting down").
    void Stop();
    // Something was integrated, refused or dropped: the parked requests are looked at again on
    // the calling thread, and the ready ones queued before it returns.
    void Wake();
    size_t depth() const { return queue_.size(); }
    size_t capacity() const { return queue_.capacity(); }
    int idle_workers() const { return idle_workers_.load(); }
    // Requests waiting for their robots' data (parked, or being looked at again).
    size_t parked() const;
    // The running mean of a batch's service time that admission uses (tests may seed it).
    ServiceTimeEstimate& service_time() { return service_time_; }

  private:
    void Work();
    void Serve(std::vector<RecognizeJob>& batch);
    // RecognizerConfig::camera_ahead. Whether the frame a request needs is there and its camera
    // share was not yet tried; then the share of a request about to be parked, made when the
    // worker popped it `alone` and nothing else is queued.
    bool CameraReady(const RecognizeJob& job, const Session* session) const;
    void EncodeCameraAhead(RecognizeJob& job, const Session* session, bool alone) const;
    void Answer(const RecognizeJob& job, RecognizeOutcome outcome);
    void Park(RecognizeJob& job);
    void ParkLoop();
    // With park_mutex_ held (through lock, released while checking): re-queues the parked jobs
    // whose data is there or whose wait is over, keeps the rest; again while a Wake came
    // meanwhile.
    void RecheckParked(std::unique_lock<std::mutex>& lock);
    // Pending while the wanted data is neither there nor lost; else the status to go on with.
    SyncCheck CheckSync(const RecognizeJob& job, std::shared_ptr<Session>& session) const;

    const RecognizerConfig config_;
    std::shared_ptr<const DescriptorModel> model_;
    SessionTable& sessions_;
    MapManager& maps_;
    ReplyFn reply_;
    Clock now_;
    ServiceTimeEstimate service_time_;
    std::atomic<int> idle_workers_{0};
    BoundedQueue<RecognizeJob> queue_;
    std::vector<std::thread> workers_;
    std::atomic<bool> stopped_{false};

    mutable std::mutex park_mutex_;
    std::condition_variable park_cv_;
    std::vector<RecognizeJob> parked_;
    size_t checking_ = 0;  // parked jobs that checkers (RecheckParked) hold outside the lock
    std::atomic<uint64_t> wake_count_{0};  // Wake calls; changed under park_mutex_
    SteadyClock::time_point park_next_{};  // when the park loop wakes next
    bool woken_ = false;                   // a job was parked with an earlier sync_until
    bool park_stop_ = false;
    std::thread parker_;
};

// (confidence 0..1, accepted) of a match with the model's calibration (common/eval OpenSet:
// a fitted logistic, accepted = distance <= accept_distance); uncalibrated models give
// confidence 0, never accepted.
std::pair<float, bool> Calibrate(const ModelInfo& info, float distance);

}  // namespace coral::server
