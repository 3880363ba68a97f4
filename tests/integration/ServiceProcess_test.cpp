// A real coral-server process and real clients on loopback (DDS domain 62): the server's
// matches equal the offline path's (ObservationBuilder + Embed + PlaceIndex) for the same frame
// and model; two robots at once get correct, separate answers; bad fields get BAD_INPUT and the
// server keeps serving; SIGINT stops it cleanly.
#include <opencv2/imgcodecs.hpp>

#include "tests/integration/ServiceFixture.hpp"

namespace coral::testing {
namespace {

constexpr int kDomain = 62;

class ServiceProcess : public ::testing::Test {
  protected:
    static void SetUpTestSuite() { data_ = ServiceData::Make("svcproc"); }
    static void TearDownTestSuite() { data_.reset(); }
    void SetUp() override {
        ASSERT_TRUE(data_) << "fixture failed";
        server_ =
            std::make_unique<ServerProcess>(data_->WriteConfig(kDomain), data_->dir / "server.log");
        client_ = std::make_unique<Client>(LoopbackClient(kDomain));
        ASSERT_TRUE(client_->WaitForServer(30s)) << "server did not come up\n" << server_->State();
    }
    void TearDown() override {
        client_.reset();
        if (server_) {
            EXPECT_EQ(server_->Kill(SIGINT), 0) << server_->Tail();
        }
    }

    // Publishes the frames as `robot`, queries, and compares with the offline reference.
    void ExpectSameAsOffline(Client& client, const std::string& robot, const RunInfo& run,
                             int last) {
        ASSERT_TRUE(PublishFrames(client, *data_->data, robot, run.name, last).ok());
        RecognizeResult r = client.Recognize(robot, 5, 20s).get();
        ASSERT_TRUE(r.status.ok()) << robot << ": " << r.status.ToString();
        auto offline = data_->OfflineMatches(run, last, 1000, data_->map_a);
        ASSERT_TRUE(offline.ok()) << offline.status().ToString();
        ExpectSameRanking(r, *offline, 5, robot);
        EXPECT_EQ(r.map_version, 1u);
    }

    static std::unique_ptr<ServiceData> data_;
    std::unique_ptr<ServerProcess> server_;
    std::unique_ptr<Client> client_;
};
std::unique_ptr<ServiceData> ServiceProcess::data_;

TEST_F(ServiceProcess, MatchesEqualTheOfflinePath) {
    ExpectSameAsOffline(*client_, "eq-robot", data_->RunAt(1), data_->frames - 1);
}

// coral-client replay --view: one PNG per viewed query (query elevation image, the top-1 place's
// from the map, the camera overlay side by side); --view without --map is refused.
TEST_F(ServiceProcess, ReplayWritesLiveViews) {
    const fs::path views = data_->dir / "views";
    const std::string replay = BinDir() + "/coral-client replay --domain " +
                               std::to_string(kDomain) + " --prefix " + TestPrefix() +
                               " --interface 127.0.0.1 --dataset " + data_->dataset.string() +
                               " --run " + data_->RunAt(1).name + " --robot viewer --rate 0 " +
                               "--query-every 4 --view " + views.string() + " --view-every 2";
    ASSERT_EQ(Shell(replay + " --map " + data_->map_a.string() + " > " +
                    (data_->dir / "view.log").string() + " 2>&1"),
              0)
        << "see " << (data_->dir / "view.log");
    std::vector<fs::path> pngs;
    for (const auto& e : fs::directory_iterator(views)) pngs.push_back(e.path());
    ASSERT_EQ(pngs.size(), 2u);  // 4 queries of 16 frames, every second one viewed
    const cv::Mat img = cv::imread(pngs.front().string());
    ASSERT_FALSE(img.empty());
    // Three panels: two elevation images of the map's window (4 px per cell) and the overlay.
    auto map = LoadPlaceMap(data_->map_a.string());
    ASSERT_TRUE(map.ok());
    EXPECT_GT(img.cols, 2 * 4 * map->geometry_window.cols + 100);
    EXPECT_GE(img.rows, 4 * map->geometry_window.rows);
    EXPECT_NE(Shell(replay + " > /dev/null 2>&1"), 0);  // --view needs --map
}

TEST_F(ServiceProcess, TwoRobotsAtOnceGetCorrectSeparateAnswers) {
    Client second(LoopbackClient(kDomain));
    ASSERT_TRUE(second.WaitForServer(30s));
    std::thread a(
        [&] { ExpectSameAsOffline(*client_, "robot-a", data_->RunAt(1), data_->frames - 1); });
    std::thread b(
        [&] { ExpectSameAsOffline(second, "robot-b", data_->RunAt(2), data_->frames / 2); });
    a.join();
    b.join();
}

TEST_F(ServiceProcess, BadFieldsGetBadInputAndServingContinues) {
    ASSERT_TRUE(PublishFrames(*client_, *data_->data, "bad-robot", data_->RunAt(1).name, 3).ok());
    EXPECT_EQ(client_->RecognizeRaw("bad-robot", 0, 1000, 20s).get().status.code(),
              StatusCode::kBadInput);
    EXPECT_EQ(client_->RecognizeRaw("bad-robot", 5000, 1000, 20s).get().status.code(),
              StatusCode::kBadInput);
    EXPECT_EQ(client_->RecognizeRaw("", 1, 1000, 20s).get().status.code(), StatusCode::kBadInput);
    EXPECT_EQ(client_->RecognizeRaw("bad robot", 1, 1000, 20s).get().status.code(),
              StatusCode::kBadInput);
    EXPECT_EQ(client_->LoadMap("", 20s).get().status.code(), StatusCode::kBadInput);
    EXPECT_EQ(client_->Recognize("never-seen", 1, 20s).get().status.code(), StatusCode::kNotReady);
    RecognizeResult ok = client_->Recognize("bad-robot", 3, 20s).get();
    EXPECT_TRUE(ok.status.ok()) << ok.status.ToString();
    EXPECT_EQ(ok.matches.size(), 3u);
    auto status = client_->Status(10s);
    ASSERT_TRUE(status.ok());
    EXPECT_EQ(status->server_id, "test-server");
}

}  // namespace
}  // namespace coral::testing
