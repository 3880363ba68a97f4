// Regression tests of issue 12 (crash, hang and data-loss defects): coral::server::Server
// in-process on DDS loopback, a coral::Client as the real robot and a raw DDS participant as a
// peer built on another stack that sends what the client library never would. After every bad
// input the server must answer the next good request. DDS domain 66.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <future>
#include <map>
#include <optional>
#include <thread>

#include "client/Client.hpp"
#include "common/core/Checksum.hpp"
#include "common/map/PlaceMap.hpp"
#include "coralPubSubTypes.h"
#include "idl/convert/MsgConvert.hpp"
#include "idl/dds/Participant.hpp"
#include "idl/dds/Topics.hpp"
#include "server/Server.hpp"
#include "tests/integration/InProcessDoubles.hpp"
#include "tests/integration/RawPeer.hpp"
#include "tests/unit/ServerDoubles.hpp"

namespace coral {
namespace {

namespace fs = std::filesystem;
namespace msg = coral::msg;
using namespace std::chrono_literals;
using testing::At;
using testing::LineMap;
using testing::Loopback;
using testing::RawPeer;
using testing::ScanMsg;
constexpr int kDomain = 66;

// The pose-only source with two test hooks: a scan whose first point has x == 666 throws (a
// defect deep in integration), and every scan can be made slow (integration falling behind).
class HookedSource : public testing::PoseOnlySource {
  public:
    static inline std::atomic<int> delay_ms{0};
    Status AddScan(PointView cloud, const Eigen::Isometry3d& T, TimestampNs stamp,
                   const PoseCovariance* cov) override {
        if (!cloud.empty() && cloud[0].x == 666.f) throw std::runtime_error("poisoned scan");
        if (delay_ms > 0) std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms.load()));
        return PoseOnlySource::AddScan(cloud, T, stamp, cov);
    }
};

// A topic type whose writer puts raw bytes on the wire (the CDR encapsulation header
// included): what a broken or hostile peer can send under a coral type's name. `data` is a
// std::vector<uint8_t>.
template <typename PubSub>
class RawBytesType : public PubSub {
  public:
    bool serialize(void* data, eprosima::fastrtps::rtps::SerializedPayload_t* payload) override {
        const auto& bytes = *static_cast<const std::vector<uint8_t>*>(data);
        if (payload->max_size < bytes.size()) return false;
        std::memcpy(payload->data, bytes.data(), bytes.size());
        payload->length = static_cast<uint32_t>(bytes.size());
        payload->encapsulation = CDR_LE;
        return true;
    }
    std::function<uint32_t()> getSerializedSizeProvider(void* data) override {
        const size_t n = static_cast<const std::vector<uint8_t>*>(data)->size();
        return [n] { return static_cast<uint32_t>(n); };
    }
};

// Malformed serializations of a valid message m: cut in half, an unknown encapsulation, its
// first string's length made 4 GB, and a valid header followed by noise.
template <typename PubSub>
std::vector<std::vector<uint8_t>> MalformedSamples(const typename PubSub::type& m) {
    PubSub type;
    eprosima::fastrtps::rtps::SerializedPayload_t payload(
        type.getSerializedSizeProvider(const_cast<typename PubSub::type*>(&m))());
    EXPECT_TRUE(type.serialize(const_cast<typename PubSub::type*>(&m), &payload));
    const std::vector<uint8_t> good(payload.data, payload.data + payload.length);
    std::vector<std::vector<uint8_t>> bad;
    bad.emplace_back(good.begin(), good.begin() + good.size() / 2);
    bad.push_back(good);
    bad.back()[0] = bad.back()[1] = 0x7f;
    bad.push_back(good);
    std::memset(bad.back().data() + 4, 0xff, 4);
    bad.emplace_back(good.begin(), good.begin() + 4);
    for (int i = 0; i < 64; ++i) bad.back().push_back(static_cast<uint8_t>(37 * i + 11));
    return bad;
}

