#include "server/Server.hpp"

#include <spdlog/spdlog.h>

#include "coralPubSubTypes.h"
#include "idl/convert/MsgConvert.hpp"
#include "idl/convert/StatusConvert.hpp"
#include "idl/dds/Participant.hpp"
#include "idl/dds/Topics.hpp"
#include "server/Guard.hpp"
#include "server/IngestPool.hpp"
#include "server/LatencyWindow.hpp"
#include "server/MapService.hpp"
#include "server/Recognizer.hpp"
#include "server/RequestValidator.hpp"
#include "server/ThreadWarmUp.hpp"
#include "server/dds/Convert.hpp"
#include "server/ros2/Ros2Bridge.hpp"

namespace coral::server {

namespace msg = coral::msg;

namespace {

// Logs the 1st, 2nd, 4th, 8th ... occurrence, so a misbehaving robot cannot flood the log.
bool ShouldLog(std::atomic<uint64_t>& count) {
    const uint64_t n = ++count;
    return (n & (n - 1)) == 0;
}

MapOp MapOpFromMsg(msg::MapOperation op) {
    switch (op) {
        case msg::MAP_LOAD:
            return MapOp::kLoad;
        case msg::MAP_SAVE:
            return MapOp::kSave;
        case msg::MAP_ADD_CURRENT:
            return MapOp::kAddCurrent;
        case msg::MAP_INFO:
            return MapOp::kInfo;
    }
    return MapOp::kInfo;
}

void LogWarmUp(const char* thread, const Result<WarmUpReport>& report) {
    if (!report.ok()) {
        spdlog::warn("{} (its first request pays for it)", report.status().message());
        return;
    }
    if (report->descriptors == 0) {
        spdlog::debug("{} warmed up in {:.1f} ms", thread, report->ms);
        return;
    }
    spdlog::debug("{} warmed up in {:.1f} ms ({} descriptors, registration {})", thread, report->ms,
                  report->descriptors, report->verified ? "verified" : "not verified");
}

}  // namespace

struct Server::Impl {
    ServerConfig config;
    std::shared_ptr<const DescriptorModel> model;
    const SteadyClock::time_point started = SteadyClock::now();
    const ObservationSourceFactory sources;  // the sessions' (and the threads' warm-up)

    SessionTable sessions;
    MapManager maps;
    LatencyWindow latency{60.0};
    std::atomic<uint64_t> requests_total{0}, rejected_total{0}, scans_total{0}, scans_refused{0},
        sessions_refused{0};
    std::atomic<uint64_t> log_refused{0}, log_full{0}, log_dropped{0};

    std::unique_ptr<dds::Participant> participant;
    std::unique_ptr<dds::Writer<msg::RecognizeReplyPubSubType>> recognize_reply;
    std::unique_ptr<dds::Writer<msg::MapReplyPubSubType>> map_reply;
    std::unique_ptr<dds::Writer<msg::ServerStatusPubSubType>> status_writer;
    std::unique_ptr<IngestPool> ingest;
    std::unique_ptr<Recognizer> recognizer;
    std::unique_ptr<MapService> map_service;
    std::unique_ptr<dds::Reader<msg::ScanWithPosePubSubType>> scan_reader;
    std::unique_ptr<dds::Reader<msg::CameraFramePubSubType>> camera_reader;
    std::unique_ptr<dds::Reader<msg::RecognizeRequestPubSubType>> recognize_reader;
    std::unique_ptr<dds::Reader<msg::MapRequestPubSubType>> map_reader;
    std::unique_ptr<ros2::Ros2Bridge> ros2;  // ROS 2 input mode (docs/ros2.md)

    std::thread status_thread;
    std::mutex stop_mutex;
    std::condition_variable stop_cv;
    bool stopping = false;

    Impl(const ServerConfig& c, std::shared_ptr<const DescriptorModel> m,
         ObservationSourceFactory source_factory)
        : config(c),
          model(std::move(m)),
          sources(std::move(source_factory)),
          sessions(SessionLimits{c.sessions.max_robots,
                                 c.sessions.max_per_participant,
                                 c.sessions.probation_s,
                                 {c.sessions.max_future_s, c.sessions.restart_back_s}},
                   sources),
          maps(c.index, model->info().fingerprint, model->info().descriptor_dim, c.map_max_bytes) {}

