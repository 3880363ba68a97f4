// The validation audit of issue 16 item 2: every field of every incoming message with a rule is
// sent bad by a raw DDS peer (another stack's robot), the peer's request for that data (or the
// request itself) is answered BAD_INPUT naming the field, and the real robot is served right
// after. coral::server::Server in-process with the pose-only source double, DDS domain 70. The
// rules themselves are unit-tested in MsgConvert_test, RequestValidator_test and
// ServerSession_test; docs/reliability.md lists them.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <functional>

#include "client/Client.hpp"
#include "common/map/PlaceMap.hpp"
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
using testing::ScanMsg;
constexpr int kDomain = 70;
constexpr TimestampNs kSecond = 1000000000LL;

msg::CameraFrame GoodFrame(const std::string& robot, TimestampNs stamp) {
    msg::CameraFrame f;
    f.robot_id(robot);
    f.header().stamp(msgconv::TimeToMsg(stamp));
    EXPECT_TRUE(
        msgconv::ImageToMsg(cv::Mat(4, 6, CV_8UC3, cv::Scalar(1, 2, 3)), "bgr8", f.image()).ok());
    CameraIntrinsics k;
    k.width = 6;
    k.height = 4;
    k.K << 5, 0, 3, 0, 5, 2, 0, 0, 1;
    msgconv::IntrinsicsToMsg(k, f.camera_info());
    f.T_lidar_camera(msgconv::PoseToMsg(Eigen::Isometry3d::Identity()));
    return f;
}

struct BadScan {
    const char* field;  // what the reply's message must name
    std::function<void(msg::ScanWithPose&)> spoil;
};

struct BadFrame {
    const char* field;
    std::function<void(msg::CameraFrame&)> spoil;
};

class ServiceValidation : public ::testing::Test {
  protected:
    void SetUp() override {
        dir_ = fs::temp_directory_path() / ("coral_validation_" + std::to_string(::getpid()));
        fs::remove_all(dir_);
        fs::create_directories(dir_ / "maps");
        ASSERT_TRUE(
            SavePlaceMap(testing::LineMap(20, 0.0), (dir_ / "maps" / "a.map").string()).ok());
        config_.model_path = "fake";
        config_.domain = kDomain;
        config_.server_id = "validation";
        config_.topic_prefix = "coral_validation_" + std::to_string(::getpid());
        config_.map_path = (dir_ / "maps" / "a.map").string();
        config_.allowed_map_dirs = {(dir_ / "maps").string()};
        config_.transport = testing::Loopback();
        config_.index.kind = "linear";
        server_ = std::make_unique<server::Server>(
            config_, std::make_shared<testing::FakeModel>(0ms),
            [] { return std::make_unique<testing::PoseOnlySource>(); });
        ClientConfig cc;
        cc.domain = kDomain;
        cc.topic_prefix = config_.topic_prefix;
        cc.transport = testing::Loopback();
        client_ = std::make_unique<Client>(cc);
        ASSERT_TRUE(client_->WaitForServer(10s));
        peer_ = std::make_unique<testing::RawPeer>(kDomain, config_.topic_prefix);
        ASSERT_TRUE(peer_->WaitMatched(10s));
    }
    void TearDown() override {
        peer_.reset();
        client_.reset();
        server_.reset();
        fs::remove_all(dir_);
    }

    // The real robot: a scan at place `place` and a read-your-writes query naming that place.
    void ExpectServes(int place) {
        stamp_ += kSecond;
        ASSERT_TRUE(client_
                        ->PublishScan("real", {LidarPoint{1.f, 0.f, 0.f, 0.f}},
                                      At(10.0 * place + 1.0, 0.0), stamp_)
                        .ok());
        RecognizeResult r = client_->Recognize("real", 1, 10s).get();
        ASSERT_TRUE(r.status.ok()) << r.status.ToString();
        ASSERT_EQ(r.matches.size(), 1u);
        EXPECT_EQ(r.matches[0].place_id, place);
    }

    static void ExpectBadInput(const std::optional<msg::RecognizeReply>& reply,
                               const std::string& field) {
        ASSERT_TRUE(reply.has_value()) << "no reply";
        EXPECT_EQ(reply->status(), msg::STATUS_BAD_INPUT) << reply->message();
        EXPECT_NE(reply->message().find(field), std::string::npos)
            << "'" << reply->message() << "' does not name " << field;
    }

    fs::path dir_;
    server::ServerConfig config_;
    std::unique_ptr<server::Server> server_;
    std::unique_ptr<Client> client_;
    std::unique_ptr<testing::RawPeer> peer_;
    TimestampNs stamp_ = 1000 * kSecond;
};