class ServiceDefects : public ::testing::Test {
  protected:
    void SetUp() override {
        HookedSource::delay_ms = 0;
        dir_ = fs::temp_directory_path() / ("coral_defects_" + std::to_string(::getpid()));
        fs::remove_all(dir_);
        fs::create_directories(dir_ / "maps");
        ASSERT_TRUE(SavePlaceMap(LineMap(20, 0.0), (dir_ / "maps" / "a.map").string()).ok());
        config_.model_path = "fake";
        config_.domain = kDomain;
        config_.server_id = "defects";
        config_.topic_prefix = "coral_defects_" + std::to_string(::getpid());
        config_.map_path = (dir_ / "maps" / "a.map").string();
        config_.allowed_map_dirs = {(dir_ / "maps").string()};
        config_.transport = Loopback();
        config_.index.kind = "linear";
    }
    void TearDown() override {
        peer_.reset();
        client_.reset();
        server_.reset();
        fs::remove_all(dir_);
    }
    void Start() {
        server_ =
            std::make_unique<server::Server>(config_, std::make_shared<testing::FakeModel>(0ms),
                                             [] { return std::make_unique<HookedSource>(); });
        ClientConfig cc;
        cc.domain = kDomain;
        cc.topic_prefix = config_.topic_prefix;
        cc.transport = Loopback();
        client_ = std::make_unique<Client>(cc);
        ASSERT_TRUE(client_->WaitForServer(10s));
        peer_ = std::make_unique<RawPeer>(kDomain, config_.topic_prefix);
        ASSERT_TRUE(peer_->WaitMatched(10s));
    }
    // The real robot: a scan at place `place` of the line map, then a read-your-writes query
    // that must name that place.
    void ExpectServes(const std::string& robot, int place, TimestampNs stamp) {
        ASSERT_TRUE(client_
                        ->PublishScan(robot, {LidarPoint{1.f, 0.f, 0.f, 0.f}},
                                      At(10.0 * place + 1.0, 0.0), stamp)
                        .ok());
        RecognizeResult r = client_->Recognize(robot, 1, 10s).get();
        ASSERT_TRUE(r.status.ok()) << r.status.ToString();
        ASSERT_EQ(r.matches.size(), 1u);
        EXPECT_EQ(r.matches[0].place_id, place) << "answered from a stale scan";
    }

    fs::path dir_;
    server::ServerConfig config_;
    std::unique_ptr<server::Server> server_;
    std::unique_ptr<Client> client_;
    std::unique_ptr<RawPeer> peer_;
};

// Item 1: a 3-byte mono16 frame (1 x 1 pixel, step 3) made cv::Mat throw on the ingest thread.
TEST_F(ServiceDefects, AMono16FrameWithAnOddStepIsRefusedAndTheServerServes) {
    Start();
    peer_->Write(ScanMsg("peer-robot", 1000, At(50, 0)));
    msg::CameraFrame frame;
    frame.robot_id("peer-robot");
    frame.header().stamp(msgconv::TimeToMsg(2000));
    frame.image().encoding("mono16");
    frame.image().width(1);
    frame.image().height(1);
    frame.image().step(3);
    frame.image().data().assign(3, 0x7f);
    CameraIntrinsics k;
    k.width = k.height = 1;
    k.K << 1, 0, 0.5, 0, 1, 0.5, 0, 0, 1;
    msgconv::IntrinsicsToMsg(k, frame.camera_info());
    frame.T_lidar_camera(msgconv::PoseToMsg(Eigen::Isometry3d::Identity()));
    peer_->Write(frame);
    // The peer's own read-your-writes request for that frame is told why, naming the field.
    auto reply = peer_->Ask("peer-robot", 1000, 2000, 10s);
    ASSERT_TRUE(reply.has_value());
    EXPECT_EQ(reply->status(), msg::STATUS_BAD_INPUT) << reply->message();
    EXPECT_NE(reply->message().find("image.step"), std::string::npos) << reply->message();
    ExpectServes("r1", 3, 1000);
    auto again = peer_->Ask("peer-robot", 1000, 0, 10s);
    ASSERT_TRUE(again.has_value());
    EXPECT_EQ(again->status(), msg::STATUS_OK) << again->message();
}

// Item 1: an exception thrown while integrating a scan ended the process (std::terminate).
TEST_F(ServiceDefects, AnExceptionWhileIntegratingIsAnsweredAndSurvived) {
    Start();
    ExpectServes("r1", 2, 1000);
    ASSERT_TRUE(
        client_->PublishScan("r1", {LidarPoint{666.f, 0.f, 0.f, 0.f}}, At(90, 0), 2000).ok());
    RecognizeResult poisoned = client_->Recognize("r1", 1, 10s).get();
    EXPECT_EQ(poisoned.status.code(), StatusCode::kInternal) << poisoned.status.ToString();
    ExpectServes("r1", 7, 3000);
}

