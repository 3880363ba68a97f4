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
        const PointView points = scan->points();
        fuzz::Expect(points.size() <= uint64_t(cloud.width()) * cloud.height(),
                     "more points converted than the cloud declares");
        // Every point readable, whether in the message's buffer or converted (ASan checks).
        float sum = 0.f;
        for (const LidarPoint& p : points) sum += p.x + p.y + p.z + p.intensity;
        volatile float sink = sum;
        (void)sink;
    }
    return 0;
}
