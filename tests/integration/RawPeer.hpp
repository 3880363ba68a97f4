#pragma once
// A DDS participant built on the IDL types alone, as a robot on another stack would be: it writes
// raw sensor messages and raw requests (its own client id, "raw-peer") that the client library
// would never send, and waits for the replies. Shared by the in-process service tests.
#include <chrono>
#include <condition_variable>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "coralPubSubTypes.h"
#include "idl/convert/MsgConvert.hpp"
#include "idl/dds/Participant.hpp"
#include "idl/dds/Topics.hpp"

namespace coral::testing {

namespace msg = coral::msg;
using namespace std::chrono_literals;

inline dds::TransportConfig Loopback() {
    dds::TransportConfig t;
    t.udp_interfaces = {"127.0.0.1"};
    return t;
}

inline msg::ScanWithPose ScanMsg(const std::string& robot, TimestampNs stamp,
                                 const Eigen::Isometry3d& T,
                                 const LidarCloud& cloud = {LidarPoint{1.f, 0.f, 0.f, 0.f}}) {
    msg::ScanWithPose m;
    m.robot_id(robot);
    m.header().stamp(msgconv::TimeToMsg(stamp));
    msgconv::CloudToMsg(cloud, m.cloud());
    m.T_world_lidar(msgconv::PoseToMsg(T));
    return m;
}

// A participant that writes raw messages and asks with raw requests (its own client id).
class RawPeer {
  public:
    RawPeer(int domain, const std::string& prefix)
        : participant_(domain, "raw-peer", Loopback()), topics_(dds::Topics::WithPrefix(prefix)) {
        scan_ = participant_.CreateWriter<msg::ScanWithPosePubSubType>(topics_.scan,
                                                                       dds::ReliableWriterQos(64));
        camera_ = participant_.CreateWriter<msg::CameraFramePubSubType>(topics_.camera,
                                                                        dds::ReliableWriterQos(64));
        request_ = participant_.CreateWriter<msg::RecognizeRequestPubSubType>(
            topics_.recognize_request, dds::ReliableWriterQos(64));
        reply_ = participant_.CreateReader<msg::RecognizeReplyPubSubType>(
            topics_.recognize_reply, dds::ReliableReaderQos(256),
            [this](msg::RecognizeReply&& m, const dds::SampleInfo&) {
                if (m.client_id() != "raw-peer") return;
                std::lock_guard<std::mutex> lock(mutex_);
                replies_[m.request_id()] = m;
                cv_.notify_all();
            });
    }
    // The endpoints matched, and a request answered: the server's reply writer may match this
    // reader later than this reader matches it (discovery runs both ways on its own), and a
    // reply written before then is lost. The probe names no robot, so the server answers it
    // BAD_INPUT at once and stores nothing.
    bool WaitMatched(std::chrono::milliseconds timeout) {
        const auto until = std::chrono::steady_clock::now() + timeout;
        while (std::chrono::steady_clock::now() < until) {
            if (scan_->MatchedReaders() > 0 && camera_->MatchedReaders() > 0 &&
                request_->MatchedReaders() > 0 && reply_->MatchedWriters() > 0)
                break;
            std::this_thread::sleep_for(10ms);
        }
        msg::RecognizeRequest probe;
        probe.k(1);
        return Probe(*request_, probe, replies_, until);
    }
    // A map request as given (client id and request id set here) and its reply.
    std::optional<msg::MapReply> AskMap(msg::MapRequest r, std::chrono::seconds timeout) {
        if (!map_request_) {
            map_request_ = participant_.CreateWriter<msg::MapRequestPubSubType>(
                topics_.map_request, dds::ReliableWriterQos(64));
            map_reply_ = participant_.CreateReader<msg::MapReplyPubSubType>(
                topics_.map_reply, dds::ReliableReaderQos(64),
                [this](msg::MapReply&& m, const dds::SampleInfo&) {
                    if (m.client_id() != "raw-peer") return;
                    std::lock_guard<std::mutex> lock(mutex_);
                    map_replies_[m.request_id()] = m;
                    cv_.notify_all();
                });
            const auto until = std::chrono::steady_clock::now() + timeout;
            while (std::chrono::steady_clock::now() < until &&
                   (map_request_->MatchedReaders() == 0 || map_reply_->MatchedWriters() == 0))
                std::this_thread::sleep_for(10ms);
            msg::MapRequest probe;  // a LOAD without a path: BAD_INPUT at once, nothing loaded
            probe.op(msg::MAP_LOAD);
            if (!Probe(*map_request_, probe, map_replies_, until)) return std::nullopt;
        }
        return Send(*map_request_, std::move(r), map_replies_, timeout);
    }
    void Write(const msg::ScanWithPose& m) { ASSERT_TRUE(scan_->Write(m)); }
    void Write(const msg::CameraFrame& m) { ASSERT_TRUE(camera_->Write(m)); }
    std::optional<msg::RecognizeReply> Ask(const std::string& robot, TimestampNs min_scan,
                                           TimestampNs min_camera, std::chrono::seconds timeout) {
        msg::RecognizeRequest r;
        r.robot_id(robot);
        r.k(1);
        r.deadline_ms(10000);
        r.min_scan_stamp(msgconv::TimeToMsg(min_scan));
        r.min_camera_stamp(msgconv::TimeToMsg(min_camera));
        return Ask(std::move(r), timeout);
    }
    // A request as given (client id and request id set here) and its reply.
    std::optional<msg::RecognizeReply> Ask(msg::RecognizeRequest r, std::chrono::seconds timeout) {
        return Send(*request_, std::move(r), replies_, timeout);
    }

