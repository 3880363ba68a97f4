#include "client/Client.hpp"

#include <unistd.h>

#include <atomic>
#include <condition_variable>
#include <map>
#include <mutex>
#include <set>
#include <thread>

#include "client/Pack.hpp"
#include "client/ReplyConvert.hpp"
#include "coralPubSubTypes.h"
#include "idl/convert/MsgConvert.hpp"
#include "idl/dds/Participant.hpp"
#include "idl/dds/Topics.hpp"

namespace coral {

using SteadyClock = std::chrono::steady_clock;
using eprosima::fastrtps::rtps::SampleIdentity;

namespace {

std::string DefaultClientId() {
    static std::atomic<int> counter{0};
    char host[64] = {0};
    gethostname(host, sizeof(host) - 1);
    std::string id =
        std::string(host) + "-" + std::to_string(getpid()) + "-" + std::to_string(counter++);
    for (char& c : id) {
        if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '_' && c != '.')
            c = '_';
    }
    return id;
}

// t + d, or the clock's largest time point where that would overflow (a "wait forever").
SteadyClock::time_point SaturatingAdd(SteadyClock::time_point t, std::chrono::milliseconds d) {
    if (d.count() <= 0) return t;
    const auto room =
        std::chrono::duration_cast<std::chrono::milliseconds>(SteadyClock::time_point::max() - t);
    if (d >= room) return SteadyClock::time_point::max();
    return t + d;
}

double MsBetween(SteadyClock::time_point a, SteadyClock::time_point b) {
    return std::chrono::duration<double, std::milli>(b - a).count();
}

}  // namespace

struct Client::Impl {
    template <typename Result>
    struct Pending {
        std::promise<Result> promise;
        SteadyClock::time_point sent;
        SteadyClock::time_point deadline;
        SampleIdentity identity = SampleIdentity::unknown();
        // A request sent to several servers (docs/fleet.md): how many replies to wait for,
        // those in so far (one per replying writer) and the k they are merged to.
        size_t expected = 1;
        int k = 0;
        std::vector<Result> replies;
        std::set<std::string> from;
    };
    struct Published {
        TimestampNs scan = 0;
        TimestampNs camera = 0;
    };

    ClientConfig config;
    std::string client_id;
    std::unique_ptr<dds::Participant> participant;
    std::unique_ptr<dds::Writer<msg::ScanWithPosePubSubType>> scan_writer;
    std::unique_ptr<dds::Writer<msg::CameraFramePubSubType>> camera_writer;
    std::unique_ptr<dds::Writer<msg::RecognizeRequestPubSubType>> recognize_writer;
    std::unique_ptr<dds::Writer<msg::MapRequestPubSubType>> map_writer;
    std::unique_ptr<dds::Reader<msg::RecognizeReplyPubSubType>> recognize_reader;
    std::unique_ptr<dds::Reader<msg::MapReplyPubSubType>> map_reader;
    std::unique_ptr<dds::Reader<msg::ServerStatusPubSubType>> status_reader;

    std::mutex mutex;
    std::condition_variable changed;
    uint64_t next_request_id = 1;
    std::map<uint64_t, Pending<RecognizeResult>> recognize_pending;
    std::map<uint64_t, Pending<MapResult>> map_pending;
    std::map<std::string, Published> published;
    std::optional<ServerStatusInfo> latest_status;
    std::map<std::string, ServerStatusInfo> servers;  // by server id
    struct KnownParticipant {
        std::string server_id;
        SteadyClock::time_point heard;  // its latest status
    };
    std::map<std::string, KnownParticipant> server_of_participant;  // by GUID prefix
    // Partitions: the endpoint group of every coral endpoint and where its publisher is now.
    dds::Participant::Group group = 0;
    std::vector<std::string> current_partitions;
    std::mutex partition_mutex;  // one switch at a time
    bool stopping = false;
    std::thread reaper;

    static bool IdentityMatches(const SampleIdentity& expected, const SampleIdentity& related) {
        if (expected == SampleIdentity::unknown() || related == SampleIdentity::unknown())
            return true;
        return expected == related;
    }

