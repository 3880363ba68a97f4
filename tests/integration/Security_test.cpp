// DDS Security (docs/security.md), with a keystore made by scripts/make-keystore at test time:
// a participant without a certificate cannot discover coral-server, read camera frames or
// replies, or get a request answered, while a certified robot is served; map requests need the
// admin identity (DDS permissions first, the server's MapAuthorizer behind them); samples around
// the 64 KB boundary of Fast DDS 2.9's encryption bug (FACTS.md section 10) and of 1 MB arrive
// intact on encrypted topics. Skipped with a message where openssl is missing.

#include <atomic>

#include "coralPubSubTypes.h"
#include "idl/convert/MsgConvert.hpp"
#include "idl/dds/Participant.hpp"
#include "idl/dds/Topics.hpp"
#include "tests/integration/ServiceFixture.hpp"
#include "tests/support/WaitUntil.hpp"

namespace coral::testing {
namespace {

constexpr int kDomain = 71;
constexpr const char* kAdminSubject = "CN=coral-admin,O=CORAL";

fs::path KeystoreScript() {
    return fs::path(__FILE__).parent_path().parent_path().parent_path() / "scripts" /
           "make-keystore";
}

bool HaveOpenssl() { return Shell("command -v openssl > /dev/null 2>&1") == 0; }

// robot-1 has the robot permissions; rogue-robot was wrongly granted map requests; lost-robot's
// certificate is revoked, so every enclave (the server's too) holds a CRL listing it (the later
// runs reuse the CA, so all belong to one keystore).
bool MakeKeystore(const fs::path& dir) {
    const std::string script = KeystoreScript().string();
    const std::string log = " >> " + (dir.string() + ".log") + " 2>&1";
    const std::string ks = script + " --dir " + dir.string();
    return Shell(ks + " robot-1" + log) == 0 &&
           Shell(ks + " --grant-map-requests-to-robots rogue-robot" + log) == 0 &&
           Shell(ks + " lost-robot" + log) == 0 && Shell(ks + " --revoke lost-robot" + log) == 0;
}

dds::SecurityConfig Identity(const fs::path& keystore, const std::string& name) {
    dds::SecurityConfig s;
    s.enabled = true;
    s.enclave = (keystore / "enclaves" / name).string();
    return s;
}

ClientConfig SecureClient(const fs::path& keystore, const std::string& name) {
    ClientConfig c = LoopbackClient(kDomain);
    c.security = Identity(keystore, name);
    return c;
}

class Security : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        if (!HaveOpenssl()) return;
        data_ = ServiceData::Make("security");
        if (!data_) return;
        keystore_ = data_->dir / "keystore";
        keystore_ok_ = MakeKeystore(keystore_);
    }
    static void TearDownTestSuite() { data_.reset(); }

    void SetUp() override {
        if (!HaveOpenssl()) {
            GTEST_SKIP() << "openssl not found: scripts/make-keystore needs it";
        }
        ASSERT_TRUE(data_) << "fixture failed";
        ASSERT_TRUE(keystore_ok_) << "scripts/make-keystore failed; see " << keystore_ << ".log";
        const std::string security = "security: {enabled: true, enclave: " +
                                     (keystore_ / "enclaves" / "coral-server").string() +
                                     ", admin_subjects: ['" + kAdminSubject + "']}\n";
        server_ = std::make_unique<ServerProcess>(data_->WriteConfig(kDomain, security),
                                                  data_->dir / "server.log");
        robot_ = std::make_unique<Client>(SecureClient(keystore_, "robot-1"));
        ASSERT_TRUE(robot_->WaitForServer(30s)) << "secured server not found by a certified robot\n"
                                                << server_->State();
    }
    void TearDown() override {
        robot_.reset();
        if (server_) {
            EXPECT_EQ(server_->Kill(SIGINT), 0) << server_->Tail();
        }
    }

    static std::unique_ptr<ServiceData> data_;
    static fs::path keystore_;
    static bool keystore_ok_;
    std::unique_ptr<ServerProcess> server_;
    std::unique_ptr<Client> robot_;
};
std::unique_ptr<ServiceData> Security::data_;
fs::path Security::keystore_;
bool Security::keystore_ok_ = false;