    void ReplyRecognize(const RecognizeJob& job, const RecognizeOutcome& outcome) {
        msg::RecognizeReply reply;
        FillRecognizeReply(job, outcome, reply);
        const StatusCode code = outcome.status.code();
        if (code == StatusCode::kOverloaded || code == StatusCode::kTimeout ||
            code == StatusCode::kBadInput) {
            ++rejected_total;
        }
        // Latency figures are of served requests; rejections have their own counter.
        if (code == StatusCode::kOk) latency.Add(outcome.timing.total_ms);
        if (!(ros2 && ros2->Publish(job, outcome, reply)) &&
            !recognize_reply->WriteReply(reply, job.identity)) {
            spdlog::error("cannot write the reply to {} request {}", job.client_id, job.request_id);
        }
        spdlog::debug("recognise {}#{} robot {}: {} ({:.1f} ms, batch {})", job.client_id,
                      job.request_id, job.robot_id, ToString(code), outcome.timing.total_ms,
                      outcome.timing.batch_size);
    }

    void ReplyMap(const MapJob& job, const MapOutcome& outcome) {
        msg::MapReply reply;
        reply.client_id(job.client_id);
        reply.request_id(job.request_id);
        reply.status(msgconv::StatusCodeToMsg(outcome.status.code()));
        reply.message(outcome.status.message());
        reply.map_version(outcome.map_version);
        reply.num_places(outcome.num_places);
        reply.model_fingerprint(model->info().fingerprint);
        reply.map_path(outcome.map_path);
        if (!map_reply->WriteReply(reply, job.identity)) {
            spdlog::error("cannot write the map reply to {} request {}", job.client_id,
                          job.request_id);
        }
    }

    // Ingest task of an admitted scan: the full conversion, then integration. The session's
    // waiters learn of a refusal through MarkLost.
    void OnScan(const msg::ScanWithPose& m, Session& session, TimestampNs stamp) {
        auto scan = ScanFromMsg(m);
        Status added = scan.ok() ? session.AddScan(scan->points(), scan->T_world_lidar, scan->stamp,
                                                   scan->covariance ? &*scan->covariance : nullptr)
                                 : scan.status();
        if (!scan.ok()) session.MarkLost(true, stamp, scan.status());
        if (added.ok()) {
            ++scans_total;
        } else {
            ++scans_refused;
            if (ShouldLog(log_refused))
                spdlog::warn("scan from '{}' not integrated: {}", session.robot_id(),
                             added.message());
        }
    }

    void OnCamera(const msg::CameraFrame& m, Session& session, TimestampNs stamp) {
        auto frame = CameraFromMsg(m);
        Status set = frame.ok() ? session.SetCamera(frame->image, frame->intrinsics,
                                                    frame->T_lidar_camera, frame->stamp)
                                : frame.status();
        if (!frame.ok()) session.MarkLost(false, stamp, frame.status());
        if (!set.ok() && ShouldLog(log_refused))
            spdlog::warn("camera frame from '{}' refused: {}", session.robot_id(), set.message());
    }

    // A sensor message refused before queueing: counted and logged; the robot's session hears
    // of it only when this participant owns it (so nobody can fail another robot's requests).
    void RefuseSensor(const std::string& robot, const std::string& owner, bool is_scan,
                      TimestampNs stamp, const Status& why) {
        if (is_scan) ++scans_refused;
        if (ShouldLog(log_refused))
            spdlog::warn("{} from '{}' (participant {}) refused: {}",
                         is_scan ? "scan" : "camera frame", robot.substr(0, 64), owner,
                         why.message());
        if (auto session = sessions.Find(robot); session && session->owner() == owner) {
            session->MarkLost(is_scan, stamp, why);
            recognizer->Wake();
        }
    }