    void OnRecognizeReply(const msg::RecognizeReply& m, const dds::SampleInfo& info) {
        if (m.client_id() != client_id) return;  // another client's reply
        const auto now = SteadyClock::now();
        std::unique_lock<std::mutex> lock(mutex);
        auto it = recognize_pending.find(m.request_id());
        if (it == recognize_pending.end()) return;  // already timed out, or a duplicate
        if (!IdentityMatches(it->second.identity, info.related_sample_identity)) return;
        const std::string writer = dds::ParticipantOf(info.sample_identity.writer_guid());
        const auto known = server_of_participant.find(writer);
        const std::string server =
            known == server_of_participant.end() ? writer : known->second.server_id;
        RecognizeResult r = client::RecognizeResultFromMsg(m, it->second.k, server);
        r.latency_ms = MsBetween(it->second.sent, now);
        auto& pending = it->second;
        if (pending.expected > 1) {
            if (!pending.from.insert(writer).second) return;  // a duplicate from that server
            pending.replies.push_back(std::move(r));
            if (pending.replies.size() < pending.expected) return;
            r = MergeReplies(std::move(pending.replies), pending.k);
        }
        auto promise = std::move(pending.promise);
        recognize_pending.erase(it);
        lock.unlock();
        promise.set_value(std::move(r));
    }

    void OnMapReply(const msg::MapReply& m, const dds::SampleInfo& info) {
        if (m.client_id() != client_id) return;
        std::unique_lock<std::mutex> lock(mutex);
        auto it = map_pending.find(m.request_id());
        if (it == map_pending.end()) return;
        if (!IdentityMatches(it->second.identity, info.related_sample_identity)) return;
        MapResult r = client::MapResultFromMsg(m);
        auto promise = std::move(it->second.promise);
        map_pending.erase(it);
        lock.unlock();
        promise.set_value(std::move(r));
    }

    void OnStatus(const msg::ServerStatus& m, const dds::SampleInfo& info) {
        // A status the client cannot use is ignored: the server's next one may be better.
        Result<ServerStatusInfo> converted = client::ServerStatusFromMsg(m);
        if (!converted.ok()) return;
        ServerStatusInfo s = std::move(converted).value();
        s.received = SteadyClock::now();
        {
            std::lock_guard<std::mutex> lock(mutex);
            server_of_participant[dds::ParticipantOf(info.sample_identity.writer_guid())] = {
                s.server_id, s.received};
            servers[s.server_id] = s;
            latest_status = std::move(s);
            ForgetOldestServers();
        }
        changed.notify_all();
    }

    // Any participant may publish statuses under new server ids (or restart with new GUIDs):
    // both tables stay bounded by forgetting what was heard from longest ago. Needs `mutex`.
    void ForgetOldestServers() {
        auto forget_oldest = [](auto& table, auto heard) {
            auto oldest = table.begin();
            for (auto it = table.begin(); it != table.end(); ++it)
                if (heard(it->second) < heard(oldest->second)) oldest = it;
            table.erase(oldest);
        };
        while (servers.size() > Client::kMaxKnownServers)
            forget_oldest(servers, [](const ServerStatusInfo& s) { return s.received; });
        while (server_of_participant.size() > Client::kMaxKnownServers)
            forget_oldest(server_of_participant, [](const KnownParticipant& p) { return p.heard; });
    }

    // Gives up on requests whose timeout passed: they resolve as lost (replied = false).
    void Reap() {
        std::unique_lock<std::mutex> lock(mutex);
        while (!stopping) {
            const auto now = SteadyClock::now();
            auto next = now + std::chrono::milliseconds(100);
            std::vector<std::pair<std::promise<RecognizeResult>, RecognizeResult>> lost_r;
            std::vector<std::promise<MapResult>> lost_m;
            for (auto it = recognize_pending.begin(); it != recognize_pending.end();) {
                if (it->second.deadline <= now) {
                    RecognizeResult r;
                    if (!it->second.replies.empty()) {
                        // Some of the addressed servers answered: merge what came.
                        r = MergeReplies(std::move(it->second.replies), it->second.k);
                        lost_r.emplace_back(std::move(it->second.promise), std::move(r));
                        it = recognize_pending.erase(it);
                        continue;
                    }
                    r.request_id = it->first;
                    r.status =
                        coral::Status::Timeout("no reply from coral-server within the timeout");
                    r.latency_ms = MsBetween(it->second.sent, now);
                    lost_r.emplace_back(std::move(it->second.promise), std::move(r));
                    it = recognize_pending.erase(it);
                } else {
                    next = std::min(next, it->second.deadline);
                    ++it;
                }
            }
            for (auto it = map_pending.begin(); it != map_pending.end();) {
                if (it->second.deadline <= now) {
                    lost_m.push_back(std::move(it->second.promise));
                    it = map_pending.erase(it);
                } else {
                    next = std::min(next, it->second.deadline);
                    ++it;
                }
            }
            if (!lost_r.empty() || !lost_m.empty()) {
                lock.unlock();
                for (auto& [promise, r] : lost_r) promise.set_value(std::move(r));
                for (auto& promise : lost_m) {
                    MapResult r;
                    r.status =
                        coral::Status::Timeout("no reply from coral-server within the timeout");
                    promise.set_value(std::move(r));
                }
                lock.lock();
                continue;
            }
            changed.wait_until(lock, next);
        }
    }

