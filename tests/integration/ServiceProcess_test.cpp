// A real coral-server process and real clients on loopback (DDS domain 62): the server's
// matches equal the offline path's (ObservationBuilder + Embed + PlaceIndex) for the same frame
// and model; two robots at once get correct, separate answers; bad fields get BAD_INPUT and the
// server keeps serving; SIGINT stops it cleanly.
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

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

// coral-client bench --warmup --csv: the queries of each robot's first seconds are summarised
// apart ("joining") and the rest make the main figures; the CSV has one row per query of both.
TEST_F(ServiceProcess, BenchSummarisesTheJoiningSecondsApartAndWritesEveryQuery) {
    const fs::path json = data_->dir / "bench.json", csv = data_->dir / "bench.csv";
    const std::string bench = BinDir() + "/coral-client bench --domain " + std::to_string(kDomain) +
                              " --prefix " + TestPrefix() + " --interface 127.0.0.1 --dataset " +
                              data_->dataset.string() + " --run " + data_->RunAt(1).name +
                              " --robots 2 --rate 10 --duration 1.6 --query-every 2 " +
                              "--warmup 0.5 --phase spread --timeout-ms 20000 --json " +
                              json.string() + " --csv " + csv.string();
    const fs::path log = data_->dir / "bench.log";
    ASSERT_EQ(Shell(bench + " > " + log.string() + " 2>&1"), 0) << LogTail(log);
    std::ifstream in(json);
    const nlohmann::json j = nlohmann::json::parse(in);
    // 2 robots x 16 frames, a query after every second frame, sent 0.1, 0.3, ... 1.5 s after
    // each robot's start (robot 1 half a frame period after robot 0: --phase spread).
    EXPECT_EQ(j["phase"].get<std::string>(), "spread");
    const int steady = j["sent"].get<int>(), joining = j["joining"]["sent"].get<int>();
    EXPECT_EQ(steady + joining, 16);
    EXPECT_GE(joining, 4);
    EXPECT_LE(joining, 6);
    EXPECT_EQ(j["lost"].get<int>() + j["joining"]["lost"].get<int>(), 0);
    EXPECT_EQ(j["warmup_s"].get<double>(), 0.5);
    std::ifstream rows(csv);
    std::string line;
    ASSERT_TRUE(std::getline(rows, line));
    EXPECT_EQ(line.rfind("robot,query,frame,sent_s,status,latency_ms,server_total_ms", 0), 0u);
    int count = 0, early = 0;
    while (std::getline(rows, line)) {
        ++count;
        std::vector<std::string> f;
        std::stringstream ss(line);
        for (std::string item; std::getline(ss, item, ',');) f.push_back(item);
        ASSERT_EQ(f.size(), 12u) << line;
        EXPECT_EQ(f[4], "OK") << line;
        early += std::stod(f[3]) < 0.5;
        EXPECT_GE(std::stod(f[5]), std::stod(f[6])) << "end to end below the server's total";
    }
    EXPECT_EQ(count, 16);
    EXPECT_EQ(early, joining);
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
