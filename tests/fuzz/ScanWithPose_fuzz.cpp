// ScanWithPose as the server receives it: CDR bytes -> message -> the DDS thread's cheap check
// (CheckScanMsg) -> the ingest conversion (ScanFromMsg) into core types.
#include "coralPubSubTypes.h"
#include "server/dds/Convert.hpp"
#include "tests/fuzz/FuzzSupport.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    using namespace coral;
    msg::ScanWithPose m;
    if (!fuzz::DeserializeCdr<msg::ScanWithPosePubSubType>(data, size, m)) return 0;
    const Status checked = server::CheckScanMsg(m);
    const Result<server::ScanInput> scan = server::ScanFromMsg(m);
    // A scan the conversion accepts passed the check that let it into a queue.
    if (scan.ok()) {
        fuzz::Expect(checked.ok(), "ScanFromMsg accepts what CheckScanMsg refuses");
        const auto& cloud = m.cloud();
        fuzz::Expect(scan->cloud.size() <= uint64_t(cloud.width()) * cloud.height(),
                     "more points converted than the cloud declares");
    }
    return 0;
}
