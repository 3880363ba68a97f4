#pragma once
// The worker pool answering recognise requests: a bounded queue (full = OVERLOADED reply) and
// workers that each pop up to max_batch requests, build their observations, embed them in one
// network call and search the current map. Every request gets exactly one reply.
#include <atomic>
#include <functional>
#include <memory>
#include <thread>
#include <vector>

#include "common/net/DescriptorModel.hpp"
#include "server/BoundedQueue.hpp"
#include "server/Jobs.hpp"
#include "server/MapManager.hpp"
#include "server/SessionTable.hpp"

namespace coral::server {

struct RecognizerConfig {
    int worker_threads = 1;
    int max_batch = 4;
    int capacity = 32;
    int sync_wait_ms = 500;
};

class Recognizer {
  public:
    using ReplyFn = std::function<void(const RecognizeJob&, const RecognizeOutcome&)>;

    Recognizer(const RecognizerConfig& config, std::shared_ptr<const DescriptorModel> model,
               SessionTable& sessions, MapManager& maps, ReplyFn reply);
    ~Recognizer();

    // Queues the job, or answers it at once with OVERLOADED when the queue is full.
    void Submit(RecognizeJob job);
    // Stops the workers; queued jobs are answered with INTERNAL ("server is shutting down").
    void Stop();
    size_t depth() const { return queue_.size(); }
    size_t capacity() const { return queue_.capacity(); }

  private:
    void Work();
    void Serve(std::vector<RecognizeJob>& batch);
    void Answer(const RecognizeJob& job, RecognizeOutcome outcome);

    const RecognizerConfig config_;
    std::shared_ptr<const DescriptorModel> model_;
    SessionTable& sessions_;
    MapManager& maps_;
    ReplyFn reply_;
    BoundedQueue<RecognizeJob> queue_;
    std::vector<std::thread> workers_;
    std::atomic<bool> stopped_{false};
};

// (confidence 0..1, accepted) of a match with the model's calibration (common/eval OpenSet:
// a fitted logistic, accepted = distance <= accept_distance); uncalibrated models give
// confidence 0, never accepted.
std::pair<float, bool> Calibrate(const ModelInfo& info, float distance);

}  // namespace coral::server
