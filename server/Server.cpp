#include "server/Server.hpp"

#include <spdlog/spdlog.h>

#include <sstream>

#include "coralPubSubTypes.h"
#include "idl/convert/MsgConvert.hpp"
#include "idl/convert/StatusConvert.hpp"
#include "idl/dds/Participant.hpp"
#include "idl/dds/Topics.hpp"
#include "server/IngestPool.hpp"
#include "server/LatencyWindow.hpp"
#include "server/MapService.hpp"
#include "server/Recognizer.hpp"
#include "server/RequestValidator.hpp"
#include "server/dds/Convert.hpp"

namespace coral::server {

namespace msg = coral::msg;

namespace {

// Logs the 1st, 2nd, 4th, 8th ... occurrence, so a misbehaving robot cannot flood the log.
bool ShouldLog(std::atomic<uint64_t>& count) {
    const uint64_t n = ++count;
    return (n & (n - 1)) == 0;
}

std::string GuidText(const eprosima::fastrtps::rtps::SampleIdentity& id) {
    std::ostringstream out;
    out << id.writer_guid();
    return out.str();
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

}  // namespace

struct Server::Impl {
    ServerConfig config;
    std::shared_ptr<const DescriptorModel> model;
    const SteadyClock::time_point started = SteadyClock::now();

    SessionTable sessions;
    MapManager maps;
    LatencyWindow latency{60.0};
    std::atomic<uint64_t> requests_total{0}, rejected_total{0}, scans_total{0}, scans_refused{0};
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

    std::thread status_thread;
    std::mutex stop_mutex;
    std::condition_variable stop_cv;
    bool stopping = false;

    Impl(const ServerConfig& c, std::shared_ptr<const DescriptorModel> m,
         ObservationSourceFactory sources)
        : config(c),
          model(std::move(m)),
          sessions(c.sessions.max_robots, std::move(sources)),
          maps(c.index, model->info().fingerprint, model->info().descriptor_dim) {}