TEST_F(Security, ParticipantWithoutCertificateSeesAndGetsNothing) {
    const auto topics = dds::Topics::WithPrefix(TestPrefix());
    // A plain participant listening on camera frames and replies.
    dds::Participant plain(kDomain, "eavesdropper", LoopbackClient(kDomain).transport);
    std::atomic<int> frames{0}, replies{0};
    auto camera = plain.CreateReader<msg::CameraFramePubSubType>(
        topics.camera, dds::ReliableReaderQos(4),
        [&](msg::CameraFrame&&, const dds::SampleInfo&) { ++frames; });
    auto reply = plain.CreateReader<msg::RecognizeReplyPubSubType>(
        topics.recognize_reply, dds::ReliableReaderQos(4),
        [&](msg::RecognizeReply&&, const dds::SampleInfo&) { ++replies; });

    // The certified robot is served: its frames reached the server and its reply came back, so
    // the plain readers had every chance to see both.
    ASSERT_TRUE(PublishFrames(*robot_, *data_->data, "robot-1", data_->RunAt(1).name, 3).ok());
    RecognizeResult served = robot_->Recognize("robot-1", 3, 20s).get();
    ASSERT_TRUE(served.status.ok()) << served.status.ToString();
    EXPECT_EQ(served.matches.size(), 3u);

    EXPECT_EQ(frames.load(), 0);
    EXPECT_EQ(replies.load(), 0);
    EXPECT_EQ(camera->MatchedWriters(), 0);
    EXPECT_EQ(reply->MatchedWriters(), 0);

    // A plain client (its own writers would match the plain readers above, so it comes after).
    Client stranger(LoopbackClient(kDomain));
    EXPECT_FALSE(stranger.WaitForServer(3s)) << "a participant without certificate found it";
    RecognizeResult refused = stranger.Recognize("robot-1", 3, 3s).get();
    EXPECT_FALSE(refused.replied) << refused.status.ToString();
    EXPECT_EQ(refused.status.code(), StatusCode::kTimeout);
    EXPECT_EQ(replies.load(), 0);
    // The server is still fine for the certified robot.
    EXPECT_TRUE(robot_->Recognize("robot-1", 1, 20s).get().status.ok());
}

// A stolen identity whose certificate was revoked (used without the CRL, as a thief would):
// the server's CRL (its enclave's crl.pem) fails its authentication, so it finds no server and
// gets no answer; the certified robot is served on.
TEST_F(Security, ARevokedIdentityIsShutOut) {
    const fs::path stolen = data_->dir / "stolen-enclave";
    fs::remove_all(stolen);
    fs::copy(keystore_ / "enclaves" / "lost-robot", stolen);
    ASSERT_TRUE(fs::exists(stolen / "crl.pem")) << "make-keystore --revoke wrote no crl.pem";
    fs::remove(stolen / "crl.pem");
    ClientConfig c = LoopbackClient(kDomain);
    c.security.enabled = true;
    c.security.enclave = stolen.string();
    Client thief(c);
    EXPECT_FALSE(thief.WaitForServer(4s)) << "a revoked certificate found the server";
    RecognizeResult refused = thief.Recognize("lost-robot", 3, 3s).get();
    EXPECT_FALSE(refused.replied) << refused.status.ToString();
    ASSERT_TRUE(PublishFrames(*robot_, *data_->data, "robot-1", data_->RunAt(1).name, 3).ok());
    EXPECT_TRUE(robot_->Recognize("robot-1", 1, 20s).get().status.ok());
}

