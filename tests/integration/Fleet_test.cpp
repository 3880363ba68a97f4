// Fleet scale-out on DDS partitions (issue 17, docs/fleet.md), DDS domain 73: two coral-server
// processes on loopback own the west and the east half of a run's map, in partitions `west` and
// `east`. A robot client with a region table drives another run across: every query is answered
// by the server(s) its pose selects (the reply's places come from that server's half), and near
// the border, where it asks both, the merged top-k equals the two servers' own answers merged.
#include <iostream>
#include <set>

#include "client/Regions.hpp"
#include "tests/integration/ServiceFixture.hpp"

namespace coral::testing {
namespace {

constexpr int kDomain = 73;
constexpr double kMarginM = 2.0;
constexpr int kK = 3;

struct Half {
    std::string partition, server_id;
    fs::path map;
    std::set<int> frames;  // source frames of its places
};

class Fleet : public ::testing::Test {
  protected:
    static void SetUpTestSuite() { data_ = ServiceData::Make("fleet"); }
    static void TearDownTestSuite() { data_.reset(); }

    void SetUp() override {
        ASSERT_TRUE(data_) << "fixture failed";
        // Split run 00's places at the middle frame; the border lies halfway between the two
        // frames either side (the run heads east there, so x orders them).
        const RunInfo& run = data_->RunAt(0);
        FrameSelection sel;
        sel.every_m = 1.0;
        auto described = data_->Describe(run, sel);
        ASSERT_TRUE(described.ok()) << described.status().ToString();
        const size_t n = described->size();
        ASSERT_GE(n, 8u);
        const auto& mid_w = (*described)[n / 2 - 1].T_world_lidar.translation();
        const auto& mid_e = (*described)[n / 2].T_world_lidar.translation();
        border_x_ = 0.5 * (mid_w.x() + mid_e.x());
        halves_ = {{"west", "west-server", data_->maps_dir / "west.map", {}},
                   {"east", "east-server", data_->maps_dir / "east.map", {}}};
        for (int h = 0; h < 2; ++h) {
            std::vector<DescribedFrame> part;
            for (size_t i = 0; i < n; ++i) {
                const DescribedFrame& f = (*described)[i];
                if ((i < n / 2) != (h == 0)) continue;
                // Every west place lies west of the border, every east place east of it.
                EXPECT_EQ(f.T_world_lidar.translation().x() < border_x_, h == 0) << i;
                halves_[h].frames.insert(f.frame);
                part.push_back(f);
            }
            PlaceMap map;
            map.descriptor_dim = data_->net->info().descriptor_dim;
            map.model_fingerprint = data_->net->info().fingerprint;
            ASSERT_TRUE(AppendPlaces(map, run, std::move(part)).ok());
            ASSERT_TRUE(SavePlaceMap(map, halves_[h].map.string()).ok());
            servers_.push_back(std::make_unique<ServerProcess>(
                WriteConfig(halves_[h]), data_->dir / (halves_[h].server_id + ".log")));
        }
    }
    void TearDown() override {
        for (auto& server : servers_) EXPECT_EQ(server->Kill(SIGINT), 0) << server->Tail();
    }

    fs::path WriteConfig(const Half& half) const {
        const fs::path path = data_->dir / (half.server_id + ".yaml");
        std::ofstream(path) << "server_id: " << half.server_id << "\n"
                            << "dds: {domain: " << kDomain << ", topic_prefix: " << TestPrefix()
                            << ", udp_interfaces: [127.0.0.1], partitions: [" << half.partition
                            << "]}\n"
                            << "model: " << data_->model.string() << "\n"
                            << "map: " << half.map.string() << "\n"
                            << "allowed_map_dirs: [" << data_->maps_dir.string() << "]\n"
                            << "index: {kind: linear}\n"
                            << "sessions: {timeout_s: 600}\n"
                            // Descriptor order only, so the merge can be checked by distance.
                            << "verification: {verify_k: 0}\n";
        return path;
    }

    // The servers' logs, for a failure message (the temp dir goes with the fixture).
    std::string Logs() const {
        std::string text;
        for (const Half& half : halves_) {
            std::ifstream in(data_->dir / (half.server_id + ".log"));
            text += "--- " + half.server_id + ".log\n" +
                    std::string(std::istreambuf_iterator<char>(in), {});
        }
        return text;
    }

    RegionTable Regions() const {
        RegionTable t;
        t.margin_m = kMarginM;
        t.regions.push_back({"west", {-1e4, -1e4}, {border_x_, 1e4}});
        t.regions.push_back({"east", {border_x_, -1e4}, {1e4, 1e4}});
        return t;
    }

