#include "client/ReplyConvert.hpp"

#include <algorithm>
#include <climits>
#include <cmath>

#include "idl/convert/MsgConvert.hpp"
#include "idl/convert/StatusConvert.hpp"

namespace coral::client {
namespace {

// Text for a number in a message ("nan", "-inf", "1.5").
std::string Number(double v) {
    if (std::isnan(v)) return "nan";
    if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
    std::string s = std::to_string(v);
    s.erase(s.find_last_not_of('0') + 1);
    if (!s.empty() && s.back() == '.') s.pop_back();
    return s;
}

std::string Cut(std::string text) {
    if (text.size() <= kMaxReplyMessageBytes) return text;
    text.resize(kMaxReplyMessageBytes - 3);
    return text + "...";
}

// An id-like string of a reply: its problem, or empty when it may be used.
std::string NameProblem(const std::string& name, size_t max_bytes, const char* field) {
    if (name.size() > max_bytes) {
        return std::string(field) + " is " + std::to_string(name.size()) + " bytes, more than " +
               std::to_string(max_bytes);
    }
    if (name.find('\0') != std::string::npos) return std::string(field) + " holds a NUL byte";
    return {};
}

// A time the server reports [ms or s]: not finite or negative reads as 0 (unknown).
float Duration(float v) { return std::isfinite(v) && v >= 0.f ? v : 0.f; }
double Duration(double v) { return std::isfinite(v) && v >= 0.0 ? v : 0.0; }

Status MalformedReply(const std::string& what) {
    return Status::Internal(Cut("malformed reply from the server: " + what));
}

}  // namespace

Status StatusFromReply(uint32_t code, const std::string& message) {
    if (code > static_cast<uint32_t>(coral::msg::STATUS_DENIED)) {
        std::string text = "status = " + std::to_string(code) + " is not a status code";
        if (!message.empty()) text += " (message: " + message + ")";
        return MalformedReply(text);
    }
    return Status(msgconv::StatusCodeFromMsg(static_cast<coral::msg::StatusCode>(code)),
                  Cut(message));
}

Result<PlaceMatchResult> MatchFromMsg(const coral::msg::PlaceMatch& m) {
    if (m.place_id() > static_cast<uint32_t>(INT_MAX))
        return Status::BadInput("place_id = " + std::to_string(m.place_id()) + " is beyond int");
    if (!std::isfinite(m.distance()) || m.distance() < 0.f) {
        return Status::BadInput("distance = " + Number(m.distance()) +
                                " is not a finite distance >= 0");
    }
    if (!std::isfinite(m.confidence()))
        return Status::BadInput("confidence = " + Number(m.confidence()) + " is not finite");
    auto T_world_place = msgconv::PoseFromMsg(m.T_world_place());
    if (!T_world_place.ok())
        return Status::BadInput("T_world_place: " + T_world_place.status().message());
    if (m.source_run().size() > kMaxRunNameBytes) {
        return Status::BadInput("source_run is " + std::to_string(m.source_run().size()) +
                                " bytes, more than " + std::to_string(kMaxRunNameBytes));
    }
    if (m.source_frame() > static_cast<uint32_t>(INT_MAX)) {
        return Status::BadInput("source_frame = " + std::to_string(m.source_frame()) +
                                " is beyond int");
    }
    PlaceMatchResult r;
    r.place_id = static_cast<int>(m.place_id());
    r.distance = m.distance();
    r.confidence = std::clamp(m.confidence(), 0.f, 1.f);
    r.accepted = m.accepted();
    r.T_world_place = *T_world_place;
    r.source_run = m.source_run();
    r.source_frame = static_cast<int>(m.source_frame());
    // A relative pose that is not one is what an unregistered match carries: identity.
    auto relative = msgconv::PoseFromMsg(m.T_place_query());
    if (relative.ok()) {
        r.T_place_query = *relative;
        r.verified = m.verified();
    }
    return r;
}

RecognizeResult RecognizeResultFromMsg(const coral::msg::RecognizeReply& m, int k,
                                       const std::string& server_id) {
    RecognizeResult r;
    r.replied = true;
    r.request_id = m.request_id();
    r.servers = {server_id};
    const auto code = static_cast<uint32_t>(m.status());
    if (code > static_cast<uint32_t>(coral::msg::STATUS_DENIED)) {
        r.status = StatusFromReply(code, m.message());
        return r;
    }
    const size_t cap = static_cast<size_t>(std::clamp(k, 0, kMaxReplyMatches));
    const size_t n = m.matches().size();
    if (n > cap) {
        r.status = MalformedReply("matches: " + std::to_string(n) + " for a request of k = " +
                                  std::to_string(k) + " (at most " + std::to_string(cap) + ")");
        return r;
    }
    r.status = StatusFromReply(code, m.message());
    r.map_version = m.map_version();
    const auto& t = m.timing();
    r.server.queue_ms = Duration(t.queue_ms());
    r.server.elevation_ms = Duration(t.elevation_ms());
    r.server.network_ms = Duration(t.network_ms());
    r.server.search_ms = Duration(t.search_ms());
    r.server.total_ms = Duration(t.total_ms());
    r.server.batch_size =
        t.batch_size() > static_cast<uint32_t>(INT_MAX) ? 0 : static_cast<int>(t.batch_size());
    r.server.verify_ms = Duration(t.verify_ms());
    if (!r.status.ok()) return r;  // a refusal has no matches (MergeReplies ignores them too)
    size_t dropped = 0;
    std::string first;
    for (size_t i = 0; i < n; ++i) {
        Result<PlaceMatchResult> match = MatchFromMsg(m.matches()[i]);
        if (!match.ok()) {
            if (dropped++ == 0)
                first = "matches[" + std::to_string(i) + "]." + match.status().message();
            continue;
        }
        match->server_id = server_id;
        r.matches.push_back(std::move(*match));
    }
    if (dropped > 0) {
        std::string note = "the client dropped " + std::to_string(dropped) + " of " +
                           std::to_string(n) + " matches as malformed, the first: " + first;
        const std::string& message = r.status.message();
        r.status = Status(StatusCode::kOk, Cut(message.empty() ? note : message + "; " + note));
    }
    return r;
}

MapResult MapResultFromMsg(const coral::msg::MapReply& m) {
    MapResult r;
    r.replied = true;
    const auto code = static_cast<uint32_t>(m.status());
    r.status = StatusFromReply(code, m.message());
    if (code > static_cast<uint32_t>(coral::msg::STATUS_DENIED)) return r;
    std::string problem =
        NameProblem(m.model_fingerprint(), kMaxReplyNameBytes, "model_fingerprint");
    if (problem.empty()) problem = NameProblem(m.map_path(), kMaxMapPathBytes, "map_path");
    if (!problem.empty()) {
        r.status = MalformedReply(problem);
        return r;
    }
    r.map_version = m.map_version();
    r.num_places = m.num_places();
    r.model_fingerprint = m.model_fingerprint();
    r.map_path = m.map_path();
    return r;
}

Result<ServerStatusInfo> ServerStatusFromMsg(const coral::msg::ServerStatus& m) {
    auto malformed = [](const std::string& what) {
        return Status::Internal(Cut("malformed ServerStatus: " + what));
    };
    std::string problem = NameProblem(m.server_id(), kMaxReplyNameBytes, "server_id");
    if (problem.empty())
        problem = NameProblem(m.model_fingerprint(), kMaxReplyNameBytes, "model_fingerprint");
    if (!problem.empty()) return malformed(problem);
    if (m.robots().size() > kMaxStatusRobots) {
        return malformed("robots: " + std::to_string(m.robots().size()) + ", more than " +
                         std::to_string(kMaxStatusRobots));
    }
    for (size_t i = 0; i < m.robots().size(); ++i) {
        const std::string field = "robots[" + std::to_string(i) + "]";
        if (m.robots()[i].empty()) return malformed(field + " is empty");
        problem = NameProblem(m.robots()[i], kMaxReplyNameBytes, field.c_str());
        if (!problem.empty()) return malformed(problem);
    }
    ServerStatusInfo s;
    s.server_id = m.server_id();
    s.uptime_s = Duration(m.uptime_s());
    s.map_version = m.map_version();
    s.num_places = m.num_places();
    s.model_fingerprint = m.model_fingerprint();
    s.robots = m.robots();
    s.queue_depth = m.queue_depth();
    s.queue_capacity = m.queue_capacity();
    s.p50_ms = Duration(m.latency().p50_ms());
    s.p90_ms = Duration(m.latency().p90_ms());
    s.p99_ms = Duration(m.latency().p99_ms());
    s.max_ms = Duration(m.latency().max_ms());
    s.latency_count = m.latency().count();
    s.requests_total = m.requests_total();
    s.rejected_total = m.rejected_total();
    s.max_deadline_ms = m.max_deadline_ms();
    return s;
}

}  // namespace coral::client
