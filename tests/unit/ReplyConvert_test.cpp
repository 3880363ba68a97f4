// The client's conversion of what it receives (client/ReplyConvert.hpp): good replies exactly,
// and the documented handling of every bad field (docs/service.md, "Replies the client refuses").
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>

#include "client/ReplyConvert.hpp"
#include "idl/convert/MsgConvert.hpp"
#include "tests/unit/SampleMessages.hpp"

namespace coral {
namespace {

using client::MapResultFromMsg;
using client::RecognizeResultFromMsg;
using client::ServerStatusFromMsg;

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();

bool Has(const std::string& text, const std::string& part) {
    return text.find(part) != std::string::npos;
}

// Any u32 in a status, as a deserialized sample may hold it (a newer server's code).
template <typename Msg>
void SetStatusValue(Msg& m, uint32_t value) {
    m.status(static_cast<msg::StatusCode>(value));
}

Eigen::Isometry3d Pose(double x, double y, double yaw) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translate(Eigen::Vector3d(x, y, 0.5))
        .rotate(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
    return T;
}

msg::PlaceMatch Match(uint32_t place, float distance) {
    msg::PlaceMatch p;
    p.place_id(place);
    p.distance(distance);
    p.confidence(0.75f);
    p.accepted(true);
    p.T_world_place(msgconv::PoseToMsg(Pose(10.0 + place, -2.0, 0.3)));
    p.source_run("run-a");
    p.source_frame(40 + place);
    p.T_place_query(msgconv::PoseToMsg(Pose(0.5, -0.25, -0.1)));
    p.verified(true);
    return p;
}

// A served reply of three matches (k = 5).
msg::RecognizeReply Served() {
    msg::RecognizeReply r;
    r.client_id("client-1");
    r.request_id(17);
    r.robot_id("robot-1");
    r.status(msg::STATUS_OK);
    r.map_version(3);
    r.matches({Match(1, 0.25f), Match(2, 0.5f), Match(3, 0.75f)});
    msg::Timing t;
    t.queue_ms(0.5f);
    t.elevation_ms(3.f);
    t.network_ms(12.f);
    t.search_ms(0.25f);
    t.total_ms(20.f);
    t.batch_size(2);
    t.verify_ms(4.f);
    r.timing(t);
    return r;
}

void ExpectPoseNear(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
    EXPECT_TRUE(a.isApprox(b, 1e-12)) << a.matrix() << "\n" << b.matrix();
}

TEST(ReplyConvert, ServedReplyConvertsExactly) {
    const RecognizeResult r = RecognizeResultFromMsg(Served(), 5, "server-a");
    EXPECT_TRUE(r.replied);
    EXPECT_TRUE(r.status.ok());
    EXPECT_EQ(r.status.message(), "");
    EXPECT_EQ(r.request_id, 17u);
    EXPECT_EQ(r.map_version, 3u);
    EXPECT_EQ(r.servers, std::vector<std::string>{"server-a"});
    EXPECT_EQ(r.server.queue_ms, 0.5f);
    EXPECT_EQ(r.server.elevation_ms, 3.f);
    EXPECT_EQ(r.server.network_ms, 12.f);
    EXPECT_EQ(r.server.search_ms, 0.25f);
    EXPECT_EQ(r.server.total_ms, 20.f);
    EXPECT_EQ(r.server.batch_size, 2);
    EXPECT_EQ(r.server.verify_ms, 4.f);
    EXPECT_EQ(r.latency_ms, 0.0);  // the caller's
    ASSERT_EQ(r.matches.size(), 3u);
    for (int i = 0; i < 3; ++i) {
        const PlaceMatchResult& m = r.matches[i];
        EXPECT_EQ(m.place_id, i + 1);
        EXPECT_EQ(m.distance, 0.25f * (i + 1));
        EXPECT_EQ(m.confidence, 0.75f);
        EXPECT_TRUE(m.accepted);
        EXPECT_TRUE(m.verified);
        EXPECT_EQ(m.source_run, "run-a");
        EXPECT_EQ(m.source_frame, 41 + i);
        EXPECT_EQ(m.server_id, "server-a");
        ExpectPoseNear(m.T_world_place, Pose(11.0 + i, -2.0, 0.3));
        ExpectPoseNear(m.T_place_query, Pose(0.5, -0.25, -0.1));
    }
}

TEST(ReplyConvert, EveryStatusCodeMapsToItsOwn) {
    const std::pair<msg::StatusCode, StatusCode> codes[] = {
        {msg::STATUS_OK, StatusCode::kOk},
        {msg::STATUS_NO_MAP, StatusCode::kNoMap},
        {msg::STATUS_NOT_READY, StatusCode::kNotReady},
        {msg::STATUS_BAD_INPUT, StatusCode::kBadInput},
        {msg::STATUS_OVERLOADED, StatusCode::kOverloaded},
        {msg::STATUS_TIMEOUT, StatusCode::kTimeout},
        {msg::STATUS_INTERNAL, StatusCode::kInternal},
        {msg::STATUS_NOT_FOUND, StatusCode::kNotFound},
        {msg::STATUS_DENIED, StatusCode::kDenied}};
    for (const auto& [wire, code] : codes) {
        const Status s = client::StatusFromReply(static_cast<uint32_t>(wire), "detail");
        EXPECT_EQ(s.code(), code);
        EXPECT_EQ(s.message(), "detail");
    }
}

TEST(ReplyConvert, UnknownStatusIsInternalNamingTheValue) {
    for (uint32_t value : {9u, 16u, 0xFFFFFFFFu}) {
        msg::RecognizeReply m = Served();
        SetStatusValue(m, value);
        m.message("from a newer server");
        const RecognizeResult r = RecognizeResultFromMsg(m, 5, "s");
        EXPECT_EQ(r.status.code(), StatusCode::kInternal);
        EXPECT_TRUE(Has(r.status.message(), "status = " + std::to_string(value)))
            << r.status.message();
        EXPECT_TRUE(Has(r.status.message(), "from a newer server")) << r.status.message();
        EXPECT_TRUE(r.replied);
        EXPECT_TRUE(r.matches.empty());
        EXPECT_EQ(r.map_version, 0u);
    }
}

TEST(ReplyConvert, RefusalKeepsNoMatches) {
    msg::RecognizeReply m = Served();
    m.status(msg::STATUS_NOT_READY);
    m.message("robot robot-1 has no scans yet");
    const RecognizeResult r = RecognizeResultFromMsg(m, 5, "s");
    EXPECT_EQ(r.status.code(), StatusCode::kNotReady);
    EXPECT_EQ(r.status.message(), "robot robot-1 has no scans yet");
    EXPECT_TRUE(r.matches.empty());
    EXPECT_EQ(r.map_version, 3u);  // what a refusal says besides is kept
    EXPECT_EQ(r.server.total_ms, 20.f);
}

TEST(ReplyConvert, MoreMatchesThanAskedForIsInternal) {
    auto code = [](const msg::RecognizeReply& m, int k) {
        return RecognizeResultFromMsg(m, k, "s").status.code();
    };
    const msg::RecognizeReply m = Served();  // three matches
    EXPECT_EQ(code(m, 3), StatusCode::kOk);
    const RecognizeResult r = RecognizeResultFromMsg(m, 2, "s");
    EXPECT_EQ(r.status.code(), StatusCode::kInternal);
    EXPECT_TRUE(Has(r.status.message(), "matches: 3")) << r.status.message();
    EXPECT_TRUE(r.matches.empty());
    EXPECT_EQ(code(m, 0), StatusCode::kInternal);
    EXPECT_EQ(code(m, -4), StatusCode::kInternal);
    // The cap is kMaxReplyMatches whatever k was asked for.
    msg::RecognizeReply many = Served();
    many.matches().clear();
    for (int i = 0; i < client::kMaxReplyMatches; ++i)
        many.matches().push_back(Match(static_cast<uint32_t>(i), 0.01f * i));
    EXPECT_EQ(code(many, 1000), StatusCode::kOk);
    EXPECT_EQ(RecognizeResultFromMsg(many, 1000, "s").matches.size(), 100u);
    many.matches().push_back(Match(100, 5.f));
    EXPECT_EQ(code(many, 1000), StatusCode::kInternal);
    // An empty reply is fine for any k (a refused k = 0 has none).
    msg::RecognizeReply none = Served();
    none.matches().clear();
    EXPECT_EQ(code(none, 0), StatusCode::kOk);
}

struct BadMatchCase {
    const char* name;
    std::function<void(msg::PlaceMatch&)> spoil;
    const char* field;  // in the status message
};

class BadMatch : public ::testing::TestWithParam<BadMatchCase> {};

// A match with the bad field is dropped, the others kept; the status stays OK and says why.
TEST_P(BadMatch, IsDroppedAndNamed) {
    msg::RecognizeReply m = Served();
    GetParam().spoil(m.matches()[1]);
    const RecognizeResult r = RecognizeResultFromMsg(m, 5, "s");
    EXPECT_TRUE(r.status.ok());
    EXPECT_TRUE(Has(r.status.message(), "dropped 1 of 3")) << r.status.message();
    EXPECT_TRUE(Has(r.status.message(), std::string("matches[1].") + GetParam().field))
        << r.status.message();
    ASSERT_EQ(r.matches.size(), 2u);
    EXPECT_EQ(r.matches[0].place_id, 1);
    EXPECT_EQ(r.matches[1].place_id, 3);
    EXPECT_FALSE(client::MatchFromMsg(m.matches()[1]).ok());
}

void SetOrientation(msg::PlaceMatch& p, double x, double y, double z, double w) {
    p.T_world_place().orientation().x(x);
    p.T_world_place().orientation().y(y);
    p.T_world_place().orientation().z(z);
    p.T_world_place().orientation().w(w);
}

INSTANTIATE_TEST_SUITE_P(
    ReplyConvert, BadMatch,
    ::testing::Values(
        BadMatchCase{"PlaceIdBeyondInt", [](auto& p) { p.place_id(0x80000000u); }, "place_id"},
        BadMatchCase{"DistanceNaN", [](auto& p) { p.distance(kNaN); }, "distance"},
        BadMatchCase{"DistanceInf", [](auto& p) { p.distance(kInf); }, "distance"},
        BadMatchCase{"DistanceNegative", [](auto& p) { p.distance(-0.5f); }, "distance"},
        BadMatchCase{"ConfidenceNaN", [](auto& p) { p.confidence(kNaN); }, "confidence"},
        BadMatchCase{"ConfidenceInf", [](auto& p) { p.confidence(-kInf); }, "confidence"},
        BadMatchCase{"PlacePositionNaN",
                     [](auto& p) { p.T_world_place().position().y(std::nan("")); },
                     "T_world_place"},
        BadMatchCase{"PlaceQuaternionNotUnit", [](auto& p) { SetOrientation(p, 0, 0, 0, 2); },
                     "T_world_place"},
        BadMatchCase{"PlaceQuaternionZero", [](auto& p) { SetOrientation(p, 0, 0, 0, 0); },
                     "T_world_place"},
        BadMatchCase{"SourceRunTooLong",
                     [](auto& p) { p.source_run(std::string(client::kMaxRunNameBytes + 1, 'r')); },
                     "source_run"},
        BadMatchCase{"SourceFrameBeyondInt", [](auto& p) { p.source_frame(0xFFFFFFFFu); },
                     "source_frame"}),
    [](const auto& info) { return std::string(info.param.name); });

TEST(ReplyConvert, EveryDroppedMatchIsCountedTheFirstNamed) {
    msg::RecognizeReply m = Served();
    m.message("served");
    m.matches()[0].distance(kNaN);
    m.matches()[2].place_id(0xFFFFFFFFu);
    const RecognizeResult r = RecognizeResultFromMsg(m, 5, "s");
    EXPECT_TRUE(r.status.ok());
    EXPECT_TRUE(Has(r.status.message(), "served; the client dropped 2 of 3")) << r.status.message();
    EXPECT_TRUE(Has(r.status.message(), "matches[0].distance = nan")) << r.status.message();
    ASSERT_EQ(r.matches.size(), 1u);
    EXPECT_EQ(r.matches[0].place_id, 2);
}

TEST(ReplyConvert, ConfidenceOutsideZeroToOneIsClamped) {
    msg::RecognizeReply m = Served();
    m.matches()[0].confidence(1.5f);
    m.matches()[1].confidence(-0.25f);
    const RecognizeResult r = RecognizeResultFromMsg(m, 5, "s");
    EXPECT_EQ(r.status.message(), "");
    ASSERT_EQ(r.matches.size(), 3u);
    EXPECT_EQ(r.matches[0].confidence, 1.f);
    EXPECT_EQ(r.matches[1].confidence, 0.f);
}

TEST(ReplyConvert, BadRelativePoseReadsAsNotRegistered) {
    msg::RecognizeReply m = Served();
    m.matches()[0].T_place_query().orientation().w(0.5);  // norm 0.5
    m.matches()[1].T_place_query().position().x(kInf);
    const RecognizeResult r = RecognizeResultFromMsg(m, 5, "s");
    EXPECT_TRUE(r.status.ok());
    EXPECT_EQ(r.status.message(), "");
    ASSERT_EQ(r.matches.size(), 3u);
    for (int i = 0; i < 2; ++i) {
        EXPECT_TRUE(r.matches[i].T_place_query.isApprox(Eigen::Isometry3d::Identity()));
        EXPECT_FALSE(r.matches[i].verified);
        ExpectPoseNear(r.matches[i].T_world_place, Pose(11.0 + i, -2.0, 0.3));
    }
    EXPECT_TRUE(r.matches[2].verified);
}

TEST(ReplyConvert, BadTimingReadsAsZero) {
    msg::RecognizeReply m = Served();
    m.timing().queue_ms(kNaN);
    m.timing().network_ms(-1.f);
    m.timing().total_ms(kInf);
    m.timing().batch_size(0x80000000u);
    const RecognizeResult r = RecognizeResultFromMsg(m, 5, "s");
    EXPECT_TRUE(r.status.ok());
    EXPECT_EQ(r.server.queue_ms, 0.f);
    EXPECT_EQ(r.server.network_ms, 0.f);
    EXPECT_EQ(r.server.total_ms, 0.f);
    EXPECT_EQ(r.server.batch_size, 0);
    EXPECT_EQ(r.server.elevation_ms, 3.f);  // the good ones stay
    EXPECT_EQ(r.matches.size(), 3u);
}

TEST(ReplyConvert, LongMessageIsCut) {
    msg::RecognizeReply m = Served();
    m.status(msg::STATUS_BAD_INPUT);
    m.message(std::string(100000, 'x'));
    const RecognizeResult r = RecognizeResultFromMsg(m, 5, "s");
    EXPECT_EQ(r.status.code(), StatusCode::kBadInput);
    EXPECT_EQ(r.status.message().size(), client::kMaxReplyMessageBytes);
    EXPECT_EQ(r.status.message().substr(r.status.message().size() - 3), "...");
    m.message(std::string(client::kMaxReplyMessageBytes, 'y'));
    EXPECT_EQ(RecognizeResultFromMsg(m, 5, "s").status.message(), m.message());
}

msg::MapReply Loaded() {
    msg::MapReply m;
    m.client_id("admin");
    m.request_id(3);
    m.status(msg::STATUS_OK);
    m.map_version(4);
    m.num_places(120);
    m.model_fingerprint("0123456789abcdef");
    m.map_path("/maps/a.map");
    return m;
}

TEST(ReplyConvert, MapReplyConvertsExactly) {
    MapResult r = MapResultFromMsg(Loaded());
    EXPECT_TRUE(r.replied);
    EXPECT_TRUE(r.status.ok());
    EXPECT_EQ(r.map_version, 4u);
    EXPECT_EQ(r.num_places, 120u);
    EXPECT_EQ(r.model_fingerprint, "0123456789abcdef");
    EXPECT_EQ(r.map_path, "/maps/a.map");
    msg::MapReply denied = Loaded();
    denied.status(msg::STATUS_DENIED);
    denied.message("outside the allowed folders");
    r = MapResultFromMsg(denied);
    EXPECT_EQ(r.status.code(), StatusCode::kDenied);
    EXPECT_EQ(r.status.message(), "outside the allowed folders");
    EXPECT_EQ(r.map_version, 4u);
}

TEST(ReplyConvert, MalformedMapReplyIsInternalNamingTheField) {
    const std::pair<std::function<void(msg::MapReply&)>, const char*> cases[] = {
        {[](auto& m) { SetStatusValue(m, 77); }, "status = 77"},
        {[](auto& m) { m.model_fingerprint(std::string(client::kMaxReplyNameBytes + 1, 'f')); },
         "model_fingerprint"},
        {[](auto& m) { m.model_fingerprint(std::string("ab\0cd", 5)); }, "model_fingerprint"},
        {[](auto& m) { m.map_path(std::string(client::kMaxMapPathBytes + 1, 'p')); }, "map_path"},
        {[](auto& m) { m.map_path(std::string("/maps/a.map\0.txt", 16)); }, "map_path"}};
    for (const auto& [spoil, field] : cases) {
        msg::MapReply m = Loaded();
        spoil(m);
        const MapResult r = MapResultFromMsg(m);
        EXPECT_TRUE(r.replied);
        EXPECT_EQ(r.status.code(), StatusCode::kInternal);
        EXPECT_TRUE(Has(r.status.message(), field)) << r.status.message();
        EXPECT_EQ(r.map_version, 0u);
        EXPECT_EQ(r.num_places, 0u);
        EXPECT_TRUE(r.model_fingerprint.empty());
        EXPECT_TRUE(r.map_path.empty());
    }
    msg::MapReply longest = Loaded();
    longest.map_path(std::string(client::kMaxMapPathBytes, 'p'));
    EXPECT_TRUE(MapResultFromMsg(longest).status.ok());
}

TEST(ReplyConvert, ServerStatusConvertsExactly) {
    const Result<ServerStatusInfo> s = ServerStatusFromMsg(testing::SampleServerStatusMsg());
    ASSERT_TRUE(s.ok()) << s.status().ToString();
    EXPECT_EQ(s->server_id, "coral-server");
    EXPECT_EQ(s->uptime_s, 12.5);
    EXPECT_EQ(s->map_version, 4u);
    EXPECT_EQ(s->num_places, 120u);
    EXPECT_EQ(s->model_fingerprint, "0123456789abcdef");
    EXPECT_EQ(s->robots, (std::vector<std::string>{"robot-1", "/fleet/robot_2"}));
    EXPECT_EQ(s->queue_depth, 1u);
    EXPECT_EQ(s->queue_capacity, 64u);
    EXPECT_EQ(s->p50_ms, 20.f);
    EXPECT_EQ(s->p90_ms, 30.f);
    EXPECT_EQ(s->p99_ms, 45.f);
    EXPECT_EQ(s->max_ms, 50.f);
    EXPECT_EQ(s->latency_count, 300u);
    EXPECT_EQ(s->requests_total, 310u);
    EXPECT_EQ(s->rejected_total, 10u);
    EXPECT_EQ(s->max_deadline_ms, 60000u);
}

TEST(ReplyConvert, UnusableServerStatusIsRefusedNamingTheField) {
    const std::pair<std::function<void(msg::ServerStatus&)>, const char*> cases[] = {
        {[](auto& s) { s.server_id(std::string(client::kMaxReplyNameBytes + 1, 's')); },
         "server_id"},
        {[](auto& s) { s.server_id(std::string("a\0b", 3)); }, "server_id"},
        {[](auto& s) { s.model_fingerprint(std::string(1000, 'f')); }, "model_fingerprint"},
        {[](auto& s) { s.robots(std::vector<std::string>(client::kMaxStatusRobots + 1, "r")); },
         "robots"},
        {[](auto& s) { s.robots().push_back(""); }, "robots[2]"},
        {[](auto& s) { s.robots()[0] = std::string(client::kMaxReplyNameBytes + 1, 'r'); },
         "robots[0]"}};
    for (const auto& [spoil, field] : cases) {
        msg::ServerStatus m = testing::SampleServerStatusMsg();
        spoil(m);
        const Result<ServerStatusInfo> s = ServerStatusFromMsg(m);
        ASSERT_FALSE(s.ok()) << field;
        EXPECT_EQ(s.status().code(), StatusCode::kInternal);
        EXPECT_TRUE(Has(s.status().message(), field)) << s.status().message();
    }
}

TEST(ReplyConvert, BadServerStatusTimesReadAsZero) {
    msg::ServerStatus m = testing::SampleServerStatusMsg();
    m.uptime_s(std::nan(""));
    m.latency().p50_ms(-3.f);
    m.latency().p99_ms(kInf);
    m.latency().max_ms(kNaN);
    const Result<ServerStatusInfo> s = ServerStatusFromMsg(m);
    ASSERT_TRUE(s.ok());
    EXPECT_EQ(s->uptime_s, 0.0);
    EXPECT_EQ(s->p50_ms, 0.f);
    EXPECT_EQ(s->p90_ms, 30.f);
    EXPECT_EQ(s->p99_ms, 0.f);
    EXPECT_EQ(s->max_ms, 0.f);
}

}  // namespace
}  // namespace coral