// Item 3: 300 invented robot ids held all 16 slots, so a real robot got NOT_READY.
TEST_F(ServiceDefects, ThreeHundredInventedRobotIdsDoNotLockOutARealRobot) {
    Start();
    std::atomic<bool> done{false};
    std::thread fakes([&] {
        for (int i = 0; i < 300; ++i)
            peer_->Write(ScanMsg("fake" + std::to_string(i), 1000 + i, At(i, 0)));
        done = true;
    });
    // The real robot streams at 10 Hz and queries after every scan while the fakes arrive.
    int ok = 0;
    for (int i = 0; i < 20; ++i) {
        const auto next = std::chrono::steady_clock::now() + 100ms;
        const int place = i % 20;
        ASSERT_TRUE(client_
                        ->PublishScan("real", {LidarPoint{1.f, 0.f, 0.f, 0.f}},
                                      At(10.0 * place + 1.0, 0.0), 1000 + i)
                        .ok());
        RecognizeResult r = client_->Recognize("real", 1, 10s).get();
        EXPECT_TRUE(r.status.ok()) << i << ": " << r.status.ToString();
        ok += r.status.ok() && !r.matches.empty() && r.matches[0].place_id == place;
        std::this_thread::sleep_until(next);
    }
    fakes.join();
    EXPECT_EQ(ok, 20);
    EXPECT_TRUE(done);
    // One participant holds at most its share; the others were refused and say why.
    auto status = client_->Status(5s);
    ASSERT_TRUE(status.ok());
    EXPECT_LE(status->robots.size(), 1u + config_.sessions.max_per_participant);
    auto fake = peer_->Ask("fake299", 1299, 0, 10s);
    ASSERT_TRUE(fake.has_value());
    EXPECT_NE(fake->message().find("max_per_participant"), std::string::npos) << fake->message();
}

// Item 3: the 17th robot's request parked the worker for sync_wait_ms and then said "no scans
// yet"; it must be answered at once with the limit, and other robots must not wait behind it.
TEST_F(ServiceDefects, ARobotWithoutASessionIsToldWhyAtOnce) {
    config_.sessions.max_robots = 2;
    config_.queue.sync_wait_ms = 3000;
    Start();
    ExpectServes("a", 1, 1000);
    ExpectServes("b", 2, 1000);
    ASSERT_TRUE(client_->PublishScan("c", {LidarPoint{1.f, 0.f, 0.f, 0.f}}, At(31, 0), 1000).ok());
    auto refused = client_->Recognize("c", 1, 10s);
    auto other = client_->Recognize("a", 1, 10s);
    RecognizeResult c = refused.get();
    EXPECT_TRUE(c.replied);
    EXPECT_EQ(c.status.code(), StatusCode::kOverloaded) << c.status.ToString();
    EXPECT_NE(c.status.message().find("max_robots"), std::string::npos) << c.status.message();
    EXPECT_LT(c.latency_ms, 2500.0) << "parked for sync_wait_ms";
    RecognizeResult a = other.get();
    EXPECT_TRUE(a.status.ok()) << a.status.ToString();
    EXPECT_LT(a.latency_ms, 2500.0);
    // A request for a robot whose first scan is still on the way waits (parked) for
    // sync_wait_ms without holding the one worker: other robots are served meanwhile.
    const auto asked = std::chrono::steady_clock::now();
    auto unknown =
        std::async(std::launch::async, [&] { return peer_->Ask("never-seen", 5000, 0, 10s); });
    std::this_thread::sleep_for(200ms);  // the request is parked by now
    for (int i = 0; i < 5; ++i) {
        ExpectServes("b", 4 + i, 2000 + i);
        EXPECT_LT(std::chrono::steady_clock::now() - asked, 2500ms)
            << "waited behind the parked one";
    }
    auto never = unknown.get();
    ASSERT_TRUE(never.has_value());
    EXPECT_EQ(never->status(), msg::STATUS_NOT_READY) << never->message();
    EXPECT_GE(std::chrono::steady_clock::now() - asked, 2500ms);  // it did wait its sync_wait_ms
}