    // The answer to a request this identity may not send (no writer: security permissions).
    template <typename Result, typename Request>
    static std::future<Result> Refused(const Request&) {
        std::promise<Result> promise;
        Result r;
        r.status = coral::Status::Denied(
            "this client's DDS Security permissions do not allow sending this request");
        promise.set_value(std::move(r));
        return promise.get_future();
    }

    // Registers the request under a fresh id, writes it, and keeps its sample identity for
    // matching the reply. `prepare` runs under the lock (read-your-writes stamps).
    template <typename Result, typename Request, typename WriterT, typename Prepare>
    std::future<Result> Send(std::map<uint64_t, Pending<Result>>& pending_map, WriterT& writer,
                             Request& request, std::chrono::milliseconds timeout, Prepare prepare) {
        if (!writer) return Refused<Result>(request);
        std::future<Result> future;
        uint64_t id;
        {
            std::lock_guard<std::mutex> lock(mutex);
            id = next_request_id++;
            auto& pending = pending_map[id];
            prepare(request, pending);
            pending.sent = SteadyClock::now();
            pending.deadline = SaturatingAdd(pending.sent, timeout);
            future = pending.promise.get_future();
        }
        request.request_id(id);
        changed.notify_all();
        SampleIdentity identity;
        const bool written = writer->Write(request, &identity);
        std::unique_lock<std::mutex> lock(mutex);
        auto it = pending_map.find(id);
        if (it == pending_map.end()) return future;  // already answered
        if (written) {
            it->second.identity = identity;
            return future;
        }
        Result r;
        r.status = coral::Status::Internal("DDS write of the request failed");
        auto promise = std::move(it->second.promise);
        pending_map.erase(it);
        lock.unlock();
        promise.set_value(std::move(r));
        return future;
    }

    std::future<RecognizeResult> SendRecognize(const std::string& robot, uint32_t k,
                                               uint32_t deadline_ms,
                                               std::chrono::milliseconds timeout) {
        msg::RecognizeRequest request;
        request.client_id(client_id);
        request.robot_id(robot);
        request.k(k);
        request.deadline_ms(deadline_ms);
        return Send(recognize_pending, recognize_writer, request, timeout,
                    [&](msg::RecognizeRequest& r, Pending<RecognizeResult>& pending) {
                        pending.k = static_cast<int>(k);
                        // One reply per addressed partition (a server each), unless fewer
                        // servers are matched: those that are may answer.
                        if (current_partitions.size() > 1) {
                            const int matched = recognize_writer->MatchedReaders();
                            pending.expected =
                                std::min<size_t>(current_partitions.size(),
                                                 static_cast<size_t>(std::max(1, matched)));
                        }
                        auto pub = published.find(robot);
                        if (pub == published.end()) return;
                        r.min_scan_stamp(msgconv::TimeToMsg(pub->second.scan));
                        r.min_camera_stamp(msgconv::TimeToMsg(pub->second.camera));
                    });
    }

    std::future<MapResult> SendMap(msg::MapOperation op, const std::string& path,
                                   const std::string& robot, std::chrono::milliseconds timeout) {
        msg::MapRequest request;
        request.client_id(client_id);
        request.op(op);
        request.path(path);
        request.robot_id(robot);
        return Send(map_pending, map_writer, request, timeout,
                    [](msg::MapRequest&, Pending<MapResult>&) {});
    }

