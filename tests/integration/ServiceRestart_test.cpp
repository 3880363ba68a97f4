// A running client finds a killed and restarted coral-server again (DDS domain 64).
#include "tests/integration/ServiceFixture.hpp"

namespace coral::testing {
namespace {

constexpr int kDomain = 64;

TEST(ServiceRestart, RunningClientFindsTheRestartedServer) {
    auto data = ServiceData::Make("svcrestart");
    ASSERT_TRUE(data);
    const fs::path config = data->WriteConfig(kDomain);
    const std::string run = data->RunAt(1).name;
    const int last = data->frames - 1;
    auto server = std::make_unique<ServerProcess>(config, data->dir / "server.log");
    Client client(LoopbackClient(kDomain));
    ASSERT_TRUE(client.WaitForServer(30s));
    ASSERT_TRUE(PublishFrames(client, *data->data, "restart-robot", run, last).ok());
    RecognizeResult before = client.Recognize("restart-robot", 3, 20s).get();
    ASSERT_TRUE(before.status.ok()) << before.status.ToString();

    EXPECT_EQ(server->Kill(SIGKILL), -SIGKILL);
    RecognizeResult during = client.Recognize("restart-robot", 3, 500ms).get();
    EXPECT_FALSE(during.replied);
    EXPECT_EQ(during.status.code(), StatusCode::kTimeout);

    server = std::make_unique<ServerProcess>(config, data->dir / "server.log");
    // Ask until the new server answers at all (discovery takes a moment): it has no session for
    // the robot yet, so it says NOT_READY.
    RecognizeResult probe;
    const auto until = std::chrono::steady_clock::now() + 40s;
    while (std::chrono::steady_clock::now() < until && !probe.replied) {
        probe = client.Recognize("restart-robot", 3, 1s).get();
    }
    ASSERT_TRUE(probe.replied) << "the restarted server was not found";
    EXPECT_EQ(probe.status.code(), StatusCode::kNotReady) << probe.status.ToString();
    // The robot keeps streaming; the same frames give the same answer as before the restart.
    ASSERT_TRUE(PublishFrames(client, *data->data, "restart-robot", run, last).ok());
    RecognizeResult after = client.Recognize("restart-robot", 3, 20s).get();
    ASSERT_TRUE(after.status.ok()) << after.status.ToString();
    ASSERT_EQ(after.matches.size(), before.matches.size());
    // The same frames give the same answer (places with tied distances may swap).
    for (size_t i = 0; i < before.matches.size(); ++i) {
        // Tolerance as ExpectSameRanking: 1e-4..6e-4 measured between runs of the same frames.
        EXPECT_NEAR(after.matches[i].distance, before.matches[i].distance, 2e-3) << "rank " << i;
    }
    EXPECT_EQ(server->Kill(SIGTERM), 0) << server->Tail();
}

}  // namespace
}  // namespace coral::testing