TEST_F(ServiceValidation, EveryBadScanFieldIsNamedAndTheNextRequestServed) {
    const double nan = std::nan("");
    const std::vector<BadScan> cases = {
        {"robot_id", [](msg::ScanWithPose& m) { m.robot_id(std::string(200, 'r')); }},
        {"robot_id", [](msg::ScanWithPose& m) { m.robot_id("bad robot!"); }},
        {"T_world_lidar", [nan](msg::ScanWithPose& m) { m.T_world_lidar().position().x(nan); }},
        {"T_world_lidar", [](msg::ScanWithPose& m) { m.T_world_lidar().orientation().w(3.0); }},
        {"T_world_lidar", [](msg::ScanWithPose& m) { m.T_world_lidar().orientation().w(0.0); }},
        {"covariance",
         [nan](msg::ScanWithPose& m) {
             m.has_covariance(true);
             m.pose_covariance()[7] = nan;
         }},
        {"covariance",
         [](msg::ScanWithPose& m) {
             m.has_covariance(true);
             m.pose_covariance()[0] = -1.0;
         }},
        {"covariance",
         [](msg::ScanWithPose& m) {
             m.has_covariance(true);
             m.pose_covariance()[1] = 0.5;
         }},
        {"point_step", [](msg::ScanWithPose& m) { m.cloud().point_step(0); }},
        {"cloud.data", [](msg::ScanWithPose& m) { m.cloud().data().resize(3); }},
        {"row_step", [](msg::ScanWithPose& m) { m.cloud().row_step(1); }},
        {"points", [](msg::ScanWithPose& m) { m.cloud().width(2000000000u); }},
        {"big-endian", [](msg::ScanWithPose& m) { m.cloud().is_bigendian(true); }},
        {"'x' field", [](msg::ScanWithPose& m) { m.cloud().fields()[0].name("q"); }},
        {"datatype", [](msg::ScanWithPose& m) { m.cloud().fields()[1].datatype(99); }},
        {"offset", [](msg::ScanWithPose& m) { m.cloud().fields()[2].offset(4000); }},
        {"header.stamp of the scan is",
         [](msg::ScanWithPose& m) {
             const TimestampNs far = std::chrono::duration_cast<std::chrono::nanoseconds>(
                                         std::chrono::system_clock::now().time_since_epoch())
                                         .count() +
                                     3 * 86400 * kSecond;
             m.header().stamp(msgconv::TimeToMsg(far));
         }},
    };
    TimestampNs stamp = 2000 * kSecond;
    int index = 0;
    for (const BadScan& c : cases) {
        SCOPED_TRACE(std::string(c.field) + " #" + std::to_string(index++));
        // One peer robot throughout: a good scan (its session), then the spoiled one.
        peer_->Write(ScanMsg("peer", stamp += kSecond, At(50, 0)));
        msg::ScanWithPose m = ScanMsg("peer", stamp += kSecond, At(60, 0));
        c.spoil(m);
        peer_->Write(m);
        // The peer's read-your-writes request for that scan is told why (a bad robot id already
        // fails the request that names it).
        ExpectBadInput(peer_->Ask(m.robot_id(), msgconv::TimeFromMsg(m.header().stamp()), 0, 10s),
                       c.field);
        ExpectServes(index % 20);
    }
}

TEST_F(ServiceValidation, AScanGoingBackInTimeIsRefusedAndTheNewerOneAnswers) {
    peer_->Write(ScanMsg("peer", 3000 * kSecond, At(51, 0)));
    auto first = peer_->Ask("peer", 3000 * kSecond, 0, 10s);
    ASSERT_TRUE(first.has_value());
    ASSERT_EQ(first->status(), msg::STATUS_OK) << first->message();
    ASSERT_EQ(first->matches().size(), 1u);
    EXPECT_EQ(first->matches()[0].place_id(), 5u);
    // 2 s back and a repeated stamp: refused (the answer stays the newer scan's place); 30 s
    // back: the robot restarted its clock, so its session starts over at the new place.
    peer_->Write(ScanMsg("peer", 2998 * kSecond, At(121, 0)));
    peer_->Write(ScanMsg("peer", 3000 * kSecond, At(131, 0)));
    auto after = peer_->Ask("peer", 3000 * kSecond, 0, 10s);
    ASSERT_TRUE(after.has_value());
    ASSERT_EQ(after->matches().size(), 1u);
    EXPECT_EQ(after->matches()[0].place_id(), 5u) << "a scan from the past was integrated";
    peer_->Write(ScanMsg("peer", 2970 * kSecond, At(141, 0)));
    // Until the restarting scan is integrated, stamp 2970 s counts as covered by the old
    // timeline's 3000 s: ask until the answer moves (it must, within a few tries).
    std::optional<msg::RecognizeReply> restarted;
    for (int i = 0; i < 50; ++i) {
        restarted = peer_->Ask("peer", 2970 * kSecond, 0, 10s);
        if (!restarted || restarted->matches().empty() || restarted->matches()[0].place_id() != 5)
            break;
        std::this_thread::sleep_for(20ms);
    }
    ASSERT_TRUE(restarted.has_value());
    ASSERT_EQ(restarted->status(), msg::STATUS_OK) << restarted->message();
    ASSERT_EQ(restarted->matches().size(), 1u);
    EXPECT_EQ(restarted->matches()[0].place_id(), 14u);
    ExpectServes(3);
}