    // Addresses the partitions the pose of a scan selects (docs/fleet.md); after a switch waits
    // (bounded) until the writers have matched a reader per partition, so the sample about to be
    // written reaches the servers that will answer.
    coral::Status FollowPose(const Eigen::Isometry3d& T_world_lidar) {
        if (config.regions.regions.empty()) return coral::Status::Ok();
        const Eigen::Vector2d xy = T_world_lidar.translation().head<2>();
        auto wanted = SelectPartitions(config.regions, config.partitions, xy);
        std::lock_guard<std::mutex> switching(partition_mutex);
        {
            std::lock_guard<std::mutex> lock(mutex);
            if (wanted == current_partitions) return coral::Status::Ok();
        }
        if (!participant->SetPublishPartitions(group, wanted))
            return coral::Status::Internal("Fast DDS refused to change the publisher's partitions");
        {
            std::lock_guard<std::mutex> lock(mutex);
            current_partitions = wanted;
        }
        const auto until =
            SteadyClock::now() + std::chrono::milliseconds(config.partition_match_wait_ms);
        const int want = static_cast<int>(wanted.size());
        auto matched = [want](const auto& w) { return !w || w->MatchedReaders() >= want; };
        while (SteadyClock::now() < until &&
               !(matched(scan_writer) && matched(camera_writer) && matched(recognize_writer)))
            std::this_thread::sleep_for(std::chrono::milliseconds(5));
        return coral::Status::Ok();
    }
};

Client::Client(const ClientConfig& config) : impl_(std::make_unique<Impl>()) {
    Impl& s = *impl_;
    s.config = config;
    s.client_id = config.client_id.empty() ? DefaultClientId() : config.client_id;
    if (coral::Status v = ValidateRegionTable(config.regions); !v.ok())
        throw std::runtime_error("ClientConfig.regions: " + v.message());
    s.participant = std::make_unique<dds::Participant>(config.domain, "coral-client " + s.client_id,
                                                       config.transport, config.security);
    const auto topics = dds::Topics::WithPrefix(config.topic_prefix);
    // Every coral endpoint in one group: its subscriber in every partition the client may
    // address (replies and statuses of all its servers), its publisher where the pose says.
    s.current_partitions = AllPartitions(config.regions, config.partitions);
    if (!s.current_partitions.empty())
        s.group = s.participant->AddGroup(s.current_partitions, s.current_partitions);
    const dds::Participant::Group g = s.group;
    // With security, the permissions decide which endpoints this identity may have (a robot
    // sends no map requests, an admin no scans): a denied one stays null.
    auto optional = [&](auto create) -> decltype(create()) {
        if (!config.security.enabled) return create();
        try {
            return create();
        } catch (const std::runtime_error&) {
            return nullptr;
        }
    };
    s.scan_writer = optional([&] {
        return s.participant->CreateWriter<msg::ScanWithPosePubSubType>(
            topics.scan, dds::ReliableWriterQos(8), g);
    });
    s.camera_writer = optional([&] {
        return s.participant->CreateWriter<msg::CameraFramePubSubType>(
            topics.camera, dds::ReliableWriterQos(8), g);
    });
    s.recognize_writer = optional([&] {
        return s.participant->CreateWriter<msg::RecognizeRequestPubSubType>(
            topics.recognize_request, dds::ReliableWriterQos(256), g);
    });
    s.map_writer = optional([&] {
        return s.participant->CreateWriter<msg::MapRequestPubSubType>(
            topics.map_request, dds::ReliableWriterQos(64), g);
    });
    s.recognize_reader = optional([&] {
        return s.participant->CreateReader<msg::RecognizeReplyPubSubType>(
            topics.recognize_reply, dds::ReliableReaderQos(256),
            [&s](msg::RecognizeReply&& m, const dds::SampleInfo& info) {
                s.OnRecognizeReply(m, info);
            },
            nullptr, g);
    });
    s.map_reader = optional([&] {
        return s.participant->CreateReader<msg::MapReplyPubSubType>(
            topics.map_reply, dds::ReliableReaderQos(64),
            [&s](msg::MapReply&& m, const dds::SampleInfo& info) { s.OnMapReply(m, info); },
            nullptr, g);
    });
    auto status_qos = dds::ReliableReaderQos(1);
    status_qos.durability().kind = eprosima::fastdds::dds::TRANSIENT_LOCAL_DURABILITY_QOS;
    s.status_reader = optional([&] {
        return s.participant->CreateReader<msg::ServerStatusPubSubType>(
            topics.status, status_qos,
            [&s](msg::ServerStatus&& m, const dds::SampleInfo& info) { s.OnStatus(m, info); },
            nullptr, g);
    });
    s.reaper = std::thread([&s] { s.Reap(); });
}