    // On the DDS receive thread: cheap checks and admission, then the robot's ingest queue.
    // `owner`: the publishing participant (its GUID prefix), or a ROS 2 namespace (Ros2Input).
    template <typename Msg>
    void Ingest(Msg&& m, const std::string& owner) {
        constexpr bool is_scan = std::is_same_v<std::decay_t<Msg>, msg::ScanWithPose>;
        const TimestampNs stamp = msgconv::TimeFromMsg(m.header().stamp());
        Status valid;
        if constexpr (is_scan)
            valid = CheckScanMsg(m);
        else
            valid = CheckCameraMsg(m);
        if (!valid.ok()) {
            RefuseSensor(m.robot_id(), owner, is_scan, stamp, valid);
            return;
        }
        auto admitted = sessions.Admit(m.robot_id(), owner);
        if (!admitted.ok()) {
            if (is_scan) ++scans_refused;
            ++sessions_refused;
            if (ShouldLog(log_full))
                spdlog::warn("{} from '{}' refused: {}", is_scan ? "scan" : "camera frame",
                             m.robot_id(), admitted.status().message());
            return;
        }
        std::shared_ptr<Session> session = std::move(admitted).value();
        auto shared = std::make_shared<std::decay_t<Msg>>(std::move(m));
        ingest->Post(
            session->robot_id(),
            [this, shared, session, stamp] {
                const bool done = RunGuarded(is_scan ? "scan integration" : "camera frame", [&] {
                    if constexpr (is_scan)
                        OnScan(*shared, *session, stamp);
                    else
                        OnCamera(*shared, *session, stamp);
                });
                if (!done) {
                    if (is_scan) ++scans_refused;
                    session->MarkLost(is_scan, stamp,
                                      Status::Internal("integrating it failed unexpectedly (see "
                                                       "the server log)"));
                }
                recognizer->Wake();
            },
            [this, session, stamp] {
                if (ShouldLog(log_dropped)) {
                    spdlog::warn(
                        "{} from '{}' dropped: its ingest queue is full (the robot publishes "
                        "faster than its data is integrated; raise sessions.ingest_threads)",
                        is_scan ? "scan" : "camera frame", session->robot_id());
                }
                session->MarkLost(is_scan, stamp,
                                  Status::Overloaded("the server's ingest queue for this robot "
                                                     "was full"));
                recognizer->Wake();
            },
            is_scan ? 0 : 1);
    }

    void OnRecognizeRequest(const msg::RecognizeRequest& m, const dds::SampleInfo& info) {
        ++requests_total;
        RecognizeJob job = JobFromMsg(m, config.queue.default_deadline_ms);
        job.identity = info.sample_identity;
        Status valid = ValidateRecognizeRequest(m, config.queue.max_deadline_ms);
        if (!valid.ok()) {
            ReplyRecognize(job, {valid, {}, maps.version(), {}});
            return;
        }
        recognizer->Submit(std::move(job));
    }

    void OnMapRequest(const msg::MapRequest& m, const dds::SampleInfo& info) {
        MapJob job;
        job.client_id = m.client_id();
        job.request_id = m.request_id();
        Status valid = ValidateMapRequest(m);
        // op() only once valid: reading the enum outside its values is UB (MapOperationValue).
        if (valid.ok()) job.op = MapOpFromMsg(m.op());
        job.path = m.path();
        job.robot_id = m.robot_id();
        job.identity = info.sample_identity;
        job.peer = dds::GuidText(info.sample_identity.writer_guid());
        const auto& prefix = info.sample_identity.writer_guid().guidPrefix.value;
        std::copy(std::begin(prefix), std::end(prefix), job.peer_prefix.begin());
        if (!valid.ok()) {
            MapOutcome outcome;
            outcome.status = valid;
            outcome.map_version = maps.version();
            ReplyMap(job, outcome);
            return;
        }
        map_service->Submit(std::move(job));
    }

    void PublishStatus() {
        msg::ServerStatus s;
        s.server_id(config.server_id);
        s.stamp(msgconv::TimeToMsg(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                       std::chrono::system_clock::now().time_since_epoch())
                                       .count()));
        s.uptime_s(std::chrono::duration<double>(SteadyClock::now() - started).count());
        auto map = maps.Current();
        s.map_version(map ? map->version : 0);
        s.num_places(map ? static_cast<uint32_t>(map->places.size()) : 0);
        s.model_fingerprint(model->info().fingerprint);
        s.robots(sessions.Robots());
        s.queue_depth(static_cast<uint32_t>(recognizer->depth()));
        s.queue_capacity(static_cast<uint32_t>(recognizer->capacity()));
        const LatencySummary l = latency.Summary();
        msg::LatencyStats stats;
        stats.p50_ms(l.p50_ms);
        stats.p90_ms(l.p90_ms);
        stats.p99_ms(l.p99_ms);
        stats.max_ms(l.max_ms);
        stats.count(l.count);
        s.latency(stats);
        s.requests_total(requests_total.load());
        s.rejected_total(rejected_total.load());
        s.max_deadline_ms(static_cast<uint32_t>(config.queue.max_deadline_ms));
        status_writer->Write(s);
    }

    void StatusLoop() {
        const auto period = std::chrono::duration<double>(config.status_period_s);
        std::unique_lock<std::mutex> lock(stop_mutex);
        while (!stopping) {
            lock.unlock();
            RunGuarded("status publication", [&] { PublishStatus(); });
            RunGuarded("session expiry", [&] {
                const auto idle_since =
                    SteadyClock::now() -
                    std::chrono::duration_cast<SteadyClock::duration>(
                        std::chrono::duration<double>(config.sessions.timeout_s));
                for (const auto& robot : sessions.ExpireIdle(idle_since))
                    spdlog::info("session of robot {} expired", robot);
            });
            lock.lock();
            stop_cv.wait_for(lock, period, [&] { return stopping; });
        }
    }
};