TEST_F(ServiceValidation, EveryBadCameraFieldIsNamedAndTheNextRequestServed) {
    const double nan = std::nan("");
    const std::vector<BadFrame> cases = {
        {"encoding", [](msg::CameraFrame& f) { f.image().encoding("yuv9"); }},
        {"zero size", [](msg::CameraFrame& f) { f.image().width(0); }},
        {"image.step", [](msg::CameraFrame& f) { f.image().step(3); }},
        {"image.data", [](msg::CameraFrame& f) { f.image().data().resize(10); }},
        {"image is",
         [](msg::CameraFrame& f) {
             f.image().width(100000);
             f.image().height(100000);
         }},
        {"camera info is for", [](msg::CameraFrame& f) { f.camera_info().width(8); }},
        {"camera matrix K", [nan](msg::CameraFrame& f) { f.camera_info().k()[0] = nan; }},
        {"focal", [](msg::CameraFrame& f) { f.camera_info().k()[0] = -5; }},
        {"last row", [](msg::CameraFrame& f) { f.camera_info().k()[6] = 1; }},
        {"distortion",
         [nan](msg::CameraFrame& f) {
             f.camera_info().d() = {nan, 0, 0, 0, 0};
         }},
        {"T_lidar_camera", [](msg::CameraFrame& f) { f.T_lidar_camera().orientation().x(2.0); }},
    };
    TimestampNs stamp = 4000 * kSecond;
    int index = 0;
    for (const BadFrame& c : cases) {
        SCOPED_TRACE(std::string(c.field) + " #" + std::to_string(index++));
        stamp += kSecond;
        peer_->Write(ScanMsg("cam", stamp, At(50, 0)));
        msg::CameraFrame f = GoodFrame("cam", stamp);
        c.spoil(f);
        peer_->Write(f);
        ExpectBadInput(peer_->Ask("cam", stamp, stamp, 10s), c.field);
        ExpectServes(index % 20);
    }
}

TEST_F(ServiceValidation, EveryBadRequestFieldIsNamedAndTheNextRequestServed) {
    ExpectServes(1);
    auto request = [](std::function<void(msg::RecognizeRequest&)> spoil) {
        msg::RecognizeRequest r;
        r.robot_id("real");
        r.k(1);
        r.deadline_ms(1000);
        spoil(r);
        return r;
    };
    ExpectBadInput(peer_->Ask(request([](auto& r) { r.k(0); }), 10s), "k = 0");
    ExpectBadInput(peer_->Ask(request([](auto& r) { r.k(1000); }), 10s), "k = 1000");
    ExpectBadInput(peer_->Ask(request([](auto& r) { r.deadline_ms(3600000); }), 10s),
                   "deadline_ms");
    ExpectBadInput(peer_->Ask(request([](auto& r) { r.robot_id(""); }), 10s), "robot_id");
    ExpectBadInput(peer_->Ask(request([](auto& r) { r.robot_id("a b"); }), 10s), "robot_id");
    ExpectServes(2);
    // Map requests: an operation outside the enum, LOAD without a path or with an overlong one
    // (a NUL cannot arrive: a CDR string ends at its first NUL).
    auto map_request = [&](std::function<void(msg::MapRequest&)> spoil, const std::string& field) {
        msg::MapRequest m;
        m.op(msg::MAP_LOAD);
        m.path((dir_ / "maps" / "a.map").string());
        spoil(m);
        auto reply = peer_->AskMap(m, 10s);
        ASSERT_TRUE(reply.has_value());
        EXPECT_EQ(reply->status(), msg::STATUS_BAD_INPUT) << reply->message();
        EXPECT_NE(reply->message().find(field), std::string::npos) << reply->message();
    };
    map_request([](msg::MapRequest& m) { m.op(static_cast<msg::MapOperation>(17)); }, "op = 17");
    map_request([](msg::MapRequest& m) { m.path(""); }, "path");
    map_request([](msg::MapRequest& m) { m.path(std::string(5000, 'p')); }, "longer than 4096");
    ExpectServes(3);
}

}  // namespace
}  // namespace coral