  private:
    // Sends `r` every 200 ms until one is answered (or `until`); forgets the answers.
    template <typename Writer, typename Request, typename Reply>
    bool Probe(Writer& writer, const Request& r, std::map<uint64_t, Reply>& replies,
               std::chrono::steady_clock::time_point until) {
        while (std::chrono::steady_clock::now() < until) {
            if (Send(writer, r, replies, 200ms)) {
                std::lock_guard<std::mutex> lock(mutex_);
                replies.clear();
                return true;
            }
        }
        return false;
    }

    // Stamps the peer's client id and the next request id, writes, and waits for the reply the
    // reader callback files under that id.
    template <typename Writer, typename Request, typename Reply>
    std::optional<Reply> Send(Writer& writer, Request r, std::map<uint64_t, Reply>& replies,
                              std::chrono::milliseconds timeout) {
        r.client_id("raw-peer");
        r.request_id(++next_id_);
        const uint64_t id = next_id_;
        writer.Write(r);
        std::unique_lock<std::mutex> lock(mutex_);
        if (!cv_.wait_for(lock, timeout, [&] { return replies.count(id) > 0; }))
            return std::nullopt;
        return replies[id];
    }

    dds::Participant participant_;
    dds::Topics topics_;
    std::unique_ptr<dds::Writer<msg::ScanWithPosePubSubType>> scan_;
    std::unique_ptr<dds::Writer<msg::CameraFramePubSubType>> camera_;
    std::unique_ptr<dds::Writer<msg::RecognizeRequestPubSubType>> request_;
    std::unique_ptr<dds::Reader<msg::RecognizeReplyPubSubType>> reply_;
    std::mutex mutex_;
    std::condition_variable cv_;
    std::map<uint64_t, msg::RecognizeReply> replies_;
    std::unique_ptr<dds::Writer<msg::MapRequestPubSubType>> map_request_;
    std::unique_ptr<dds::Reader<msg::MapReplyPubSubType>> map_reply_;
    std::map<uint64_t, msg::MapReply> map_replies_;
    uint64_t next_id_ = 0;
};

}  // namespace coral::testing