TEST_F(Security, RobotMapRequestsAreRefusedAndTheAdminsSucceed) {
    // A robot's permissions have no map-request writer: refused before anything is sent.
    MapResult robot = robot_->LoadMap(data_->map_b.string(), 5s).get();
    EXPECT_FALSE(robot.replied);
    EXPECT_EQ(robot.status.code(), StatusCode::kDenied) << robot.status.ToString();

    // Permissions wrongly granting map requests to a robot: the server's MapAuthorizer refuses.
    Client rogue(SecureClient(keystore_, "rogue-robot"));
    ASSERT_TRUE(rogue.WaitForServer(30s));
    for (auto* op : {"load", "save"}) {
        MapResult r = std::string(op) == "load"
                          ? rogue.LoadMap(data_->map_b.string(), 20s).get()
                          : rogue.SaveMap((data_->maps_dir / "rogue.map").string(), 20s).get();
        ASSERT_TRUE(r.replied) << op;
        EXPECT_EQ(r.status.code(), StatusCode::kDenied) << op << ": " << r.status.ToString();
        EXPECT_NE(r.status.message().find("admin"), std::string::npos) << r.status.message();
        EXPECT_EQ(r.map_version, 1u) << op;
    }
    EXPECT_FALSE(fs::exists(data_->maps_dir / "rogue.map"));
    // INFO stays open to any certified participant the permissions let send it.
    EXPECT_TRUE(rogue.MapInfo(20s).get().status.ok());

    Client admin(SecureClient(keystore_, "coral-admin"));
    ASSERT_TRUE(admin.WaitForServer(30s));
    MapResult loaded = admin.LoadMap(data_->map_b.string(), 60s).get();
    ASSERT_TRUE(loaded.replied);
    EXPECT_TRUE(loaded.status.ok()) << loaded.status.ToString();
    EXPECT_EQ(loaded.map_version, 2u);
    // The admin identity sends no sensor data (permissions).
    EXPECT_EQ(admin.PublishScan("robot-1", LidarCloud(), Eigen::Isometry3d::Identity(), 1).code(),
              StatusCode::kDenied);
    // Robots go on being served from the new map.
    ASSERT_TRUE(PublishFrames(*robot_, *data_->data, "robot-1", data_->RunAt(1).name, 3).ok());
    RecognizeResult r = robot_->Recognize("robot-1", 1, 20s).get();
    EXPECT_TRUE(r.status.ok()) << r.status.ToString();
    EXPECT_EQ(r.map_version, 2u);
}

// Sample sizes around 64 KB and 1 MB between a robot and the server identity on the encrypted
// camera topic, over each transport (dds::Participant turns intra-process delivery off, so
// samples cross the transport).
class SecurityLargeSample : public ::testing::TestWithParam<dds::TransportKind> {
  protected:
    static void SetUpTestSuite() {
        if (!HaveOpenssl()) return;
        dir_ = fs::temp_directory_path() / ("coral_security_sizes_" + std::to_string(::getpid()));
        fs::remove_all(dir_);
        fs::create_directories(dir_);
        keystore_ok_ = MakeKeystore(dir_ / "keystore");
    }
    static void TearDownTestSuite() {
        if (!dir_.empty()) fs::remove_all(dir_);
    }
    static fs::path dir_;
    static bool keystore_ok_;
};
fs::path SecurityLargeSample::dir_;
bool SecurityLargeSample::keystore_ok_ = false;

// make-keystore --revoke refuses a folder without a CA, no names and an unknown enclave, naming
// what is wrong, and writes nothing.
TEST(MakeKeystore, RevokeRefusesWhatItCannotRevoke) {
    if (!HaveOpenssl()) GTEST_SKIP() << "openssl not found: scripts/make-keystore needs it";
    const fs::path ks = fs::temp_directory_path() / ("coral_revoke_" + std::to_string(::getpid()));
    fs::remove_all(ks);
    const std::string script = KeystoreScript().string() + " --dir " + ks.string();
    const std::string log = (ks.string() + ".log");
    auto run = [&](const std::string& args) {
        return Shell(script + args + " > " + log + " 2>&1");
    };
    auto said = [&] {
        std::ifstream in(log);
        return std::string(std::istreambuf_iterator<char>(in), {});
    };
    EXPECT_NE(run(" --revoke robot-1"), 0);
    EXPECT_NE(said().find("no CA"), std::string::npos) << said();
    ASSERT_EQ(run(" robot-1"), 0) << said();
    EXPECT_NE(run(" --revoke"), 0);
    EXPECT_NE(said().find("needs enclave names"), std::string::npos) << said();
    EXPECT_NE(run(" --revoke nobody"), 0);
    EXPECT_NE(said().find("no enclave"), std::string::npos) << said();
    EXPECT_FALSE(fs::exists(ks / "public" / "crl.pem"));
    EXPECT_EQ(run(" --revoke robot-1"), 0) << said();
    EXPECT_TRUE(fs::exists(ks / "enclaves" / "robot-1" / "crl.pem"));
    fs::remove_all(ks);
    fs::remove(log);
}

