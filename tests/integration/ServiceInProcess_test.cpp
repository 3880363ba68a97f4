// coral::server::Server and coral::Client in one process over DDS loopback (SHM + UDP), with a
// model and observation source double so that every status path is checked quickly and exactly:
// matches, separate robots, BAD_INPUT, NOT_READY, NO_MAP, OVERLOADED, batching, LOAD / SAVE /
// ADD_CURRENT, refused loads, paths outside the allowed folders. DDS domain 61.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <thread>

#include "client/Client.hpp"
#include "common/map/PlaceMap.hpp"
#include "server/Server.hpp"
#include "tests/integration/InProcessDoubles.hpp"
#include "tests/unit/ServerDoubles.hpp"

namespace coral {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
constexpr int kDomain = 61;

using testing::At;
using testing::FakeModel;
using testing::LineMap;
using FakeSource = testing::PoseOnlySource;

class ServiceInProcess : public ::testing::Test {
  protected:
    void SetUp() override {
        dir_ = fs::temp_directory_path() / ("coral_inproc_" + std::to_string(::getpid()));
        fs::create_directories(dir_ / "maps");
        ASSERT_TRUE(SavePlaceMap(LineMap(20, 0.0), (dir_ / "maps" / "a.map").string()).ok());
        ASSERT_TRUE(SavePlaceMap(LineMap(20, 1.0), (dir_ / "maps" / "b.map").string()).ok());
        ASSERT_TRUE(SavePlaceMap(LineMap(5, 0.0, "other-model"),
                                 (dir_ / "maps" / "wrong_model.map").string())
                        .ok());
        std::ofstream(dir_ / "maps" / "corrupt.map") << "this is not a map";
        config_.model_path = "fake";
        config_.domain = kDomain;
        config_.server_id = "inproc";
        // Unique per process: ctest may run this file's cases in parallel on the same domain.
        config_.topic_prefix = "coral_inproc_" + std::to_string(::getpid());
        config_.map_path = (dir_ / "maps" / "a.map").string();
        config_.allowed_map_dirs = {(dir_ / "maps").string()};
        config_.transport.udp_interfaces = {"127.0.0.1"};
        config_.index.kind = "linear";
    }
    void TearDown() override {
        client_.reset();
        server_.reset();
        fs::remove_all(dir_);
    }
    void Start(std::chrono::milliseconds model_ms = 0ms) {
        server_ = std::make_unique<server::Server>(config_, std::make_shared<FakeModel>(model_ms),
                                                   [] { return std::make_unique<FakeSource>(); });
        ClientConfig cc;
        cc.domain = kDomain;
        cc.topic_prefix = config_.topic_prefix;
        cc.transport.udp_interfaces = {"127.0.0.1"};
        client_ = std::make_unique<Client>(cc);
        ASSERT_TRUE(client_->WaitForServer(10s));
    }
    LidarCloud Cloud() const { return {LidarPoint{1.f, 0.f, 0.f, 0.f}}; }

