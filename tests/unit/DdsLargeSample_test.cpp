// Megabyte samples over DDS: a 2 MB PointCloud2 and a 640x480 RGB image (0.9 MB), 20 of each,
// arrive intact between a writer and a reader in one process, with the server's QoS, over
// shared memory only, UDP only and both. dds::Participant switches intra-process delivery off,
// so the samples really cross the transport under test.
#include <gtest/gtest.h>

#include <unistd.h>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <mutex>
#include <vector>

#include "idl/convert/MsgConvert.hpp"
#include "idl/dds/Participant.hpp"
#include "ros2PubSubTypes.h"
#include "tests/support/WaitUntil.hpp"

namespace coral {
namespace {

using Clock = std::chrono::steady_clock;
using testing::WaitUntil;
constexpr int kSamples = 20;

// Deterministic payload per sample so corruption or reordering is detected.
void FillPattern(std::vector<uint8_t>& data, int sample) {
    uint32_t x = 2166136261u ^ static_cast<uint32_t>(sample);
    for (auto& b : data) {
        x = x * 1664525u + 1013904223u;
        b = static_cast<uint8_t>(x >> 24);
    }
}

template <typename Msg>
struct Inbox {
    std::mutex mutex;
    std::condition_variable cv;
    std::vector<Msg> received;
    void Push(Msg&& m) {
        std::lock_guard<std::mutex> lock(mutex);
        received.push_back(std::move(m));
        cv.notify_all();
    }
    bool WaitFor(size_t n, std::chrono::seconds timeout) {
        std::unique_lock<std::mutex> lock(mutex);
        return cv.wait_for(lock, timeout, [&] { return received.size() >= n; });
    }
};

struct TransportCase {
    const char* name;
    dds::TransportKind kind;
};
void PrintTo(const TransportCase& c, std::ostream* os) { *os << c.name; }

class DdsLargeSample : public ::testing::TestWithParam<TransportCase> {
  protected:
    int Domain() const {
        // Distinct per process and case so parallel test runs never cross-talk.
        return 100 + static_cast<int>(GetParam().kind) * 10 + (getpid() % 10);
    }

    // Sends kSamples samples made by make(i) and checks each arrives intact and in order.
    template <typename PubSub, typename Make, typename Check>
    void Exchange(const std::string& topic, Make make, Check check) {
        dds::TransportConfig transport;
        transport.kind = GetParam().kind;
        dds::Participant sender(Domain(), "sender", transport);
        dds::Participant receiver(Domain(), "receiver", transport);
        ASSERT_TRUE(dds::IntraprocessDeliveryIsOff());
        Inbox<typename PubSub::type> inbox;
        auto reader = receiver.CreateReader<PubSub>(
            topic, dds::ReliableReaderQos(5),
            [&](typename PubSub::type&& m, const dds::SampleInfo&) { inbox.Push(std::move(m)); });
        auto writer = sender.CreateWriter<PubSub>(topic, dds::ReliableWriterQos(5));
        ASSERT_TRUE(WaitUntil(
            [&] { return writer->MatchedReaders() == 1 && reader->MatchedWriters() == 1; },
            std::chrono::seconds(10)))
            << "writer and reader did not match";
        std::vector<double> latencies_ms;
        for (int i = 0; i < kSamples; ++i) {
            const auto msg = make(i);
            const auto start = Clock::now();
            ASSERT_TRUE(writer->Write(msg));
            ASSERT_TRUE(inbox.WaitFor(i + 1, std::chrono::seconds(10)))
                << "sample " << i << " not received";
            latencies_ms.push_back(
                std::chrono::duration<double, std::milli>(Clock::now() - start).count());
        }
        for (int i = 0; i < kSamples; ++i) check(i, inbox.received[i]);
        std::sort(latencies_ms.begin(), latencies_ms.end());
        std::printf("[%s] %s: %d samples, one-way p50 %.2f ms, max %.2f ms\n", GetParam().name,
                    topic.c_str(), kSamples, latencies_ms[kSamples / 2], latencies_ms.back());
    }
};

TEST_P(DdsLargeSample, PointCloud2Of2MBArrivesIntact) {
    constexpr uint32_t kPoints = 131072;  // x 16 bytes = 2 MiB
    auto make = [&](int i) {
        LidarCloud cloud(kPoints);
        sensor_msgs::msg::PointCloud2 msg;
        msgconv::CloudToMsg(cloud, msg);
        FillPattern(msg.data(), i);
        msg.header().frame_id("lidar");
        msg.header().stamp(msgconv::TimeToMsg(1000 + i));
        return msg;
    };
    Exchange<sensor_msgs::msg::PointCloud2PubSubType>(
        "test_cloud", make, [&](int i, const auto& got) {
            const auto want = make(i);
            EXPECT_EQ(got.data().size(), 16u * kPoints);
            EXPECT_TRUE(got.data() == want.data()) << "payload of sample " << i << " differs";
            EXPECT_EQ(msgconv::TimeFromMsg(got.header().stamp()), 1000 + i);
            EXPECT_EQ(got.fields().size(), 4u);
        });
}

TEST_P(DdsLargeSample, RgbImage640x480ArrivesIntact) {
    auto make = [](int i) {
        sensor_msgs::msg::Image msg;
        cv::Mat image(480, 640, CV_8UC3);
        msgconv::ImageToMsg(image, "rgb8", msg);
        FillPattern(msg.data(), 100 + i);
        msg.header().stamp(msgconv::TimeToMsg(2000 + i));
        return msg;
    };
    Exchange<sensor_msgs::msg::ImagePubSubType>("test_image", make, [&](int i, const auto& got) {
        const auto want = make(i);
        EXPECT_EQ(got.data().size(), 640u * 480u * 3u);
        EXPECT_TRUE(got.data() == want.data()) << "payload of sample " << i << " differs";
        EXPECT_EQ(got.encoding(), "rgb8");
        EXPECT_EQ(msgconv::TimeFromMsg(got.header().stamp()), 2000 + i);
    });
}

INSTANTIATE_TEST_SUITE_P(Transports, DdsLargeSample,
                         ::testing::Values(TransportCase{"shm", dds::TransportKind::kShmOnly},
                                           TransportCase{"udp", dds::TransportKind::kUdpOnly},
                                           TransportCase{"shm+udp",
                                                         dds::TransportKind::kShmAndUdp}),
                         [](const auto& info) {
                             std::string n = info.param.name;
                             for (auto& c : n)
                                 if (c == '+') c = '_';
                             return n;
                         });

}  // namespace
}  // namespace coral