    // Waits (bounded) until the client has heard both servers' statuses.
    static bool WaitForBoth(Client& client) {
        const auto until = std::chrono::steady_clock::now() + 30s;
        while (std::chrono::steady_clock::now() < until) {
            if (client.WaitForServer(1s) && client.Servers().size() == 2) return true;
        }
        return false;
    }

    static std::unique_ptr<ServiceData> data_;
    std::vector<Half> halves_;
    std::vector<std::unique_ptr<ServerProcess>> servers_;
    double border_x_ = 0;
};
std::unique_ptr<ServiceData> Fleet::data_;

TEST_F(Fleet, EachQueryIsAnsweredByTheServersItsPoseSelects) {
    ClientConfig rc = LoopbackClient(kDomain);
    rc.regions = Regions();
    Client robot(rc);
    ASSERT_TRUE(WaitForBoth(robot)) << Logs();
    std::set<std::string> fingerprints;
    for (const auto& s : robot.Servers()) fingerprints.insert(s.model_fingerprint);
    EXPECT_EQ(fingerprints.size(), 1u) << "distances are comparable only with the same model";

    // Observers that ask one server each, for the same robot (requests may come from anyone).
    std::vector<std::unique_ptr<Client>> single;
    for (const Half& half : halves_) {
        ClientConfig cc = LoopbackClient(kDomain);
        cc.partitions = {half.partition};
        single.push_back(std::make_unique<Client>(cc));
        ASSERT_TRUE(single.back()->WaitForServer(30s)) << half.partition;
    }
    // The default partition holds no server.
    Client outsider(LoopbackClient(kDomain));
    EXPECT_FALSE(outsider.WaitForServer(1500ms));

    const std::string id = "fleet-robot";
    const RunInfo& drive = data_->RunAt(1);
    int west_only = 0, east_only = 0, both = 0;
    for (int i = 0; i < drive.num_frames && i < data_->frames; ++i) {
        auto frame = data_->data->Load(drive.name, i, kFrameAll);
        ASSERT_TRUE(frame.ok()) << frame.status().ToString();
        // The scan first: its pose picks the servers; the camera frame follows it there.
        ASSERT_TRUE(
            robot.PublishScan(id, frame->cloud, frame->T_world_lidar, SentStamp(*frame)).ok());
        ASSERT_TRUE(robot
                        .PublishCamera(id, frame->image, frame->intrinsics, frame->T_lidar_camera,
                                       SentStamp(*frame))
                        .ok());
        const double x = frame->T_world_lidar.translation().x();
        std::set<std::string> want;
        if (x <= border_x_ + kMarginM) want.insert("west-server");
        if (x >= border_x_ - kMarginM) want.insert("east-server");

        RecognizeResult r = robot.Recognize(id, kK, 10s).get();
        const std::string at = "frame " + std::to_string(i) + " x " + std::to_string(x);
        ASSERT_TRUE(r.status.ok()) << at << ": " << r.status.ToString();
        EXPECT_EQ(std::set<std::string>(r.servers.begin(), r.servers.end()), want) << at;
        ASSERT_EQ(r.matches.size(), static_cast<size_t>(kK)) << at;
        for (const auto& m : r.matches) {
            const Half& half = m.server_id == "west-server" ? halves_[0] : halves_[1];
            EXPECT_TRUE(want.count(m.server_id)) << at << ": " << m.server_id;
            EXPECT_TRUE(half.frames.count(m.source_frame))
                << at << ": place of frame " << m.source_frame << " from " << m.server_id;
        }
        if (want.size() == 1) {
            ++(want.count("west-server") ? west_only : east_only);
            continue;
        }
        ++both;
        // Near the border: the merged answer is the two servers' own answers merged by
        // descriptor distance (the same robot state, so the same distances).
        std::vector<PlaceMatchResult> pooled;
        for (auto& client : single) {
            RecognizeResult one = client->Recognize(id, kK, 10s).get();
            ASSERT_TRUE(one.status.ok()) << at << ": " << one.status.ToString();
            ASSERT_EQ(one.servers.size(), 1u);
            pooled.insert(pooled.end(), one.matches.begin(), one.matches.end());
        }
        std::sort(pooled.begin(), pooled.end(),
                  [](const auto& a, const auto& b) { return a.distance < b.distance; });
        for (int j = 0; j < kK; ++j) {
            EXPECT_NEAR(r.matches[j].distance, pooled[j].distance, 1e-4) << at << " rank " << j;
            if (std::abs(pooled[j].distance - pooled[j + 1].distance) > 1e-4) {
                EXPECT_EQ(r.matches[j].server_id, pooled[j].server_id) << at << " rank " << j;
                EXPECT_EQ(r.matches[j].source_frame, pooled[j].source_frame) << at << " rank " << j;
            }
        }
        for (int j = 1; j < kK; ++j) EXPECT_LE(r.matches[j - 1].distance, r.matches[j].distance);
    }
    std::cout << "fleet: " << west_only << " queries west only, " << both << " both, " << east_only
              << " east only\n";
    EXPECT_GT(west_only, 0);
    EXPECT_GT(east_only, 0);
    EXPECT_GT(both, 0) << "no frame of the drive came within the margin of the border";
    EXPECT_EQ(robot.partitions(), std::vector<std::string>({"east"}));
}

// configs/dds/discovery-server-*.xml: a coral-server in partition `west` and a client that both
// use the client profile find each other through a discovery server (Debian's fastdds-tools;
// `fastdds discovery` runs fast-discovery-server) and nothing else: the client without the
// profile (SIMPLE discovery) finds no server. The test's copy moves the port off 11811.
TEST(FleetDiscoveryServer, ProfilesConnectThroughTheDiscoveryServer) {
    const std::string tool = "/usr/bin/fast-discovery-server";
    if (::access(tool.c_str(), X_OK) != 0) GTEST_SKIP() << "fastdds-tools not installed";
    const fs::path dir =
        fs::temp_directory_path() / ("coral_fleet_ds_" + std::to_string(::getpid()));
    fs::create_directories(dir);
    const std::string port = std::to_string(11000 + ::getpid() % 800);
    // The source tree from this file's path (tests/integration/Fleet_test.cpp).
    const fs::path source = fs::path(__FILE__).parent_path().parent_path().parent_path();
    const fs::path profile = dir / "client.xml";
    ASSERT_EQ(Shell("sed 's/11811/" + port + "/' " +
                    (source / "configs/dds/discovery-server-client.xml").string() + " > " +
                    profile.string()),
              0);
    const pid_t ds = fork();
    if (ds == 0) {
        const int fd = ::open((dir / "ds.log").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        if (fd >= 0) {
            dup2(fd, 1);
            dup2(fd, 2);
        }
        execl(tool.c_str(), tool.c_str(), "-i", "0", "-l", "127.0.0.1", "-p", port.c_str(),
              static_cast<char*>(nullptr));
        _exit(127);
    }
    ASSERT_GT(ds, 0);
    const fs::path config = dir / "server.yaml";
    std::ofstream(config) << "server_id: ds-west\n"
                          << "dds: {domain: " << kDomain + 1 << ", topic_prefix: " << TestPrefix()
                          << ", partitions: [west], profiles_xml: " << profile.string()
                          << ", participant_profile: coral_ds_client}\n"
                          << "model: " << (source / "models/coral-lite.coral").string() << "\n";
    {
        ServerProcess server(config, dir / "server.log");
        ClientConfig cc;
        cc.domain = kDomain + 1;
        cc.topic_prefix = TestPrefix();
        cc.partitions = {"west"};
        cc.transport.profiles_xml = profile.string();
        cc.transport.participant_profile = "coral_ds_client";
        Client client(cc);
        ASSERT_TRUE(client.WaitForServer(30s));
        auto status = client.Status(1s);
        ASSERT_TRUE(status.ok());
        EXPECT_EQ(status->server_id, "ds-west");
        // A request goes through and is answered (NOT_READY: the robot sent nothing).
        RecognizeResult r = client.Recognize("ds-robot", 1, 10s).get();
        EXPECT_TRUE(r.replied) << r.status.ToString();
        EXPECT_EQ(r.status.code(), StatusCode::kNotReady) << r.status.ToString();
        EXPECT_EQ(r.servers, std::vector<std::string>({"ds-west"}));
        ClientConfig simple = LoopbackClient(kDomain + 1);
        simple.partitions = {"west"};
        Client stranger(simple);
        EXPECT_FALSE(stranger.WaitForServer(1500ms)) << "found without the discovery server";
        EXPECT_EQ(server.Kill(SIGINT), 0) << server.Tail();
    }
    ::kill(ds, SIGTERM);
    waitpid(ds, nullptr, 0);
    fs::remove_all(dir);
}

}  // namespace
}  // namespace coral::testing
