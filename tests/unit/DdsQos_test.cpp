// The QoS every coral endpoint uses (idl/dds/DdsConfig.hpp): reliable, volatile, keep-last of the
// given depth, and a writer heartbeat short enough that a sample the transport dropped is
// repaired well within a request's timeout (Fast DDS's default period is 3 s).
#include <gtest/gtest.h>

#include "idl/dds/DdsConfig.hpp"

namespace coral::dds {
namespace {

using namespace eprosima::fastdds::dds;

TEST(DdsQos, ReliableWritersHeartbeatOftenEnoughToRepairWithinATimeout) {
    const DataWriterQos w = ReliableWriterQos(16);
    EXPECT_EQ(w.reliability().kind, RELIABLE_RELIABILITY_QOS);
    EXPECT_EQ(w.durability().kind, VOLATILE_DURABILITY_QOS);
    EXPECT_EQ(w.history().kind, KEEP_LAST_HISTORY_QOS);
    EXPECT_EQ(w.history().depth, 16);
    const auto& hb = w.reliable_writer_qos().times.heartbeatPeriod;
    EXPECT_LE(hb.seconds * 1e3 + hb.nanosec / 1e6, 200.0);
    EXPECT_GT(hb.seconds * 1e3 + hb.nanosec / 1e6, 0.0);
    const DataReaderQos r = ReliableReaderQos(4);
    EXPECT_EQ(r.reliability().kind, RELIABLE_RELIABILITY_QOS);
    EXPECT_EQ(r.history().depth, 4);
}

}  // namespace
}  // namespace coral::dds