Client::~Client() {
    Impl& s = *impl_;
    // Readers first: no callback may run while the rest is torn down.
    s.status_reader.reset();
    s.map_reader.reset();
    s.recognize_reader.reset();
    {
        std::lock_guard<std::mutex> lock(s.mutex);
        s.stopping = true;
    }
    s.changed.notify_all();
    s.reaper.join();
    for (auto& [id, p] : s.recognize_pending) {
        RecognizeResult r;
        r.request_id = id;
        r.status = coral::Status::Internal("client destroyed before the reply arrived");
        p.promise.set_value(std::move(r));
    }
    for (auto& [id, p] : s.map_pending) {
        MapResult r;
        r.status = coral::Status::Internal("client destroyed before the reply arrived");
        p.promise.set_value(std::move(r));
    }
    s.map_writer.reset();
    s.recognize_writer.reset();
    s.camera_writer.reset();
    s.scan_writer.reset();
    s.participant.reset();
}

const std::string& Client::client_id() const { return impl_->client_id; }

std::vector<std::string> Client::partitions() const {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    return impl_->current_partitions;
}

std::vector<ServerStatusInfo> Client::Servers() const {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    std::vector<ServerStatusInfo> all;
    for (const auto& [id, status] : impl_->servers) all.push_back(status);
    return all;
}