    void ReplyRecognize(const RecognizeJob& job, const RecognizeOutcome& outcome) {
        msg::RecognizeReply reply;
        FillRecognizeReply(job, outcome, reply);
        const StatusCode code = outcome.status.code();
        if (code == StatusCode::kOverloaded || code == StatusCode::kTimeout ||
            code == StatusCode::kBadInput) {
            ++rejected_total;
        }
        latency.Add(outcome.timing.total_ms);
        if (!recognize_reply->WriteReply(reply, job.identity)) {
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

    void OnScan(const msg::ScanWithPose& m) {
        auto scan = ScanFromMsg(m);
        std::shared_ptr<Session> session =
            ValidateId(m.robot_id(), "robot_id").ok() ? sessions.Find(m.robot_id()) : nullptr;
        if (!scan.ok()) {
            ++scans_refused;
            if (ShouldLog(log_refused))
                spdlog::warn("scan from '{}' refused: {}", m.robot_id(), scan.status().message());
            if (session)
                session->MarkDropped(true, msgconv::TimeFromMsg(m.header().stamp()),
                                     scan.status().message());
            return;
        }
        if (!session) session = sessions.GetOrCreate(scan->robot_id);
        if (!session) {
            ++scans_refused;
            if (ShouldLog(log_full)) {
                spdlog::warn("scan from '{}' refused: {} robots have sessions already (max_robots)",
                             scan->robot_id, config.sessions.max_robots);
            }
            return;
        }
        const PoseCovariance* cov = scan->covariance ? &*scan->covariance : nullptr;
        Status added = session->AddScan(scan->cloud, scan->T_world_lidar, scan->stamp, cov);
        if (added.ok()) {
            ++scans_total;
        } else {
            ++scans_refused;
            if (ShouldLog(log_refused))
                spdlog::warn("scan from '{}' not integrated: {}", scan->robot_id, added.message());
        }
    }

    void OnCamera(const msg::CameraFrame& m) {
        auto frame = CameraFromMsg(m);
        std::shared_ptr<Session> session =
            ValidateId(m.robot_id(), "robot_id").ok() ? sessions.Find(m.robot_id()) : nullptr;
        if (!frame.ok()) {
            if (ShouldLog(log_refused))
                spdlog::warn("camera frame from '{}' refused: {}", m.robot_id(),
                             frame.status().message());
            if (session)
                session->MarkDropped(false, msgconv::TimeFromMsg(m.header().stamp()),
                                     frame.status().message());
            return;
        }
        if (!session) session = sessions.GetOrCreate(frame->robot_id);
        if (!session) {
            if (ShouldLog(log_full))
                spdlog::warn("camera frame from '{}' refused: max_robots reached", frame->robot_id);
            return;
        }
        Status set = session->SetCamera(frame->image, frame->intrinsics, frame->T_lidar_camera,
                                        frame->stamp);
        if (!set.ok() && ShouldLog(log_refused))
            spdlog::warn("camera frame from '{}' refused: {}", frame->robot_id, set.message());
    }

    // Sensor data is integrated on the ingest threads, never on the DDS receive threads.
    template <typename Msg>
    void Ingest(Msg&& m, bool is_scan) {
        auto shared = std::make_shared<Msg>(std::move(m));
        const std::string robot = shared->robot_id();
        const TimestampNs stamp = msgconv::TimeFromMsg(shared->header().stamp());
        ingest->Post(
            robot,
            [this, shared, is_scan] {
                if constexpr (std::is_same_v<Msg, msg::ScanWithPose>)
                    OnScan(*shared);
                else
                    OnCamera(*shared);
            },
            [this, robot, stamp, is_scan] {
                if (ShouldLog(log_dropped)) {
                    spdlog::warn(
                        "{} from '{}' dropped: the ingest queue is full (robots publish faster "
                        "than scans are integrated; raise sessions.ingest_threads)",
                        is_scan ? "scan" : "camera frame", robot);
                }
                if (auto session = sessions.Find(robot))
                    session->MarkDropped(is_scan, stamp, "server ingest queue full");
            });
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
        job.op = MapOpFromMsg(m.op());
        job.path = m.path();
        job.robot_id = m.robot_id();
        job.identity = info.sample_identity;
        job.peer = GuidText(info.sample_identity);
        Status valid = ValidateMapRequest(m);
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
        s.num_places(map ? static_cast<uint32_t>(map->map.places.size()) : 0);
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
        status_writer->Write(s);
    }

    void StatusLoop() {
        const auto period = std::chrono::duration<double>(config.status_period_s);
        std::unique_lock<std::mutex> lock(stop_mutex);
        while (!stopping) {
            lock.unlock();
            PublishStatus();
            const auto idle_since =
                SteadyClock::now() - std::chrono::duration_cast<SteadyClock::duration>(
                                         std::chrono::duration<double>(config.sessions.timeout_s));
            for (const auto& robot : sessions.ExpireIdle(idle_since))
                spdlog::info("session of robot {} expired", robot);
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

    s.participant =
        std::make_unique<dds::Participant>(config.domain, config.server_id, config.transport);
    const auto topics = dds::Topics::WithPrefix(config.topic_prefix);
    s.recognize_reply = s.participant->CreateWriter<msg::RecognizeReplyPubSubType>(
        topics.recognize_reply, dds::ReliableWriterQos(256));
    s.map_reply = s.participant->CreateWriter<msg::MapReplyPubSubType>(topics.map_reply,
                                                                       dds::ReliableWriterQos(64));
    auto status_qos = dds::ReliableWriterQos(1);
    status_qos.durability().kind = eprosima::fastdds::dds::TRANSIENT_LOCAL_DURABILITY_QOS;
    s.status_writer =
        s.participant->CreateWriter<msg::ServerStatusPubSubType>(topics.status, status_qos);

    s.ingest = std::make_unique<IngestPool>(config.sessions.ingest_threads,
                                            config.sessions.ingest_queue_per_thread);
    RecognizerConfig rc;
    rc.worker_threads = config.queue.worker_threads;
    rc.max_batch = config.queue.max_batch;
    rc.capacity = config.queue.capacity;
    rc.sync_wait_ms = config.queue.sync_wait_ms;
    s.recognizer = std::make_unique<Recognizer>(
        rc, s.model, s.sessions, s.maps,
        [&s](const RecognizeJob& j, const RecognizeOutcome& o) { s.ReplyRecognize(j, o); });
    s.map_service = std::make_unique<MapService>(
        s.maps, s.sessions, s.model, MapPathPolicy(config.allowed_map_dirs),
        AllowOperations(config.map_operations), config.queue.map_op_capacity,
        [&s](const MapJob& j, const MapOutcome& o) { s.ReplyMap(j, o); });

    s.scan_reader = s.participant->CreateReader<msg::ScanWithPosePubSubType>(
        topics.scan, dds::ReliableReaderQos(16),
        [&s](msg::ScanWithPose&& m, const dds::SampleInfo&) { s.Ingest(std::move(m), true); });
    s.camera_reader = s.participant->CreateReader<msg::CameraFramePubSubType>(
        topics.camera, dds::ReliableReaderQos(16),
        [&s](msg::CameraFrame&& m, const dds::SampleInfo&) { s.Ingest(std::move(m), false); });
    s.recognize_reader = s.participant->CreateReader<msg::RecognizeRequestPubSubType>(
        topics.recognize_request, dds::ReliableReaderQos(256),
        [&s](msg::RecognizeRequest&& m, const dds::SampleInfo& info) {
            s.OnRecognizeRequest(m, info);
        });
    s.map_reader = s.participant->CreateReader<msg::MapRequestPubSubType>(
        topics.map_request, dds::ReliableReaderQos(64),
        [&s](msg::MapRequest&& m, const dds::SampleInfo& info) { s.OnMapRequest(m, info); });

    s.status_thread = std::thread([&s] { s.StatusLoop(); });
    spdlog::info("coral-server '{}' on DDS domain {}, topics {}/*, model {}, map version {}",
                 config.server_id, config.domain, config.topic_prefix, s.model->info().fingerprint,
                 s.maps.version());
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
    if (s.status_thread.joinable()) s.status_thread.join();
    if (s.ingest) s.ingest->Stop();
    if (s.recognizer) s.recognizer->Stop();
    if (s.map_service) s.map_service->Stop();
    s.maps.WaitForLoad();
    // Let the last replies reach their clients before the writers go away.
    const eprosima::fastrtps::Duration_t ack_wait(1, 0);
    s.recognize_reply->raw()->wait_for_acknowledgments(ack_wait);
    s.map_reply->raw()->wait_for_acknowledgments(ack_wait);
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
    return c;
}

uint64_t Server::map_version() const { return impl_->maps.version(); }

}  // namespace coral::server
