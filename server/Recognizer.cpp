#include "server/Recognizer.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>

#include "common/eval/OpenSet.hpp"

namespace coral::server {

namespace {

float MsSince(SteadyClock::time_point start, SteadyClock::time_point end = SteadyClock::now()) {
    return std::chrono::duration<float, std::milli>(end - start).count();
}

}  // namespace

std::pair<float, bool> Calibrate(const ModelInfo& info, float distance) {
    if (info.accept_distance <= 0.0) return {0.f, false};
    const double confidence =
        MatchConfidence(distance, info.confidence_centre, info.confidence_scale);
    return {static_cast<float>(confidence), distance <= info.accept_distance};
}

Recognizer::Recognizer(const RecognizerConfig& config, std::shared_ptr<const DescriptorModel> model,
                       SessionTable& sessions, MapManager& maps, ReplyFn reply)
    : config_(config),
      model_(std::move(model)),
      sessions_(sessions),
      maps_(maps),
      reply_(std::move(reply)),
      queue_(static_cast<size_t>(std::max(1, config.capacity))) {
    for (int i = 0; i < std::max(1, config.worker_threads); ++i)
        workers_.emplace_back([this] { Work(); });
}

Recognizer::~Recognizer() { Stop(); }

void Recognizer::Submit(RecognizeJob job) {
    if (queue_.TryPush(job)) return;
    RecognizeOutcome outcome;
    outcome.status =
        stopped_ ? Status::Internal("server is shutting down")
                 : Status::Overloaded("request queue is full (" +
                                      std::to_string(queue_.capacity()) + " waiting); retry later");
    Answer(job, std::move(outcome));
}

void Recognizer::Stop() {
    if (stopped_.exchange(true)) return;
    for (auto& job : queue_.Close()) {
        RecognizeOutcome outcome;
        outcome.status = Status::Internal("server is shutting down");
        Answer(job, std::move(outcome));
    }
    for (auto& worker : workers_) worker.join();
}

void Recognizer::Answer(const RecognizeJob& job, RecognizeOutcome outcome) {
    outcome.timing.total_ms = MsSince(job.received);
    reply_(job, outcome);
}

void Recognizer::Work() {
    for (;;) {
        std::vector<RecognizeJob> batch =
            queue_.PopBatch(static_cast<size_t>(std::max(1, config_.max_batch)));
        if (batch.empty()) return;  // closed
        try {
            Serve(batch);
        } catch (const std::exception& e) {
            // Serve answers every job before it can throw past the network call; this is the
            // last guard so that no request goes unanswered.
            spdlog::error("recognition batch failed: {}", e.what());
            for (auto& job : batch) {
                if (!job.answered)
                    Answer(job, {Status::Internal(std::string("unexpected error: ") + e.what()),
                                 {},
                                 0,
                                 {}});
            }
        }
    }
}

void Recognizer::Serve(std::vector<RecognizeJob>& batch) {
    const auto popped = SteadyClock::now();
    struct Pending {
        RecognizeJob* job;
        PlaceObservation observation;
        TimingBreakdown timing;
    };
    std::vector<Pending> ready;
    auto map = maps_.Current();
    for (auto& job : batch) {
        TimingBreakdown timing;
        timing.queue_ms = MsSince(job.received, popped);
        auto fail = [&](Status status) {
            Answer(job, {std::move(status), {}, map ? map->version : 0, timing});
            job.answered = true;
        };
        if (SteadyClock::now() > job.deadline) {
            fail(Status::Timeout("deadline passed after " + std::to_string(int(timing.queue_ms)) +
                                 " ms in the queue, before work started"));
            continue;
        }
        // Read-your-writes: the robot's own scan (even its first, creating the session) may
        // still be in flight on the scan topic; wait for it at most sync_wait_ms.
        const bool sync = job.min_scan_stamp > 0 || job.min_camera_stamp > 0;
        const auto until = std::min(
            job.deadline, SteadyClock::now() + std::chrono::milliseconds(config_.sync_wait_ms));
        auto session =
            sync ? sessions_.WaitFind(job.robot_id, until) : sessions_.Find(job.robot_id);
        if (!session) {
            fail(Status::NotReady("no scans from robot '" + job.robot_id + "' yet"));
            continue;
        }
        if (sync && !session->WaitFor(job.min_scan_stamp, job.min_camera_stamp, until)) {
            const SessionStats stats = session->stats();
            fail(Status::NotReady(
                "robot '" + job.robot_id + "': scan " + std::to_string(job.min_scan_stamp) +
                " / camera " + std::to_string(job.min_camera_stamp) +
                " ns not received in time (latest " + std::to_string(stats.last_scan_stamp) +
                " / " + std::to_string(stats.last_camera_stamp) + ")"));
            continue;
        }
        if (!map || map->map.places.empty()) {
            fail(
                Status::NoMap(map ? "the loaded map has no places" : "no reference map is loaded"));
            continue;
        }
        const auto build_start = SteadyClock::now();
        Result<PlaceObservation> observation = session->Build();
        timing.elevation_ms = MsSince(build_start);
        if (!observation.ok()) {
            fail(observation.status());
            continue;
        }
        ready.push_back({&job, std::move(observation).value(), timing});
    }
    if (ready.empty()) return;

    std::vector<const PlaceObservation*> inputs;
    for (const auto& p : ready) inputs.push_back(&p.observation);
    const auto net_start = SteadyClock::now();
    Result<std::vector<Descriptor>> descriptors = model_->Embed(inputs);
    const float network_ms = MsSince(net_start);
    if (descriptors.ok() && descriptors->size() != ready.size()) {
        descriptors =
            Status::Internal("model returned " + std::to_string(descriptors->size()) +
                             " descriptors for " + std::to_string(ready.size()) + " observations");
    }
    for (size_t i = 0; i < ready.size(); ++i) {
        RecognizeJob& job = *ready[i].job;
        RecognizeOutcome outcome;
        outcome.timing = ready[i].timing;
        outcome.timing.network_ms = network_ms;
        outcome.timing.batch_size = static_cast<int>(ready.size());
        outcome.map_version = map->version;
        if (!descriptors.ok()) {
            outcome.status = Status::Internal("descriptor computation failed: " +
                                              descriptors.status().message());
        } else {
            const auto search_start = SteadyClock::now();
            const std::vector<Match> found = map->index.Query((*descriptors)[i], job.k);
            outcome.timing.search_ms = MsSince(search_start);
            for (const Match& m : found) {
                if (m.place < 0 || m.place >= static_cast<int>(map->map.places.size())) continue;
                const Place& place = map->map.places[m.place];
                MatchResult r;
                r.place_id = m.place;
                r.distance = m.distance;
                std::tie(r.confidence, r.accepted) = Calibrate(model_->info(), m.distance);
                r.T_world_place = place.T_world_lidar;
                r.source_run = place.run;
                r.source_frame = place.frame;
                outcome.matches.push_back(std::move(r));
            }
        }
        Answer(job, std::move(outcome));
        job.answered = true;
    }
}

}  // namespace coral::server