bool Client::WaitForServer(std::chrono::milliseconds timeout) {
    Impl& s = *impl_;
    const auto until = SteadyClock::now() + timeout;
    for (;;) {
        // An endpoint this identity may not have (security permissions) is not waited for.
        auto writer = [](const auto& w) { return !w || w->MatchedReaders() > 0; };
        auto reader = [](const auto& r) { return !r || r->MatchedWriters() > 0; };
        if (writer(s.recognize_writer) && reader(s.recognize_reader) && writer(s.map_writer) &&
            reader(s.map_reader) && writer(s.scan_writer) && writer(s.camera_writer)) {
            std::lock_guard<std::mutex> lock(s.mutex);
            if (s.latest_status || !s.status_reader) return true;
        }
        if (SteadyClock::now() >= until) return false;
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
}

namespace {

msg::ScanWithPose ScanMessage(const std::string& robot, const Eigen::Isometry3d& T_world_lidar,
                              TimestampNs stamp, const PoseCovariance* covariance) {
    msg::ScanWithPose m;
    m.robot_id(robot);
    m.header().stamp(msgconv::TimeToMsg(stamp));
    m.header().frame_id("lidar");
    m.cloud().header(m.header());
    m.T_world_lidar(msgconv::PoseToMsg(T_world_lidar));
    m.has_covariance(covariance != nullptr);
    if (covariance) {
        for (int i = 0; i < 36; ++i) m.pose_covariance()[i] = (*covariance)(i / 6, i % 6);
    }
    return m;
}

}  // namespace

namespace {

// Writes a filled scan message and records its stamp for read-your-writes.
template <typename Impl>
coral::Status WriteScan(Impl& impl, const std::string& robot, msg::ScanWithPose& m,
                        TimestampNs stamp) {
    m.cloud().header(m.header());
    if (!impl.scan_writer)
        return coral::Status::Denied("this client's DDS Security permissions do not allow scans");
    if (!impl.scan_writer->Write(m)) return coral::Status::Internal("DDS write of the scan failed");
    std::lock_guard<std::mutex> lock(impl.mutex);
    auto& pub = impl.published[robot];
    pub.scan = std::max(pub.scan, stamp);
    return coral::Status::Ok();
}

}  // namespace

coral::Status Client::PublishScan(const std::string& robot,
                                  const pcl::PointCloud<pcl::PointXYZI>& cloud,
                                  const Eigen::Isometry3d& T_world_lidar, TimestampNs stamp,
                                  const PoseCovariance* covariance) {
    if (robot.empty()) return coral::Status::BadInput("robot id is empty");
    if (coral::Status s = impl_->FollowPose(T_world_lidar); !s.ok()) return s;
    msg::ScanWithPose m = ScanMessage(robot, T_world_lidar, stamp, covariance);
    client::PackCloud(cloud, m.cloud());
    return WriteScan(*impl_, robot, m, stamp);
}

coral::Status Client::PublishScan(const std::string& robot, const LidarCloud& cloud,
                                  const Eigen::Isometry3d& T_world_lidar, TimestampNs stamp,
                                  const PoseCovariance* covariance) {
    if (robot.empty()) return coral::Status::BadInput("robot id is empty");
    if (coral::Status s = impl_->FollowPose(T_world_lidar); !s.ok()) return s;
    msg::ScanWithPose m = ScanMessage(robot, T_world_lidar, stamp, covariance);
    msgconv::CloudToMsg(cloud, m.cloud());
    return WriteScan(*impl_, robot, m, stamp);
}

coral::Status Client::PublishCamera(const std::string& robot, const cv::Mat& image,
                                    const CameraIntrinsics& intrinsics,
                                    const Eigen::Isometry3d& T_lidar_camera, TimestampNs stamp) {
    if (robot.empty()) return coral::Status::BadInput("robot id is empty");
    if (!impl_->camera_writer)
        return coral::Status::Denied(
            "this client's DDS Security permissions do not allow camera frames");
    msg::CameraFrame m;
    m.robot_id(robot);
    m.header().stamp(msgconv::TimeToMsg(stamp));
    m.header().frame_id("camera");
    if (coral::Status s = msgconv::ImageToMsg(image, "", m.image()); !s.ok()) return s;
    m.image().header(m.header());
    msgconv::IntrinsicsToMsg(intrinsics, m.camera_info());
    m.camera_info().header(m.header());
    m.T_lidar_camera(msgconv::PoseToMsg(T_lidar_camera));
    if (!impl_->camera_writer->Write(m))
        return coral::Status::Internal("DDS write of the camera frame failed");
    std::lock_guard<std::mutex> lock(impl_->mutex);
    auto& pub = impl_->published[robot];
    pub.camera = std::max(pub.camera, stamp);
    return coral::Status::Ok();
}

std::future<RecognizeResult> Client::Recognize(const std::string& robot, int k,
                                               std::chrono::milliseconds timeout) {
    int64_t server_max = 60000;  // the server default, until its ServerStatus says otherwise
    {
        std::lock_guard<std::mutex> lock(impl_->mutex);
        if (impl_->latest_status && impl_->latest_status->max_deadline_ms > 0)
            server_max = impl_->latest_status->max_deadline_ms;
    }
    const auto deadline_ms =
        static_cast<uint32_t>(std::clamp<int64_t>(timeout.count(), 1, server_max));
    return impl_->SendRecognize(robot, static_cast<uint32_t>(std::max(k, 0)), deadline_ms, timeout);
}

std::future<RecognizeResult> Client::RecognizeRaw(const std::string& robot, uint32_t k,
                                                  uint32_t deadline_ms,
                                                  std::chrono::milliseconds timeout) {
    return impl_->SendRecognize(robot, k, deadline_ms, timeout);
}

std::future<MapResult> Client::LoadMap(const std::string& path, std::chrono::milliseconds timeout) {
    return impl_->SendMap(msg::MAP_LOAD, path, "", timeout);
}

std::future<MapResult> Client::SaveMap(const std::string& path, std::chrono::milliseconds timeout) {
    return impl_->SendMap(msg::MAP_SAVE, path, "", timeout);
}

std::future<MapResult> Client::AddCurrentPlace(const std::string& robot,
                                               std::chrono::milliseconds timeout) {
    return impl_->SendMap(msg::MAP_ADD_CURRENT, "", robot, timeout);
}

std::future<MapResult> Client::MapInfo(std::chrono::milliseconds timeout) {
    return impl_->SendMap(msg::MAP_INFO, "", "", timeout);
}

Result<ServerStatusInfo> Client::Status(std::chrono::milliseconds timeout) {
    std::unique_lock<std::mutex> lock(impl_->mutex);
    if (!impl_->changed.wait_for(lock, timeout, [&] { return impl_->latest_status.has_value(); })) {
        return coral::Status::Timeout("no ServerStatus received within " +
                                      std::to_string(timeout.count()) + " ms");
    }
    return *impl_->latest_status;
}

}  // namespace coral
