// CameraFrame as the server receives it: CDR bytes -> message -> CheckCameraMsg -> CameraFromMsg
// (any encoding to BGR8, intrinsics, extrinsics).
#include "coralPubSubTypes.h"
#include "server/dds/Convert.hpp"
#include "tests/fuzz/FuzzSupport.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    using namespace coral;
    msg::CameraFrame m;
    if (!fuzz::DeserializeCdr<msg::CameraFramePubSubType>(data, size, m)) return 0;
    const Status checked = server::CheckCameraMsg(m);
    const Result<server::CameraInput> frame = server::CameraFromMsg(m);
    if (frame.ok()) {
        fuzz::Expect(checked.ok(), "CameraFromMsg accepts what CheckCameraMsg refuses");
        fuzz::Expect(frame->image.type() == CV_8UC3, "a converted frame is not BGR8");
        fuzz::Expect(frame->image.cols == static_cast<int>(m.image().width()) &&
                         frame->image.rows == static_cast<int>(m.image().height()),
                     "a converted frame changed size");
    }
    return 0;
}