// Item 4: a flood filled the lane, the real robot's scan was dropped, and the drop counted as
// handled, so its read-your-writes request was answered OK from the previous scan.
TEST_F(ServiceDefects, AFloodDoesNotMakeARealRobotsRequestStale) {
    config_.sessions.ingest_queue_per_robot = 2;
    config_.sessions.ingest_queue_per_thread = 8;
    Start();
    HookedSource::delay_ms = 2;  // integration is the bottleneck
    std::atomic<bool> stop{false};
    LidarCloud nan_cloud(20000, LidarPoint{NAN, NAN, NAN, 0.f});  // passes the layout checks
    std::thread flood([&] {
        int i = 0;
        while (!stop) {
            ++i;
            // Invalid under the real robot's id (refused before queueing: another participant's
            // data never touches its session), and heavy no-finite-point scans under its own.
            msg::ScanWithPose bad = ScanMsg("real", 1000000 + i, At(0, 0));
            bad.cloud().data().resize(3);
            peer_->Write(bad);
            peer_->Write(ScanMsg("flood" + std::to_string(i % 3), 1000 + i, At(0, 0), nan_cloud));
            peer_->Write(ScanMsg("flood" + std::to_string(i % 3), 1000 + i, At(0, 0)));
            // Two queued scans a millisecond against 2 ms to integrate one: the lanes stay
            // full. Unpaced, the flood's backlog in the transport (participants of one process
            // talk through it, docs/reliability.md) held the real robot's scan past its wait.
            std::this_thread::sleep_for(1ms);
        }
    });
    for (int i = 0; i < 15; ++i) ExpectServes("real", i, 1000 + i);
    stop = true;
    flood.join();
    // The flood's invalid scans may still be on the way (a loaded machine ran the 15 queries
    // before they arrived): wait for the first refusal rather than read the counter at once.
    const auto until = std::chrono::steady_clock::now() + 10s;
    while (server_->counters().scans_refused == 0 && std::chrono::steady_clock::now() < until)
        std::this_thread::sleep_for(10ms);
    EXPECT_GT(server_->counters().scans_refused, 0u);
}

// A map file of `n` places, for loads that take a while.
void WriteBigMap(const fs::path& path, int n) {
    ASSERT_TRUE(SavePlaceMap(LineMap(n, 5.0), path.string()).ok());
}

// Item 5: ADD_CURRENT during a background LOAD was acknowledged and then discarded by the
// LOAD's swap; SAVE during a LOAD wrote the map about to be replaced.
TEST_F(ServiceDefects, AddCurrentAndSaveDuringALoadAreRefusedNotLost) {
    const fs::path big = dir_ / "maps" / "big.map";
    WriteBigMap(big, 400000);
    Start();
    ExpectServes("r1", 5, 1000);
    auto load = client_->LoadMap(big.string(), 60s);
    auto add = client_->AddCurrentPlace("r1", 60s);
    auto save = client_->SaveMap((dir_ / "maps" / "during.map").string(), 60s);
    MapResult added = add.get();
    MapResult saved = save.get();
    MapResult loaded = load.get();
    ASSERT_TRUE(loaded.status.ok()) << loaded.status.ToString();
    MapResult info = client_->MapInfo(10s).get();
    if (added.status.ok()) {
        EXPECT_EQ(info.num_places, 400001u) << "an acknowledged place was lost";
    } else {
        EXPECT_EQ(added.status.code(), StatusCode::kOverloaded) << added.status.ToString();
        EXPECT_NE(added.status.message().find("LOAD"), std::string::npos);
        EXPECT_EQ(info.num_places, 400000u);
    }
    if (!saved.status.ok()) {
        EXPECT_EQ(saved.status.code(), StatusCode::kOverloaded) << saved.status.ToString();
    }
    // The load ran long enough that at least one of them met it.
    EXPECT_TRUE(!added.status.ok() || !saved.status.ok());
    // After the LOAD both work again.
    EXPECT_TRUE(client_->AddCurrentPlace("r1", 30s).get().status.ok());
    EXPECT_EQ(client_->MapInfo(10s).get().num_places, info.num_places + 1);
}