TEST_P(SecurityLargeSample, SizesAround64KBAndOneMBArriveEncrypted) {
    if (!HaveOpenssl()) {
        GTEST_SKIP() << "openssl not found: scripts/make-keystore needs it";
    }
    ASSERT_TRUE(keystore_ok_) << "scripts/make-keystore failed";
    const int domain = kDomain + 1 + static_cast<int>(GetParam());
    dds::TransportConfig transport;
    transport.kind = GetParam();
    transport.udp_interfaces = {"127.0.0.1"};
    const fs::path keystore = dir_ / "keystore";
    dds::Participant robot(domain, "robot", transport, Identity(keystore, "robot-1"));
    dds::Participant server(domain, "server", transport, Identity(keystore, "coral-server"));
    const std::string topic = TestPrefix() + "_sizes/camera";

    std::mutex mutex;
    std::condition_variable cv;
    std::vector<msg::CameraFrame> received;
    auto reader = server.CreateReader<msg::CameraFramePubSubType>(
        topic, dds::ReliableReaderQos(16), [&](msg::CameraFrame&& m, const dds::SampleInfo&) {
            std::lock_guard<std::mutex> lock(mutex);
            received.push_back(std::move(m));
            cv.notify_all();
        });
    auto writer = robot.CreateWriter<msg::CameraFramePubSubType>(topic, dds::ReliableWriterQos(16));
    ASSERT_TRUE(WaitUntil(
        [&] { return writer->MatchedReaders() == 1 && reader->MatchedWriters() == 1; }, 20s))
        << "certified writer and reader did not match";

    const std::vector<size_t> sizes = {60000, 63000, 64000, 64500,  65000,
                                       65536, 66000, 70000, 1 << 20};
    for (size_t i = 0; i < sizes.size(); ++i) {
        msg::CameraFrame m;
        m.robot_id("robot-1");
        m.header().stamp(msgconv::TimeToMsg(1000 + static_cast<int64_t>(i)));
        m.image().encoding("mono8");
        m.image().width(static_cast<uint32_t>(sizes[i]));
        m.image().height(1);
        m.image().step(static_cast<uint32_t>(sizes[i]));
        m.image().data().resize(sizes[i]);
        for (size_t b = 0; b < sizes[i]; ++b)
            m.image().data()[b] = static_cast<uint8_t>((b * 131 + i * 7) >> 3);
        ASSERT_TRUE(writer->Write(m)) << sizes[i] << " bytes";
        std::unique_lock<std::mutex> lock(mutex);
        ASSERT_TRUE(cv.wait_for(lock, 20s, [&] { return received.size() > i; }))
            << "a sample of " << sizes[i] << " image bytes did not arrive";
        EXPECT_TRUE(received[i].image().data() == m.image().data())
            << "a sample of " << sizes[i] << " image bytes arrived changed";
    }
}

INSTANTIATE_TEST_SUITE_P(Transports, SecurityLargeSample,
                         ::testing::Values(dds::TransportKind::kShmAndUdp,
                                           dds::TransportKind::kUdpOnly,
                                           dds::TransportKind::kShmOnly),
                         [](const auto& info) {
                             switch (info.param) {
                                 case dds::TransportKind::kShmOnly:
                                     return "shm";
                                 case dds::TransportKind::kUdpOnly:
                                     return "udp";
                                 default:
                                     return "shm_udp";
                             }
                         });

}  // namespace
}  // namespace coral::testing
