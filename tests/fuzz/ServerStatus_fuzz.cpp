// ServerStatus as the client receives it: CDR bytes -> message -> ServerStatusFromMsg (a status
// it refuses is ignored, so only one it keeps has to hold up).
#include <cmath>

#include "client/ReplyConvert.hpp"
#include "coralPubSubTypes.h"
#include "tests/fuzz/FuzzSupport.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    using namespace coral;
    msg::ServerStatus m;
    if (!fuzz::DeserializeCdr<msg::ServerStatusPubSubType>(data, size, m)) return 0;
    const Result<ServerStatusInfo> s = client::ServerStatusFromMsg(m);
    if (!s.ok()) {
        fuzz::Expect(s.status().code() == StatusCode::kInternal &&
                         s.status().message().size() <= client::kMaxReplyMessageBytes,
                     "a refusal that is not INTERNAL or has an over-long message");
        return 0;
    }
    auto name = [](const std::string& n) {
        return n.size() <= client::kMaxReplyNameBytes && n.find('\0') == std::string::npos;
    };
    fuzz::Expect(name(s->server_id) && name(s->model_fingerprint),
                 "server_id or model_fingerprint over the cap or with a NUL byte");
    fuzz::Expect(s->robots.size() <= client::kMaxStatusRobots, "more robots than the cap");
    for (const std::string& robot : s->robots)
        fuzz::Expect(!robot.empty() && name(robot), "an empty or over-long robot id");
    auto time = [](double v) { return std::isfinite(v) && v >= 0.0; };
    fuzz::Expect(time(s->uptime_s) && time(s->p50_ms) && time(s->p90_ms) && time(s->p99_ms) &&
                     time(s->max_ms),
                 "uptime or a latency is not finite or negative");
    fuzz::Expect(s->server_id == m.server_id() && s->max_deadline_ms == m.max_deadline_ms() &&
                     s->queue_capacity == m.queue_capacity(),
                 "a kept status's fields changed");
    return 0;
}
