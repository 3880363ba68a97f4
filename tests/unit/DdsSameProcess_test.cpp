// Several DDS participants in one process (two coral::Client objects, or a server and its
// clients in one test) that come and go while the others keep talking. With Fast DDS 2.9's
// intraprocess delivery on, deleting one could crash the process: another's writer called into
// the deleted participant's readers (CI: a call to address 0 from
// StatefulWriter::intraprocess_gap). dds::Participant turns that delivery off.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <memory>
#include <thread>

#include "coralPubSubTypes.h"
#include "idl/dds/DdsConfig.hpp"
#include "idl/dds/Participant.hpp"
#include "tests/integration/RawPeer.hpp"
#include "tests/support/WaitUntil.hpp"

namespace coral {
namespace {

using StatusType = msg::ServerStatusPubSubType;
using testing::Loopback;
using testing::WaitUntil;

int Domain() { return 150 + getpid() % 50; }  // parallel test runs never cross-talk

// One participant with a writer and a reader on the shared topic; counts what it hears.
struct Peer {
    explicit Peer(const std::string& name)
        : participant(std::make_unique<dds::Participant>(Domain(), name, Loopback())) {
        reader = participant->CreateReader<StatusType>(
            "same_process_status", dds::ReliableReaderQos(8),
            [this](msg::ServerStatus&&, const dds::SampleInfo&) { ++heard; });
        writer =
            participant->CreateWriter<StatusType>("same_process_status", dds::ReliableWriterQos(8));
    }
    bool Say(uint64_t n) {
        msg::ServerStatus s;
        s.server_id("peer");
        s.requests_total(n);
        return writer->Write(s);
    }
    std::unique_ptr<dds::Participant> participant;
    std::unique_ptr<dds::Reader<StatusType>> reader;
    std::unique_ptr<dds::Writer<StatusType>> writer;
    std::atomic<int> heard{0};
};

TEST(DdsSameProcess, ParticipantsComeAndGoWhileAnotherKeepsWriting) {
    Peer stay("stay");
    EXPECT_TRUE(dds::IntraprocessDeliveryIsOff());
    std::atomic<bool> stop{false};
    std::atomic<uint64_t> written{0};
    std::thread talker([&] {  // writes through every creation and deletion below
        while (!stop) {
            stay.Say(++written);
            std::this_thread::sleep_for(std::chrono::milliseconds(1));
        }
    });
    // As two clients in one test: both come, talk, and go one right after the other (the
    // second one's endpoints are deleted while the first one's deletion is still being
    // discovered).
    for (int round = 0; round < 10; ++round) {
        const std::string name = "visitor-" + std::to_string(round);
        auto first = std::make_unique<Peer>(name + "a");
        auto second = std::make_unique<Peer>(name + "b");
        for (Peer* v : {first.get(), second.get()}) {
            ASSERT_TRUE(WaitUntil([&] { return v->heard > 0; }, std::chrono::seconds(20)))
                << name << ": a visitor heard nothing from the staying participant";
        }
        const int before = stay.heard;
        for (int i = 0; i < 5; ++i) first->Say(i), second->Say(i);
        ASSERT_TRUE(WaitUntil([&] { return stay.heard >= before + 10; }, std::chrono::seconds(20)))
            << name << ": the staying participant missed the visitors' samples";
        if (round % 2) std::swap(first, second);
        first.reset();
        second->reader.reset();
        second->writer.reset();
        second.reset();
    }
    stop = true;
    talker.join();
    // The staying participant still hears itself after all visitors left.
    const int before = stay.heard;
    ASSERT_TRUE(stay.Say(0));
    EXPECT_TRUE(WaitUntil([&] { return stay.heard > before; }, std::chrono::seconds(20)));
}

}  // namespace
}  // namespace coral