Server::Server(const ServerConfig& config, std::shared_ptr<const DescriptorModel> model,
               ObservationSourceFactory sources)
    : impl_(std::make_unique<Impl>(config, std::move(model), std::move(sources))) {
    Impl& s = *impl_;
    if (!config.map_path.empty()) ThrowIfError(s.maps.Load(config.map_path));

    s.participant = std::make_unique<dds::Participant>(config.domain, config.server_id,
                                                       config.transport, config.security.dds);
    const auto topics = dds::Topics::WithPrefix(config.topic_prefix);
    // The coral endpoints in dds.partitions (docs/fleet.md); the ROS 2 ones stay in the default
    // partition, where ROS 2 robots publish.
    const dds::Participant::Group coral =
        config.partitions.empty() ? 0
                                  : s.participant->AddGroup(config.partitions, config.partitions);
    s.recognize_reply = s.participant->CreateWriter<msg::RecognizeReplyPubSubType>(
        topics.recognize_reply, dds::ReliableWriterQos(256), coral);
    s.map_reply = s.participant->CreateWriter<msg::MapReplyPubSubType>(
        topics.map_reply, dds::ReliableWriterQos(64), coral);
    auto status_qos = dds::ReliableWriterQos(1);
    status_qos.durability().kind = eprosima::fastdds::dds::TRANSIENT_LOCAL_DURABILITY_QOS;
    s.status_writer =
        s.participant->CreateWriter<msg::ServerStatusPubSubType>(topics.status, status_qos, coral);

    // Each thread's first-use costs paid before the first robot comes (ThreadWarmUp.hpp).
    std::shared_ptr<const WarmUpRobot> robot;
    std::function<void()> warm_ingest;
    if (config.warm_up_threads) {
        robot = std::make_shared<const WarmUpRobot>(MakeWarmUpRobot());
        warm_ingest = [&s, robot] {
            LogWarmUp("ingest thread", WarmIngestThread(s.sources, *robot));
        };
    }
    s.ingest = std::make_unique<IngestPool>(config.sessions.ingest_threads,
                                            config.sessions.ingest_queue_per_robot,
                                            config.sessions.ingest_queue_per_thread, warm_ingest);
    RecognizerConfig rc;
    rc.worker_threads = config.queue.worker_threads;
    rc.max_batch = config.queue.max_batch;
    rc.capacity = config.queue.capacity;
    rc.sync_wait_ms = config.queue.sync_wait_ms;
    rc.admission = config.queue.admission;
    rc.camera_ahead = config.queue.camera_ahead;
    rc.verify.verify_k = config.verification.verify_k;
    rc.verify.stop_after_verified = config.verification.stop_after_verified;
    rc.verify.verification = config.verification.thresholds;
    // The least registration score: the config's, else the model's calibration (docs/eval.md).
    rc.verify.verification.min_score =
        config.verification.min_score.value_or(s.model->info().verify_min_score);
    spdlog::info(
        "verification: top {} registered{}, min_score {} ({})", config.verification.verify_k,
        config.verification.stop_after_verified > 0
            ? " until " + std::to_string(config.verification.stop_after_verified) + " verified"
            : std::string(),
        rc.verify.verification.min_score,
        config.verification.min_score          ? "config"
        : s.model->info().verify_min_score > 0 ? "model calibration"
                                               : "uncalibrated model: not used");
    if (robot) {
        rc.warm_up = [&s, robot, verify = rc.verify] {
            LogWarmUp("recognition worker",
                      WarmRecognitionThread(s.sources, *s.model, verify, s.config.queue.max_batch,
                                            *robot));
        };
    }
    s.recognizer = std::make_unique<Recognizer>(
        rc, s.model, s.sessions, s.maps,
        [&s](const RecognizeJob& j, const RecognizeOutcome& o) { s.ReplyRecognize(j, o); });
    MapAuthorizer authorize = AllowOperations(config.map_operations);
    if (config.security.dds.enabled) {
        authorize = ValueOrThrow(AdminsOnly(config.security.admin_subjects, std::move(authorize)));
        if (config.security.admin_subjects.empty())
            spdlog::warn("security: no admin_subjects, so no one may LOAD, SAVE or ADD_CURRENT");
    }
    s.map_service = std::make_unique<MapService>(
        s.maps, s.sessions, s.model, MapPathPolicy(config.allowed_map_dirs), std::move(authorize),
        config.queue.map_op_capacity,
        [&s](const MapJob& j, const MapOutcome& o) { s.ReplyMap(j, o); });

    // A publisher that leaves the domain releases its robots' sessions (kept, unbound), so a
    // restarted robot process (a new participant) can go on with its id.
    auto released = [&s](const eprosima::fastrtps::rtps::GUID_t& writer) {
        s.sessions.ReleaseOwner(dds::ParticipantOf(writer));
    };
    s.scan_reader = s.participant->CreateReader<msg::ScanWithPosePubSubType>(
        topics.scan, dds::ReliableReaderQos(16),
        [&s](msg::ScanWithPose&& m, const dds::SampleInfo& info) {
            s.Ingest(std::move(m), dds::ParticipantOf(info.sample_identity.writer_guid()));
        },
        released, coral);
    s.camera_reader = s.participant->CreateReader<msg::CameraFramePubSubType>(
        topics.camera, dds::ReliableReaderQos(16),
        [&s](msg::CameraFrame&& m, const dds::SampleInfo& info) {
            s.Ingest(std::move(m), dds::ParticipantOf(info.sample_identity.writer_guid()));
        },
        released, coral);
    s.recognize_reader = s.participant->CreateReader<msg::RecognizeRequestPubSubType>(
        topics.recognize_request, dds::ReliableReaderQos(256),
        [&s](msg::RecognizeRequest&& m, const dds::SampleInfo& info) {
            s.OnRecognizeRequest(m, info);
        },
        nullptr, coral);
    s.map_reader = s.participant->CreateReader<msg::MapRequestPubSubType>(
        topics.map_request, dds::ReliableReaderQos(64),
        [&s](msg::MapRequest&& m, const dds::SampleInfo& info) { s.OnMapRequest(m, info); },
        nullptr, coral);
    if (config.ros2.enabled) {
        auto ingest = [&s](auto&& m, const std::string& owner) { s.Ingest(std::move(m), owner); };
        auto submit = [&s](RecognizeJob job) {
            ++s.requests_total;
            s.recognizer->Submit(std::move(job));
        };
        s.ros2 = std::make_unique<ros2::Ros2Bridge>(config.ros2, *s.participant,
                                                    config.queue.default_deadline_ms,
                                                    ros2::Ros2Hooks{{ingest, ingest}, submit});
    }

    s.status_thread = std::thread([&s] { s.StatusLoop(); });
    spdlog::info(
        "coral-server '{}' on DDS domain {}, topics {}/*, partitions [{}], model {}, map version "
        "{}, security {}",
        config.server_id, config.domain, config.topic_prefix,
        [&] {
            std::string names;
            for (const auto& p : config.partitions) names += (names.empty() ? "" : ", ") + p;
            return names;
        }(),
        s.model->info().fingerprint, s.maps.version(), config.security.dds.enabled ? "on" : "off");
}

