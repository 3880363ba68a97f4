// RecognizeRequest as the server receives it: CDR bytes -> message -> ValidateRecognizeRequest
// -> JobFromMsg (the job a recognition worker runs).
#include "coralPubSubTypes.h"
#include "server/RequestValidator.hpp"
#include "server/dds/Convert.hpp"
#include "tests/fuzz/FuzzSupport.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    using namespace coral;
    constexpr int kMaxDeadlineMs = 10000, kDefaultDeadlineMs = 2000;
    msg::RecognizeRequest m;
    if (!fuzz::DeserializeCdr<msg::RecognizeRequestPubSubType>(data, size, m)) return 0;
    const server::RecognizeJob job = server::JobFromMsg(m, kDefaultDeadlineMs);
    if (!server::ValidateRecognizeRequest(m, kMaxDeadlineMs).ok()) return 0;
    fuzz::Expect(job.k >= 1 && job.k <= server::kMaxMatches, "a valid request has k out of range");
    fuzz::Expect(job.deadline > job.received &&
                     job.deadline <= job.received + std::chrono::milliseconds(kMaxDeadlineMs),
                 "a valid request has a deadline beyond the server's maximum");
    return 0;
}
