// The client's table of servers (Client::Servers) stays bounded however many server ids the
// participants on the domain publish statuses under: beyond Client::kMaxKnownServers the one heard
// from longest ago is forgotten, and the newest are kept.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <string>
#include <thread>

#include "client/Client.hpp"
#include "coralPubSubTypes.h"
#include "idl/dds/Participant.hpp"
#include "idl/dds/Topics.hpp"
#include "tests/integration/RawPeer.hpp"
#include "tests/unit/SampleMessages.hpp"

namespace coral {
namespace {

using namespace std::chrono_literals;
constexpr int kDomain = 80;

bool Knows(const Client& client, const std::string& id) {
    const auto all = client.Servers();
    return std::any_of(all.begin(), all.end(),
                       [&](const ServerStatusInfo& s) { return s.server_id == id; });
}

TEST(ClientServerTable, ManyServerIdsAreForgottenOldestFirst) {
    const std::string prefix = "server-table-test";
    ClientConfig cc;
    cc.domain = kDomain;
    cc.topic_prefix = prefix;
    cc.transport = testing::Loopback();
    Client client(cc);
    dds::Participant participant(kDomain, "status-flood", testing::Loopback());
    auto qos = dds::ReliableWriterQos(1);  // as the server's status writer
    qos.durability().kind = eprosima::fastdds::dds::TRANSIENT_LOCAL_DURABILITY_QOS;
    auto writer = participant.CreateWriter<msg::ServerStatusPubSubType>(
        dds::Topics::WithPrefix(prefix).status, qos);
    const auto matched_until = std::chrono::steady_clock::now() + 10s;
    while (writer->MatchedReaders() == 0 && std::chrono::steady_clock::now() < matched_until)
        std::this_thread::sleep_for(10ms);
    ASSERT_GT(writer->MatchedReaders(), 0);

    // One status at a time, each waited for (the client keeps only the latest unread status).
    const int n = static_cast<int>(Client::kMaxKnownServers) + 60;
    auto id = [](int i) { return "flood-" + std::to_string(i); };
    for (int i = 0; i < n; ++i) {
        ASSERT_TRUE(writer->Write(testing::SampleServerStatusMsg(id(i))));
        const auto until = std::chrono::steady_clock::now() + 5s;
        while (!Knows(client, id(i)) && std::chrono::steady_clock::now() < until)
            std::this_thread::sleep_for(1ms);
        ASSERT_TRUE(Knows(client, id(i))) << i;
    }
    EXPECT_EQ(client.Servers().size(), Client::kMaxKnownServers);
    EXPECT_FALSE(Knows(client, id(0)));  // the first heard from went first
    EXPECT_TRUE(Knows(client, id(n - 2)));
}

}  // namespace
}  // namespace coral
