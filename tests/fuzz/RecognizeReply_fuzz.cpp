// RecognizeReply as the client receives it: CDR bytes -> message -> RecognizeResultFromMsg (for a
// request of k matches, k taken from the request id so that mutations reach below, at and above
// the cap), then MergeReplies of two servers' copies (a fleet client, docs/fleet.md).
#include <Eigen/Core>
#include <cmath>

#include "client/Regions.hpp"
#include "client/ReplyConvert.hpp"
#include "coralPubSubTypes.h"
#include "tests/fuzz/FuzzSupport.hpp"

namespace {

using namespace coral;

bool FinitePose(const Eigen::Isometry3d& T) {
    if (!T.matrix().allFinite()) return false;
    const Eigen::Matrix3d R = T.linear();
    return (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < 1e-6;
}

bool ValidTime(float ms) { return std::isfinite(ms) && ms >= 0.f; }

void CheckResult(const RecognizeResult& r, const msg::RecognizeReply& m, int k,
                 const std::string& server) {
    const size_t cap = static_cast<size_t>(std::clamp(k, 0, client::kMaxReplyMatches));
    fuzz::Expect(r.replied && r.request_id == m.request_id(), "replied or request_id lost");
    fuzz::Expect(r.servers.size() == 1 && r.servers[0] == server, "servers is not the sender");
    fuzz::Expect(r.status.message().size() <= client::kMaxReplyMessageBytes,
                 "status message longer than the cap");
    if (static_cast<uint32_t>(m.status()) > static_cast<uint32_t>(msg::STATUS_DENIED))
        fuzz::Expect(r.status.code() == StatusCode::kInternal, "unknown status not INTERNAL");
    fuzz::Expect(r.matches.size() <= cap && r.matches.size() <= m.matches().size(),
                 "more matches than k or than the reply had");
    fuzz::Expect(r.status.ok() || r.matches.empty(), "a refusal kept matches");
    const ServerTiming& t = r.server;
    fuzz::Expect(ValidTime(t.queue_ms) && ValidTime(t.elevation_ms) && ValidTime(t.network_ms) &&
                     ValidTime(t.search_ms) && ValidTime(t.total_ms) && ValidTime(t.verify_ms) &&
                     t.batch_size >= 0,
                 "a timing value is not finite or negative");
    for (const PlaceMatchResult& p : r.matches) {
        fuzz::Expect(p.place_id >= 0 && p.source_frame >= 0, "negative place_id or source_frame");
        fuzz::Expect(std::isfinite(p.distance) && p.distance >= 0.f, "bad distance kept");
        fuzz::Expect(p.confidence >= 0.f && p.confidence <= 1.f, "confidence outside 0..1");
        fuzz::Expect(FinitePose(p.T_world_place) && FinitePose(p.T_place_query) &&
                         FinitePose(p.T_world_query()),
                     "a pose of a match is not finite or not a rotation");
        fuzz::Expect(p.source_run.size() <= client::kMaxRunNameBytes, "source_run over the cap");
        fuzz::Expect(p.server_id == server, "match without its server");
    }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    msg::RecognizeReply m;
    if (!fuzz::DeserializeCdr<msg::RecognizeReplyPubSubType>(data, size, m)) return 0;
    const int k = static_cast<int>(m.request_id() % 128);
    RecognizeResult a = client::RecognizeResultFromMsg(m, k, "server-a");
    CheckResult(a, m, k, "server-a");
    RecognizeResult b = client::RecognizeResultFromMsg(m, k, "server-b");
    CheckResult(b, m, k, "server-b");
    const RecognizeResult merged = MergeReplies({std::move(a), std::move(b)}, k);
    fuzz::Expect(merged.matches.size() <= static_cast<size_t>(std::max(k, 0)),
                 "merged more than k");
    for (size_t i = 1; i < merged.matches.size(); ++i) {
        const PlaceMatchResult& p = merged.matches[i - 1];
        const PlaceMatchResult& q = merged.matches[i];
        fuzz::Expect(
            p.verified >= q.verified && (p.verified != q.verified || p.distance <= q.distance),
            "merged matches are not verified first, then by distance");
    }
    return 0;
}