Server::~Server() { Stop(); }

void Server::Stop() {
    Impl& s = *impl_;
    {
        std::lock_guard<std::mutex> lock(s.stop_mutex);
        if (s.stopping) return;
        s.stopping = true;
    }
    s.stop_cv.notify_all();
    // Readers first so nothing new arrives; then drain and answer; then the writers.
    s.map_reader.reset();
    s.recognize_reader.reset();
    s.camera_reader.reset();
    s.scan_reader.reset();
    if (s.ros2) s.ros2->StopInput();
    if (s.status_thread.joinable()) s.status_thread.join();
    if (s.ingest) s.ingest->Stop();
    if (s.recognizer) s.recognizer->Stop();
    if (s.map_service) s.map_service->Stop();
    s.maps.WaitForLoad();
    // Let the last replies reach their clients before the writers go away.
    const eprosima::fastrtps::Duration_t ack_wait(1, 0);
    s.recognize_reply->raw()->wait_for_acknowledgments(ack_wait);
    s.map_reply->raw()->wait_for_acknowledgments(ack_wait);
    s.ros2.reset();
    s.status_writer.reset();
    s.map_reply.reset();
    s.recognize_reply.reset();
    s.participant.reset();
    spdlog::info("coral-server stopped");
}

ServerCounters Server::counters() const {
    ServerCounters c;
    c.requests_total = impl_->requests_total.load();
    c.rejected_total = impl_->rejected_total.load();
    c.scans_total = impl_->scans_total.load();
    c.scans_refused = impl_->scans_refused.load();
    c.scans_dropped = impl_->ingest ? static_cast<uint64_t>(impl_->ingest->dropped()) : 0;
    c.sessions_refused = impl_->sessions_refused.load();
    return c;
}

uint64_t Server::map_version() const { return impl_->maps.version(); }

}  // namespace coral::server
