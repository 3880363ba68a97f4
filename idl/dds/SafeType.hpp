#pragma once
// A generated PubSubType whose deserialize refuses what Fast CDR cannot read instead of
// throwing. fastddsgen 2.3's deserialize catches only NotEnoughMemoryException, so a sample with
// a boolean byte other than 0 or 1, or an unknown encapsulation, made BadParamException fly out
// of DataReader::take_next_sample (found by tests/fuzz/CameraFrame_fuzz.cpp). Returning false is
// how Fast DDS expects a bad sample to be reported: the reader drops it.
#include <fastcdr/exceptions/Exception.h>
#include <fastdds/rtps/common/SerializedPayload.h>

namespace coral::dds {

template <typename PubSub>
class SafeType : public PubSub {
  public:
    bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override {
        try {
            return PubSub::deserialize(payload, data);
        } catch (const eprosima::fastcdr::exception::Exception&) {
            return false;
        }
    }
};

}  // namespace coral::dds