// Item 2: a remote LOAD of a sparse 1 TB file inside an allowed folder died in std::bad_alloc.
TEST_F(ServiceDefects, AHugeSparseMapFileIsRefusedAndTheOldMapKept) {
    const fs::path sparse = dir_ / "maps" / "sparse.map";
    {
        const int fd = ::open(sparse.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        ASSERT_GE(fd, 0);
        // A valid-looking header whose declared size matches the (sparse) file.
        const uint64_t size = uint64_t{1} << 40;
        char header[40] = {'C', 'O', 'R', 'A', 'L', 'M', 'A', 'P'};
        const uint32_t version = 1, dim = 4;
        const uint64_t count = 1000;
        std::memcpy(header + 8, &version, 4);
        std::memcpy(header + 12, &dim, 4);
        std::memcpy(header + 16, &count, 8);
        std::memcpy(header + 32, &size, 8);
        ASSERT_EQ(::write(fd, header, sizeof(header)), 40);
        const int rc = ::ftruncate(fd, static_cast<off_t>(size));
        ::close(fd);
        if (rc != 0) GTEST_SKIP() << "this filesystem refuses a 1 TB sparse file";
    }
    Start();
    ExpectServes("r1", 3, 1000);
    MapResult load = client_->LoadMap(sparse.string(), 30s).get();
    EXPECT_EQ(load.status.code(), StatusCode::kBadInput) << load.status.ToString();
    EXPECT_NE(load.status.message().find("limit"), std::string::npos) << load.status.message();
    EXPECT_EQ(load.num_places, 20u);  // the old map
    ExpectServes("r1", 4, 2000);
    fs::remove(sparse);
}

TEST_F(ServiceDefects, MapMaxBytesRefusesALargerMap) {
    WriteBigMap(dir_ / "maps" / "medium.map", 1000);  // ~130 kB
    config_.map_max_bytes = 64 * 1024;
    Start();
    MapResult load = client_->LoadMap((dir_ / "maps" / "medium.map").string(), 30s).get();
    EXPECT_EQ(load.status.code(), StatusCode::kBadInput) << load.status.ToString();
    EXPECT_NE(load.status.message().find("65536"), std::string::npos) << load.status.message();
    ExpectServes("r1", 2, 1000);
}

// Item 7: LOAD accepted NaN descriptors (the top-k comparator then broke and SAVE refused the
// map forever).
TEST_F(ServiceDefects, ANaNDescriptorMapFileIsRefused) {
    const fs::path path = dir_ / "maps" / "nan.map";
    PlaceMap map = LineMap(20, 2.0);
    ASSERT_TRUE(SavePlaceMap(map, path.string()).ok());
    std::string bytes;
    {
        std::ifstream in(path, std::ios::binary);
        bytes.assign(std::istreambuf_iterator<char>(in), {});
    }
    // Header, fingerprint and the format-2 geometry window (docs/map.md) come first.
    const size_t first_descriptor =
        40 + 2 + map.model_fingerprint.size() + 30;  // + the geometry window
    const float nan = std::numeric_limits<float>::quiet_NaN();
    std::memcpy(bytes.data() + first_descriptor + sizeof(float), &nan, 4);  // place 0, value 1
    const uint32_t crc = Crc32c(bytes.data(), bytes.size() - 4);
    std::memcpy(bytes.data() + bytes.size() - 4, &crc, 4);
    std::ofstream(path, std::ios::binary).write(bytes.data(), bytes.size());
    Start();
    MapResult load = client_->LoadMap(path.string(), 30s).get();
    EXPECT_EQ(load.status.code(), StatusCode::kBadInput) << load.status.ToString();
    EXPECT_NE(load.status.message().find("non-finite"), std::string::npos) << load.status.message();
    ExpectServes("r1", 6, 1000);
    EXPECT_TRUE(client_->SaveMap((dir_ / "maps" / "still.map").string(), 10s).get().status.ok());
}

// Issue 16: malformed serialized samples on the scan, camera and request topics (a peer that
// writes raw bytes under coral's type names) are dropped by the readers (SafeType) and the
// server serves the real robot next.
TEST_F(ServiceDefects, MalformedSerializedSamplesAreDroppedAndTheServerServes) {
    Start();
    dds::Participant garbage(kDomain, "garbage-peer", Loopback());
    const dds::Topics topics = dds::Topics::WithPrefix(config_.topic_prefix);
    auto scans = garbage.CreateWriter<RawBytesType<msg::ScanWithPosePubSubType>>(
        topics.scan, dds::ReliableWriterQos(64));
    auto frames = garbage.CreateWriter<RawBytesType<msg::CameraFramePubSubType>>(
        topics.camera, dds::ReliableWriterQos(64));
    auto requests = garbage.CreateWriter<RawBytesType<msg::RecognizeRequestPubSubType>>(
        topics.recognize_request, dds::ReliableWriterQos(64));
    const auto until = std::chrono::steady_clock::now() + 10s;
    while ((scans->MatchedReaders() == 0 || frames->MatchedReaders() == 0 ||
            requests->MatchedReaders() == 0) &&
           std::chrono::steady_clock::now() < until)
        std::this_thread::sleep_for(10ms);
    ASSERT_GT(requests->MatchedReaders(), 0);
    msg::CameraFrame frame;
    frame.robot_id("garbage-robot");
    msg::RecognizeRequest request;
    request.client_id("garbage");
    request.robot_id("garbage-robot");
    request.k(1);
    auto write = [](auto& writer, std::vector<std::vector<uint8_t>> samples) {
        for (int round = 0; round < 10; ++round)
            for (auto& bytes : samples) EXPECT_TRUE(writer->raw()->write(&bytes));
    };
    write(scans,
          MalformedSamples<msg::ScanWithPosePubSubType>(ScanMsg("garbage-robot", 1000, At(20, 0))));
    write(frames, MalformedSamples<msg::CameraFramePubSubType>(frame));
    write(requests, MalformedSamples<msg::RecognizeRequestPubSubType>(request));
    ExpectServes("r1", 4, 1000);
    ExpectServes("r1", 6, 2000);
}

// Item 7: the client overflowed sent + timeout for milliseconds::max() (an instant TIMEOUT) and
// clamped every deadline to 60 s whatever the server's max_deadline_ms.
TEST_F(ServiceDefects, ClientTimeoutsFollowTheServer) {
    config_.queue.max_deadline_ms = 1000;
    config_.queue.default_deadline_ms = 500;
    Start();
    ASSERT_TRUE(client_->PublishScan("r1", {LidarPoint{1.f, 0.f, 0.f, 0.f}}, At(21, 0), 1000).ok());
    RecognizeResult forever = client_->Recognize("r1", 1, std::chrono::milliseconds::max()).get();
    EXPECT_TRUE(forever.replied);
    EXPECT_TRUE(forever.status.ok()) << forever.status.ToString();
    RecognizeResult longer = client_->Recognize("r1", 1, 5s).get();  // 5 s > the server's 1 s
    EXPECT_TRUE(longer.status.ok()) << longer.status.ToString();
    auto status = client_->Status(5s);
    ASSERT_TRUE(status.ok());
    EXPECT_EQ(status->max_deadline_ms, 1000u);
}

// Item 1: a DDS listener callback that throws ended the process; now the sample is skipped.
TEST(DdsReaderGuard, ACallbackThatThrowsDoesNotStopTheReader) {
    dds::Participant participant(kDomain, "guard-test", Loopback());
    const std::string topic = "coral_guard_" + std::to_string(::getpid()) + "/scan";
    std::mutex m;
    std::condition_variable cv;
    std::vector<std::string> seen;
    auto reader = participant.CreateReader<msg::ScanWithPosePubSubType>(
        topic, dds::ReliableReaderQos(16), [&](msg::ScanWithPose&& s, const dds::SampleInfo&) {
            if (s.robot_id() == "throw") throw std::runtime_error("bad sample");
            std::lock_guard<std::mutex> lock(m);
            seen.push_back(s.robot_id());
            cv.notify_all();
        });
    auto writer =
        participant.CreateWriter<msg::ScanWithPosePubSubType>(topic, dds::ReliableWriterQos(16));
    const auto until = std::chrono::steady_clock::now() + 10s;
    while (writer->MatchedReaders() == 0 && std::chrono::steady_clock::now() < until)
        std::this_thread::sleep_for(10ms);
    msg::ScanWithPose a, b;
    a.robot_id("throw");
    b.robot_id("next");
    ASSERT_TRUE(writer->Write(a));
    ASSERT_TRUE(writer->Write(b));
    std::unique_lock<std::mutex> lock(m);
    ASSERT_TRUE(cv.wait_for(lock, 10s, [&] { return !seen.empty(); }));
    EXPECT_EQ(seen.front(), "next");
    lock.unlock();
    writer.reset();
    reader.reset();
}

}  // namespace
}  // namespace coral
