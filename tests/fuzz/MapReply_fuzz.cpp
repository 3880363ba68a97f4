// MapReply as the client receives it: CDR bytes -> message -> MapResultFromMsg.
#include "client/ReplyConvert.hpp"
#include "coralPubSubTypes.h"
#include "tests/fuzz/FuzzSupport.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    using namespace coral;
    msg::MapReply m;
    if (!fuzz::DeserializeCdr<msg::MapReplyPubSubType>(data, size, m)) return 0;
    const MapResult r = client::MapResultFromMsg(m);
    fuzz::Expect(r.replied, "a reply that did not count as one");
    fuzz::Expect(r.status.message().size() <= client::kMaxReplyMessageBytes,
                 "status message longer than the cap");
    auto name = [](const std::string& n, size_t max) {
        return n.size() <= max && n.find('\0') == std::string::npos;
    };
    const bool usable =
        static_cast<uint32_t>(m.status()) <= static_cast<uint32_t>(msg::STATUS_DENIED) &&
        name(m.model_fingerprint(), client::kMaxReplyNameBytes) &&
        name(m.map_path(), client::kMaxMapPathBytes);
    if (!usable) {
        fuzz::Expect(r.status.code() == StatusCode::kInternal && r.map_version == 0 &&
                         r.num_places == 0 && r.model_fingerprint.empty() && r.map_path.empty(),
                     "a malformed reply that is not INTERNAL or kept fields");
        return 0;
    }
    fuzz::Expect(r.map_version == m.map_version() && r.num_places == m.num_places() &&
                     r.model_fingerprint == m.model_fingerprint() && r.map_path == m.map_path(),
                 "a usable reply's fields changed");
    return 0;
}
