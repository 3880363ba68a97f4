#include "server/Recognizer.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>

#include "common/eval/OpenSet.hpp"
#include "server/Guard.hpp"

namespace coral::server {

namespace {

float MsSince(SteadyClock::time_point start, SteadyClock::time_point end) {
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
                       SessionTable& sessions, MapManager& maps, ReplyFn reply, Clock clock)
    : config_(config),
      model_(std::move(model)),
      sessions_(sessions),
      maps_(maps),
      reply_(std::move(reply)),
      now_(clock ? std::move(clock) : Clock([] { return SteadyClock::now(); })),
      queue_(static_cast<size_t>(std::max(1, config.capacity))) {
    for (int i = 0; i < std::max(1, config.worker_threads); ++i)
        workers_.emplace_back([this] { Work(); });
    parker_ = std::thread([this] { ParkLoop(); });
}

Recognizer::~Recognizer() { Stop(); }

void Recognizer::Submit(RecognizeJob job) {
    if (config_.admission && !stopped_) {
        QueueState state;
        state.ahead = queue_.size();
        state.idle_workers = idle_workers_.load();
        state.workers = std::max(1, config_.worker_threads);
        state.max_batch = std::max(1, config_.max_batch);
        Status admitted =
            AdmitRequest(state, service_time_.batch_ms(), MsSince(now_(), job.deadline));
        if (!admitted.ok()) {
            Answer(job, {std::move(admitted), {}, 0, {}});
            return;
        }
    }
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
    {
        std::lock_guard<std::mutex> lock(park_mutex_);
        park_stop_ = true;
    }
    park_cv_.notify_all();
    if (parker_.joinable()) parker_.join();
    std::vector<RecognizeJob> rest = queue_.Close();
    for (auto& worker : workers_) worker.join();
    // Parked jobs re-queued by a worker after Close are answered here too, once no Wake
    // holds any outside the lock.
    std::vector<RecognizeJob> parked;
    {
        std::unique_lock<std::mutex> lock(park_mutex_);
        park_cv_.wait(lock, [&] { return checking_ == 0; });
        parked.swap(parked_);
    }
    for (auto& job : parked) rest.push_back(std::move(job));
    for (auto& job : rest) {
        RecognizeOutcome outcome;
        outcome.status = Status::Internal("server is shutting down");
        Answer(job, std::move(outcome));
    }
}

void Recognizer::Wake() {
    // The parked requests are looked at here, on the thread whose data just landed (an ingest
    // thread), and the ready ones queued for a worker at once: one thread hand-over fewer than
    // through the park loop (a wake-up is costly on this VM, bench/README.md). The count tells
    // a checker holding jobs outside the lock that it must look again: a wake-up missed then
    // left a request whose scan had just landed parked until its sync_wait_ms ended.
    std::unique_lock<std::mutex> lock(park_mutex_);
    ++wake_count_;
    if (!park_stop_) RecheckParked(lock);
}

void Recognizer::RecheckParked(std::unique_lock<std::mutex>& lock) {
    while (!parked_.empty()) {
        const uint64_t seen = wake_count_;
        std::vector<RecognizeJob> jobs;
        jobs.swap(parked_);
        const size_t n = jobs.size();
        checking_ += n;
        lock.unlock();
        // Back to the queue: what is no longer pending and what waited long enough (the
        // worker then answers it). The check takes session locks, never the park lock.
        std::vector<RecognizeJob> keep;
        const auto now = now_();
        for (auto& job : jobs) {
            std::shared_ptr<Session> session;
            const bool pending = RunGuardedResult(
                [&] { return now < job.sync_until && !CheckSync(job, session).done; }, false);
            // Its frame landed, its scan not yet: to an idle worker, which makes the camera
            // share while the scan is integrated and parks it again (camera_ahead; not under
            // load, where every worker is busy or requests are queued).
            const bool camera_now =
                pending && config_.camera_ahead && idle_workers_.load() > 0 && queue_.size() == 0 &&
                RunGuardedResult([&] { return CameraReady(job, session.get()); }, false);
            if (pending && !camera_now) {
                keep.push_back(std::move(job));
            } else if (!queue_.PushAgain(job)) {
                keep.push_back(std::move(job));  // closed: Stop answers it
            }
        }
        lock.lock();
        checking_ -= n;
        for (auto& job : keep) parked_.push_back(std::move(job));
        // Stop waits for the checkers (only then: the park loop waits on the same variable).
        if (checking_ == 0 && park_stop_) park_cv_.notify_all();
        if (wake_count_ == seen || park_stop_) break;
    }
}

size_t Recognizer::parked() const {
    std::lock_guard<std::mutex> lock(park_mutex_);
    return parked_.size() + checking_;
}

bool Recognizer::CameraReady(const RecognizeJob& job, const Session* session) const {
    if (!session || job.camera_tried) return false;
    const SyncCheck camera = session->Check(0, job.min_camera_stamp);
    return camera.done && camera.status.ok();  // else the frame it needs is not there yet
}

void Recognizer::EncodeCameraAhead(RecognizeJob& job, const Session* session, bool alone) const {
    if (!CameraReady(job, session)) return;
    job.camera_tried = true;  // once: a frame landing later does not send it back to a worker
    // Only with nothing else to do (the worker popped this request alone, nothing queued):
    // under load the requests come first and share their batch's pass.
    if (!alone || queue_.size() > 0) return;
    const cv::Mat frame = session->Camera();
    if (frame.empty()) return;
    // A failure here only costs the head start: Embed computes the share as usual.
    Result<std::shared_ptr<const CameraFeatures>> features = model_->EncodeCamera(frame);
    if (features.ok()) job.camera = std::move(features).value();
}

void Recognizer::Park(RecognizeJob& job) {
    {
        std::lock_guard<std::mutex> lock(park_mutex_);
        if (!park_stop_ && parked_.size() + checking_ < queue_.capacity()) {
            // Data landed since the job was looked at: to a worker again rather than parked.
            if (wake_count_ != job.wake_count && queue_.PushAgain(job)) return;
            parked_.push_back(std::move(job));
            // The park loop sleeps until the earliest sync_until; it learns of an earlier one.
            if (parked_.back().sync_until < park_next_) {
                woken_ = true;
                park_cv_.notify_one();
            }
            return;
        }
    }
    RecognizeOutcome outcome;
    outcome.status = park_stop_ ? Status::Internal("server is shutting down")
                                : Status::Overloaded(
                                      "too many requests are waiting for their "
                                      "robots' scans; retry later");
    Answer(job, std::move(outcome));
}

void Recognizer::ParkLoop() {
    // Only what waited until its sync_until goes back to the queue from here (the worker then
    // answers it), under the lock; data that lands is handled by Wake.
    std::unique_lock<std::mutex> lock(park_mutex_);
    while (!park_stop_) {
        auto next = now_() + std::chrono::seconds(1);
        for (const auto& job : parked_) next = std::min(next, job.sync_until);
        park_next_ = next;
        // A duration, not a deadline: now_() may be a test's manual clock.
        park_cv_.wait_for(lock, next - now_(), [&] { return park_stop_ || woken_; });
        if (park_stop_) break;
        woken_ = false;
        const auto now = now_();
        for (auto it = parked_.begin(); it != parked_.end();) {
            if (now >= it->sync_until && queue_.PushAgain(*it))
                it = parked_.erase(it);
            else
                ++it;  // still waiting, or the queue is closed: Stop answers it
        }
    }
}

SyncCheck Recognizer::CheckSync(const RecognizeJob& job, std::shared_ptr<Session>& session) const {
    session = sessions_.Find(job.robot_id);
    if (!session) {
        if (auto refusal = sessions_.RefusalOf(job.robot_id)) return {true, *refusal};
        const bool sync = job.min_scan_stamp > 0 || job.min_camera_stamp > 0;
        if (sync) return {false, Status::Ok()};  // its first scan may be on the way
        return {true, Status::NotReady("no scans from robot '" + job.robot_id + "' yet")};
    }
    return session->Check(job.min_scan_stamp, job.min_camera_stamp);
}

void Recognizer::Answer(const RecognizeJob& job, RecognizeOutcome outcome) {
    outcome.timing.total_ms = MsSince(job.received, now_());
    reply_(job, outcome);
}

void Recognizer::Work() {
    if (config_.warm_up) RunGuarded("warming a recognition worker", config_.warm_up);
    for (;;) {
        ++idle_workers_;
        std::vector<RecognizeJob> batch =
            queue_.PopBatch(static_cast<size_t>(std::max(1, config_.max_batch)));
        --idle_workers_;
        if (batch.empty()) return;  // closed
        // The last guard, so that no request goes unanswered and the worker lives on.
        if (RunGuarded("recognition batch", [&] { Serve(batch); })) continue;
        for (auto& job : batch) {
            if (!job.answered)
                RunGuarded("answering a failed batch", [&] {
                    Answer(job, {Status::Internal("unexpected error while serving the request "
                                                  "(see the server log)"),
                                 {},
                                 0,
                                 {}});
                });
        }
    }
}

void Recognizer::Serve(std::vector<RecognizeJob>& batch) {
    const auto popped = now_();
    const double batch_ms = service_time_.batch_ms();
    int refused = 0;  // on the service-time estimate
    struct Pending {
        RecognizeJob* job;
        PlaceObservation observation;
        TimingBreakdown timing;
        std::shared_ptr<Session> session;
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
        if (now_() > job.deadline) {
            fail(Status::Timeout("deadline passed after " + std::to_string(int(timing.queue_ms)) +
                                 " ms in the queue, before work started"));
            continue;
        }
        // Read-your-writes: the robot's own scan (even its first, creating the session) may
        // still be on the way; such a request is parked (no worker waits) for at most
        // sync_wait_ms. A robot without a session whose data was refused is told why at once.
        if (job.sync_until == SteadyClock::time_point{}) {
            job.sync_until =
                std::min(job.deadline, now_() + std::chrono::milliseconds(config_.sync_wait_ms));
        }
        std::shared_ptr<Session> session;
        job.wake_count = wake_count_.load();  // before the check: Park compares it
        const SyncCheck sync = CheckSync(job, session);
        if (!sync.done) {
            if (now_() < job.sync_until) {
                if (config_.camera_ahead)
                    EncodeCameraAhead(job, session.get(), /*alone=*/batch.size() == 1);
                Park(job);
                job.answered = true;  // the parked copy is answered later
                continue;
            }
            if (!session) {
                fail(Status::NotReady("no scans from robot '" + job.robot_id + "' yet"));
                continue;
            }
            const SessionStats stats = session->stats();
            fail(Status::NotReady("robot '" + job.robot_id + "': scan " +
                                  std::to_string(job.min_scan_stamp) + " / camera " +
                                  std::to_string(job.min_camera_stamp) +
                                  " ns not received in time (latest integrated " +
                                  std::to_string(stats.last_scan_stamp) + " / " +
                                  std::to_string(stats.last_camera_stamp) + ")"));
            continue;
        }
        if (!sync.status.ok()) {
            fail(sync.status);
            continue;
        }
        if (!map || map->places.empty()) {
            fail(
                Status::NoMap(map ? "the loaded map has no places" : "no reference map is loaded"));
            continue;
        }
        // Less time left than a batch takes: the reply would come after the client gave up.
        if (config_.admission) {
            Status in_time =
                AdmitAtWorker(batch_ms, MsSince(now_(), job.deadline), timing.queue_ms);
            if (!in_time.ok()) {
                fail(std::move(in_time));
                ++refused;
                continue;
            }
        }
        const auto build_start = now_();
        Result<PlaceObservation> observation = session->Build();
        timing.elevation_ms = MsSince(build_start, now_());
        if (!observation.ok()) {
            fail(observation.status());
            continue;
        }
        ready.push_back({&job, std::move(observation).value(), timing, session});
    }
    if (ready.empty()) {
        if (refused > 0) service_time_.Relax();
        return;
    }

    std::vector<const PlaceObservation*> inputs;
    std::vector<std::shared_ptr<const CameraFeatures>> cameras;
    for (const auto& p : ready) {
        inputs.push_back(&p.observation);
        cameras.push_back(std::move(p.job->camera));
    }
    const auto net_start = now_();
    Result<std::vector<Descriptor>> descriptors = model_->Embed(inputs, cameras);
    cameras.clear();  // the frames' buffers
    const float network_ms = MsSince(net_start, now_());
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
            const auto search_start = now_();
            const std::vector<Match> found = map->index.Query((*descriptors)[i], job.k);
            outcome.timing.search_ms = MsSince(search_start, now_());
            for (const Match& m : found) {
                if (m.place < 0 || m.place >= static_cast<int>(map->places.size())) continue;
                const Place& place = map->places[m.place];
                MatchResult r;
                r.place_id = m.place;
                r.distance = m.distance;
                std::tie(r.confidence, r.accepted) = Calibrate(model_->info(), m.distance);
                r.T_world_place = place.T_world_lidar;
                r.source_run = place.run;
                r.source_frame = place.frame;
                outcome.matches.push_back(std::move(r));
            }
            outcome.timing.verify_ms =
                VerifyMatches(config_.verify, map->info.geometry_window, map->places,
                              ready[i].observation, outcome.matches);
        }
        const bool served = outcome.status.ok();
        Answer(job, std::move(outcome));
        job.answered = true;
        if (served) ready[i].session->MarkQueried();
    }
    // The whole batch, from the pop to the last reply: what admission expects of the next one.
    service_time_.Record(MsSince(popped, now_()));
}

}  // namespace coral::server
