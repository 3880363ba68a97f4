// The cost of DDS Security on a robot's frame (docs/security.md): a 120k-point scan (1.92 MB)
// and a 640x480 RGB camera frame (0.92 MB) together 2.84 MB, from a robot participant to a
// server participant on the coral topics with the project's QoS, once plain and once with the
// keystore's robot and server identities (camera and scan data encrypted). One-way latency of a
// frame = both samples received, from just before the first write. Intra-process delivery is off,
// so the samples cross the transport as between processes. Prints figures (no assertions).
//   scripts/make-keystore --dir /tmp/coral-ks robot-1
//   bench_security --keystore /tmp/coral-ks [--frames 200] [--rate 10] [--transport shm+udp]
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "common/net/SgemmRate.hpp"
#include "coralPubSubTypes.h"
#include "idl/convert/MsgConvert.hpp"
#include "idl/dds/Participant.hpp"
#include "idl/dds/Topics.hpp"

namespace coral {
namespace {

using Clock = std::chrono::steady_clock;

struct Figures {
    double p50_ms = 0, p99_ms = 0;
    int received = 0, sent = 0;
};

double Quantile(std::vector<double> v, double q) {
    if (v.empty()) return 0.0;
    std::sort(v.begin(), v.end());
    return v[std::min(v.size() - 1, static_cast<size_t>(q * v.size()))];
}

Figures Run(const dds::TransportConfig& transport, const dds::SecurityConfig* robot_id,
            const dds::SecurityConfig* server_id, int frames, double rate_hz, int domain,
            const std::string& prefix) {
    dds::Participant robot(domain, "bench-robot", transport,
                           robot_id ? *robot_id : dds::SecurityConfig{});
    dds::Participant server(domain, "bench-server", transport,
                            server_id ? *server_id : dds::SecurityConfig{});
    const auto topics = dds::Topics::WithPrefix(prefix);
    std::mutex mutex;
    std::condition_variable cv;
    std::map<int64_t, int> parts;  // frame -> samples received
    std::map<int64_t, Clock::time_point> done;
    auto arrive = [&](int64_t frame) {
        const auto now = Clock::now();
        std::lock_guard<std::mutex> lock(mutex);
        if (++parts[frame] == 2) done[frame] = now;
        cv.notify_all();
    };
    auto scan_reader = server.CreateReader<msg::ScanWithPosePubSubType>(
        topics.scan, dds::ReliableReaderQos(16),
        [&](msg::ScanWithPose&& m, const dds::SampleInfo&) {
            arrive(msgconv::TimeFromMsg(m.header().stamp()));
        });
    auto camera_reader = server.CreateReader<msg::CameraFramePubSubType>(
        topics.camera, dds::ReliableReaderQos(16),
        [&](msg::CameraFrame&& m, const dds::SampleInfo&) {
            arrive(msgconv::TimeFromMsg(m.header().stamp()));
        });
    auto scan_writer =
        robot.CreateWriter<msg::ScanWithPosePubSubType>(topics.scan, dds::ReliableWriterQos(8));
    auto camera_writer =
        robot.CreateWriter<msg::CameraFramePubSubType>(topics.camera, dds::ReliableWriterQos(8));
    const auto match_until = Clock::now() + std::chrono::seconds(20);
    while (scan_writer->MatchedReaders() < 1 || camera_writer->MatchedReaders() < 1 ||
           scan_reader->MatchedWriters() < 1 || camera_reader->MatchedWriters() < 1) {
        if (Clock::now() > match_until) {
            std::fprintf(stderr, "bench_security: writers and readers did not match\n");
            return {};
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }

    msg::ScanWithPose scan;
    scan.robot_id("bench-robot");
    LidarCloud cloud(120000);
    msgconv::CloudToMsg(cloud, scan.cloud());
    for (size_t i = 0; i < scan.cloud().data().size(); ++i)
        scan.cloud().data()[i] = static_cast<uint8_t>(i * 31);
    msg::CameraFrame camera;
    camera.robot_id("bench-robot");
    msgconv::ImageToMsg(cv::Mat(480, 640, CV_8UC3, cv::Scalar(10, 20, 30)), "bgr8", camera.image());
    std::printf("frame: scan %zu B + image %zu B = %.2f MB\n", scan.cloud().data().size(),
                camera.image().data().size(),
                (scan.cloud().data().size() + camera.image().data().size()) / 1e6);

    Figures f;
    std::vector<double> latencies_ms;
    const auto period =
        std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / rate_hz));
    auto next = Clock::now();
    for (int64_t i = 1; i <= frames; ++i) {
        std::this_thread::sleep_until(next);
        next += period;
        scan.header().stamp(msgconv::TimeToMsg(i));
        camera.header().stamp(msgconv::TimeToMsg(i));
        const auto start = Clock::now();
        camera_writer->Write(camera);
        scan_writer->Write(scan);
        ++f.sent;
        std::unique_lock<std::mutex> lock(mutex);
        if (cv.wait_for(lock, std::chrono::seconds(2), [&] { return done.count(i) > 0; })) {
            latencies_ms.push_back(
                std::chrono::duration<double, std::milli>(done[i] - start).count());
            ++f.received;
        }
    }
    f.p50_ms = Quantile(latencies_ms, 0.5);
    f.p99_ms = Quantile(latencies_ms, 0.99);
    return f;
}

int Main(int argc, char** argv) {
    std::string keystore, transport_name = "shm+udp";
    int frames = 200;
    double rate_hz = 10.0;
    for (int i = 1; i + 1 < argc; i += 2) {
        if (!std::strcmp(argv[i], "--keystore")) keystore = argv[i + 1];
        if (!std::strcmp(argv[i], "--frames")) frames = std::max(1, std::atoi(argv[i + 1]));
        if (!std::strcmp(argv[i], "--rate")) rate_hz = std::max(0.1, std::atof(argv[i + 1]));
        if (!std::strcmp(argv[i], "--transport")) transport_name = argv[i + 1];
    }
    dds::TransportConfig transport;
    if (keystore.empty() || !dds::ParseTransportKind(transport_name, transport.kind)) {
        std::fprintf(stderr,
                     "usage: bench_security --keystore DIR (scripts/make-keystore --dir DIR "
                     "robot-1) [--frames N] [--rate HZ] [--transport shm+udp|shm|udp]\n");
        return 2;
    }
    std::printf("%s\n", net::SgemmLine(net::MeasureSgemm(1)).c_str());
    transport.udp_interfaces = {"127.0.0.1"};
    auto identity = [&](const char* name) {
        dds::SecurityConfig s;
        s.enabled = true;
        s.enclave = keystore + "/enclaves/" + name;
        return s;
    };
    const auto robot = identity("robot-1"), server = identity("coral-server");
    const int domain = 90 + static_cast<int>(getpid() % 50);
    const std::string prefix = "bench_" + std::to_string(getpid());
    const Figures plain = Run(transport, nullptr, nullptr, frames, rate_hz, domain, prefix);
    const Figures secure =
        Run(transport, &robot, &server, frames, rate_hz, domain, prefix + "_sec");
    std::printf("transport %s, %d frames at %.0f Hz, RELIABLE, one-way scan+image frame:\n",
                transport_name.c_str(), frames, rate_hz);
    std::printf("  plain:    p50 %.2f ms  p99 %.2f ms  (%d/%d received)\n", plain.p50_ms,
                plain.p99_ms, plain.received, plain.sent);
    std::printf("  security: p50 %.2f ms  p99 %.2f ms  (%d/%d received; data ENCRYPT)\n",
                secure.p50_ms, secure.p99_ms, secure.received, secure.sent);
    if (plain.p50_ms > 0)
        std::printf("  cost: +%.2f ms p50 (x%.2f)\n", secure.p50_ms - plain.p50_ms,
                    secure.p50_ms / plain.p50_ms);
    return plain.received == plain.sent && secure.received == secure.sent ? 0 : 1;
}

}  // namespace
}  // namespace coral

int main(int argc, char** argv) { return coral::Main(argc, argv); }