    fs::path dir_;
    server::ServerConfig config_;
    std::unique_ptr<server::Server> server_;
    std::unique_ptr<Client> client_;
};

TEST_F(ServiceInProcess, AnswersWithTheNearestPlacesAndTheMapVersion) {
    Start();
    ASSERT_TRUE(client_->PublishScan("r1", Cloud(), At(41.0, 0.0), 1000).ok());
    RecognizeResult r = client_->Recognize("r1", 3, 5s).get();
    ASSERT_TRUE(r.status.ok()) << r.status.ToString();
    ASSERT_TRUE(r.replied);
    ASSERT_EQ(r.matches.size(), 3u);
    EXPECT_EQ(r.matches[0].place_id, 4);
    EXPECT_EQ(r.matches[0].source_run, "line");
    EXPECT_NEAR(r.matches[0].T_world_place.translation().x(), 40.0, 1e-9);
    EXPECT_LE(r.matches[0].distance, r.matches[1].distance);
    EXPECT_EQ(r.map_version, 1u);
    EXPECT_GE(r.server.total_ms, r.server.network_ms);
    EXPECT_EQ(r.server.batch_size, 1);
}

TEST_F(ServiceInProcess, TwoRobotsAtOnceGetTheirOwnAnswers) {
    Start();
    ClientConfig cc;
    cc.domain = kDomain;
    cc.topic_prefix = config_.topic_prefix;
    cc.transport.udp_interfaces = {"127.0.0.1"};
    Client other(cc);
    ASSERT_TRUE(other.WaitForServer(10s));
    std::vector<std::thread> robots;
    std::atomic<int> correct{0};
    for (int robot = 0; robot < 2; ++robot) {
        robots.emplace_back([&, robot] {
            Client& c = robot == 0 ? *client_ : other;
            const std::string id = "robot" + std::to_string(robot);
            for (int i = 0; i < 10; ++i) {
                const int place = robot == 0 ? i : 19 - i;
                c.PublishScan(id, Cloud(), At(10.0 * place + 1.0, 0.0), 1000 + i);
                RecognizeResult r = c.Recognize(id, 1, 5s).get();
                if (r.status.ok() && !r.matches.empty() && r.matches[0].place_id == place)
                    ++correct;
            }
        });
    }
    for (auto& t : robots) t.join();
    EXPECT_EQ(correct.load(), 20);
}

TEST_F(ServiceInProcess, BadFieldsGetBadInputAndTheServerKeepsServing) {
    Start();
    ASSERT_TRUE(client_->PublishScan("r1", Cloud(), At(0, 0), 1000).ok());
    EXPECT_EQ(client_->RecognizeRaw("r1", 0, 1000, 5s).get().status.code(), StatusCode::kBadInput);
    EXPECT_EQ(client_->RecognizeRaw("r1", 1000, 1000, 5s).get().status.code(),
              StatusCode::kBadInput);
    EXPECT_EQ(client_->RecognizeRaw("bad robot!", 1, 1000, 5s).get().status.code(),
              StatusCode::kBadInput);
    EXPECT_EQ(client_->RecognizeRaw("r1", 1, 3600000, 5s).get().status.code(),
              StatusCode::kBadInput);
    EXPECT_EQ(client_->Recognize("nobody", 1, 5s).get().status.code(), StatusCode::kNotReady);
    EXPECT_TRUE(client_->Recognize("r1", 1, 5s).get().status.ok());
}

TEST_F(ServiceInProcess, NoMapUntilOneIsLoaded) {
    config_.map_path.clear();
    Start();
    ASSERT_TRUE(client_->PublishScan("r1", Cloud(), At(0, 0), 1000).ok());
    EXPECT_EQ(client_->Recognize("r1", 1, 5s).get().status.code(), StatusCode::kNoMap);
    MapResult load = client_->LoadMap((dir_ / "maps" / "a.map").string(), 10s).get();
    ASSERT_TRUE(load.status.ok()) << load.status.ToString();
    EXPECT_EQ(load.num_places, 20u);
    EXPECT_TRUE(client_->Recognize("r1", 1, 5s).get().status.ok());
}

TEST_F(ServiceInProcess, FullQueueAnswersOverloadedNeverSilently) {
    config_.queue.capacity = 1;
    config_.queue.max_batch = 1;
    Start(100ms);
    ASSERT_TRUE(client_->PublishScan("r1", Cloud(), At(0, 0), 1000).ok());
    std::vector<std::future<RecognizeResult>> futures;
    for (int i = 0; i < 8; ++i) futures.push_back(client_->Recognize("r1", 1, 10s));
    int ok = 0, overloaded = 0;
    for (auto& f : futures) {
        RecognizeResult r = f.get();
        EXPECT_TRUE(r.replied);
        ok += r.status.ok();
        overloaded += r.status.code() == StatusCode::kOverloaded;
    }
    EXPECT_EQ(ok + overloaded, 8);
    EXPECT_GE(overloaded, 1);
    EXPECT_GE(ok, 1);
}

TEST_F(ServiceInProcess, QueuedRequestsAreEmbeddedInBatches) {
    config_.queue.max_batch = 8;
    Start(100ms);
    for (int i = 0; i < 8; ++i) {
        ASSERT_TRUE(
            client_->PublishScan("r" + std::to_string(i), Cloud(), At(10.0 * i, 0), 1000).ok());
    }
    std::vector<std::future<RecognizeResult>> futures;
    for (int i = 0; i < 8; ++i)
        futures.push_back(client_->Recognize("r" + std::to_string(i), 1, 10s));
    int largest = 0;
    for (int i = 0; i < 8; ++i) {
        RecognizeResult r = futures[i].get();
        ASSERT_TRUE(r.status.ok()) << r.status.ToString();
        EXPECT_EQ(r.matches.at(0).place_id, i);
        largest = std::max(largest, r.server.batch_size);
    }
    EXPECT_GT(largest, 1);
}

TEST_F(ServiceInProcess, LoadSwapsWhileQueriesContinueAndRefusalsKeepTheOldMap) {
    Start();
    const auto maps = dir_ / "maps";
    ASSERT_TRUE(client_->PublishScan("r1", Cloud(), At(0, 0), 1000).ok());
    EXPECT_EQ(client_->LoadMap((maps / "missing.map").string(), 10s).get().status.code(),
              StatusCode::kNotFound);
    EXPECT_FALSE(client_->LoadMap((maps / "corrupt.map").string(), 10s).get().status.ok());
    MapResult wrong = client_->LoadMap((maps / "wrong_model.map").string(), 10s).get();
    EXPECT_EQ(wrong.status.code(), StatusCode::kBadInput);
    EXPECT_NE(wrong.status.message().find("other-model"), std::string::npos);
    EXPECT_EQ(client_->LoadMap("/etc/passwd", 10s).get().status.code(), StatusCode::kDenied);
    RecognizeResult still = client_->Recognize("r1", 1, 5s).get();
    ASSERT_TRUE(still.status.ok());
    EXPECT_EQ(still.map_version, 1u);
    EXPECT_NEAR(still.matches[0].T_world_place.translation().y(), 0.0, 1e-9);

    MapResult loaded = client_->LoadMap((maps / "b.map").string(), 10s).get();
    ASSERT_TRUE(loaded.status.ok()) << loaded.status.ToString();
    EXPECT_EQ(loaded.map_version, 2u);
    RecognizeResult after = client_->Recognize("r1", 1, 5s).get();
    ASSERT_TRUE(after.status.ok());
    EXPECT_EQ(after.map_version, 2u);
    EXPECT_NEAR(after.matches[0].T_world_place.translation().y(), 1.0, 1e-9);
}

TEST_F(ServiceInProcess, AddCurrentThenSaveAndReload) {
    Start();
    ASSERT_TRUE(client_->PublishScan("r1", Cloud(), At(500, 500), 1000).ok());
    ASSERT_TRUE(client_->Recognize("r1", 1, 5s).get().status.ok());  // the scan is integrated
    MapResult added = client_->AddCurrentPlace("r1", 10s).get();
    ASSERT_TRUE(added.status.ok()) << added.status.ToString();
    EXPECT_EQ(added.num_places, 21u);
    EXPECT_EQ(added.map_version, 2u);
    RecognizeResult r = client_->Recognize("r1", 1, 5s).get();
    ASSERT_TRUE(r.status.ok());
    EXPECT_EQ(r.matches[0].place_id, 20);
    const std::string saved = (dir_ / "maps" / "saved.map").string();
    ASSERT_TRUE(client_->SaveMap(saved, 10s).get().status.ok());
    auto reread = LoadPlaceMap(saved);
    ASSERT_TRUE(reread.ok()) << reread.status().ToString();
    EXPECT_EQ(reread->places.size(), 21u);
    EXPECT_EQ(client_->SaveMap("/tmp/../etc/x.map", 10s).get().status.code(), StatusCode::kDenied);
    MapResult info = client_->MapInfo(5s).get();
    EXPECT_EQ(info.num_places, 21u);
    EXPECT_EQ(info.model_fingerprint, "fake-model-1");
}

TEST_F(ServiceInProcess, DeniedOperationsAndStatus) {
    config_.map_operations = {"info"};
    Start();
    EXPECT_EQ(client_->LoadMap((dir_ / "maps" / "b.map").string(), 10s).get().status.code(),
              StatusCode::kDenied);
    EXPECT_TRUE(client_->MapInfo(5s).get().status.ok());
    auto status = client_->Status(10s);
    ASSERT_TRUE(status.ok()) << status.status().ToString();
    EXPECT_EQ(status->server_id, "inproc");
    EXPECT_EQ(status->num_places, 20u);
}

TEST_F(ServiceInProcess, ShutdownAnswersQueuedRequests) {
    Start(200ms);
    ASSERT_TRUE(client_->PublishScan("r1", Cloud(), At(0, 0), 1000).ok());
    std::vector<std::future<RecognizeResult>> futures;
    for (int i = 0; i < 4; ++i) futures.push_back(client_->Recognize("r1", 1, 10s));
    // Wait until the server has them all, then stop it while they are queued or running.
    const auto until = std::chrono::steady_clock::now() + 10s;
    while (server_->counters().requests_total < 4 && std::chrono::steady_clock::now() < until) {
        std::this_thread::sleep_for(5ms);
    }
    server_->Stop();
    int answered = 0;
    for (auto& f : futures) {
        RecognizeResult r = f.get();
        answered += r.replied;
        if (r.replied) {
            EXPECT_TRUE(r.status.ok() || r.status.code() == StatusCode::kInternal)
                << r.status.ToString();
        }
    }
    EXPECT_EQ(answered, 4);
}

}  // namespace
}  // namespace coral
