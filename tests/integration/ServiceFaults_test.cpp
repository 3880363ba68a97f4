// Faults survived (issue 16 item 3), each against a real coral-server process on DDS loopback
// (domains 68, 74 and 75): a client killed in the middle of its requests, the server killed with
// SIGKILL while it SAVEs (the old file stays loadable, the new one is complete or absent), and a
// disk that fills during a SAVE (an error reply, the old file intact, serving goes on). A server
// restarted while robots stream is ServiceRestart_test; a robot flooding garbage is
// ServiceDefects_test (AFloodDoesNotMakeARealRobotsRequestStale).
#include <sched.h>
#include <sys/mount.h>

#include <cerrno>
#include <cstring>

#include "tests/integration/ServiceFixture.hpp"

namespace coral::testing {
namespace {

// One DDS domain for each test. ctest runs these tests in parallel, and Fast DDS 2.9.1's
// shared-memory transport does not survive a process SIGKILLed beside live participants of its
// domain: in a repeated parallel run (`ctest -R ServiceFaults -j3 --repeat until-fail:6`) a
// killed server or client left the other test's server unreachable (its requests timed out, or a
// restarted server was never discovered). docs/reliability.md has the deployment side of this.
int DomainOf(const std::string& test) {
    if (test.rfind("AClientKilled", 0) == 0) return 68;
    if (test.rfind("ServerKilled", 0) == 0) return 74;
    return 75;
}

class ServiceFaults : public ::testing::Test {
  protected:
    static void SetUpTestSuite() { data_ = ServiceData::Make("svcfaults").release(); }
    static void TearDownTestSuite() {
        delete data_;
        data_ = nullptr;
    }

    void SetUp() override {
        ASSERT_TRUE(data_);
        domain_ = DomainOf(::testing::UnitTest::GetInstance()->current_test_info()->name());
        config_ = data_->WriteConfig(domain_);
    }

    void StartServer() {
        server_ = std::make_unique<ServerProcess>(config_, data_->dir / "server.log");
        client_ = std::make_unique<Client>(LoopbackClient(domain_));
        ASSERT_TRUE(client_->WaitForServer(30s)) << server_->State();
    }

    // Streams the first frames of a run as `robot` and checks that a query is answered.
    void ExpectServes(const std::string& robot) {
        ASSERT_TRUE(
            PublishFrames(*client_, *data_->data, robot, data_->RunAt(1).name, data_->frames - 1)
                .ok());
        RecognizeResult r = client_->Recognize(robot, 3, 20s).get();
        EXPECT_TRUE(r.status.ok()) << r.status.ToString();
        EXPECT_EQ(r.matches.size(), 3u);
    }

    // map_a's places repeated along a line until the map is about `bytes` big (a SAVE that takes
    // long enough to be interrupted).
    fs::path BigMap(size_t copies) const {
        auto a = LoadPlaceMap(data_->map_a.string());
        EXPECT_TRUE(a.ok()) << a.status().ToString();
        PlaceMap big = *a;
        big.places.clear();
        for (size_t c = 0; c < copies; ++c)
            for (Place p : a->places) {
                p.T_world_lidar.translation().x() += 1000.0 * static_cast<double>(c);
                p.frame += static_cast<int>(c * a->places.size());
                big.places.push_back(std::move(p));
            }
        const fs::path path = data_->maps_dir / "big.map";
        EXPECT_TRUE(SavePlaceMap(big, path.string()).ok());
        return path;
    }

    static size_t PlacesIn(const fs::path& path) {
        auto m = LoadPlaceMap(path.string());
        return m.ok() ? m->places.size() : 0;
    }

    static inline ServiceData* data_ = nullptr;
    int domain_ = 0;
    fs::path config_;
    std::unique_ptr<ServerProcess> server_;
    std::unique_ptr<Client> client_;
};

TEST_F(ServiceFaults, AClientKilledMidRequestLeavesTheServerServing) {
    StartServer();
    for (int kill_ms : {300, 900, 2000}) {
        SCOPED_TRACE(kill_ms);
        // A robot streaming as fast as it can and querying after every frame, killed at once.
        const pid_t child = fork();
        if (child == 0) {
            const std::string tool = BinDir() + "/coral-client";
            execl(tool.c_str(), tool.c_str(), "replay", "--domain", std::to_string(domain_).c_str(),
                  "--prefix", TestPrefix().c_str(), "--interface", "127.0.0.1", "--dataset",
                  data_->dataset.c_str(), "--run", data_->RunAt(2).name.c_str(), "--robot",
                  "victim", "--rate", "0", "--query-every", "1", static_cast<char*>(nullptr));
            _exit(127);
        }
        ASSERT_GT(child, 0);
        std::this_thread::sleep_for(std::chrono::milliseconds(kill_ms));
        ::kill(child, SIGKILL);
        int status = 0;
        waitpid(child, &status, 0);
        ASSERT_TRUE(server_->Running()) << "coral-server died with its client";
        ExpectServes("survivor");
    }
    // The killed robot's id keeps working for a robot that takes it over.
    ExpectServes("victim");
    EXPECT_EQ(server_->Kill(SIGTERM), 0) << server_->Tail();
}

TEST_F(ServiceFaults, ServerKilledDuringASaveLeavesTheOldFileOrACompleteNewOne) {
    const fs::path big = BigMap(600);
    const size_t big_places = PlacesIn(big), old_places = PlacesIn(data_->map_a);
    ASSERT_GT(big_places, old_places);
    const fs::path target = data_->maps_dir / "target.map";
    // One SAVE uninterrupted, to time it.
    StartServer();
    ASSERT_TRUE(client_->LoadMap(big.string(), 60s).get().status.ok());
    const auto t0 = std::chrono::steady_clock::now();
    ASSERT_TRUE(client_->SaveMap((data_->maps_dir / "timed.map").string(), 60s).get().status.ok());
    const double save_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    std::printf("SAVE of %zu places: %.0f ms\n", big_places, save_ms);
    int old_kept = 0, new_complete = 0, mid_write = 0;
    for (double share : {0.1, 0.3, 0.5, 0.7, 1.2}) {
        SCOPED_TRACE(share);
        fs::copy_file(data_->map_a, target, fs::copy_options::overwrite_existing);
        if (!server_) StartServer();
        ASSERT_TRUE(client_->LoadMap(big.string(), 60s).get().status.ok());
        auto save = client_->SaveMap(target.string(), 60s);
        std::this_thread::sleep_for(
            std::chrono::microseconds(static_cast<int>(share * save_ms * 1000)));
        EXPECT_EQ(server_->Kill(SIGKILL), -SIGKILL);
        client_.reset();
        server_.reset();
        for (const auto& e : fs::directory_iterator(data_->maps_dir))
            mid_write += e.path().filename().string().rfind("target.map.tmp", 0) == 0;
        const size_t places = PlacesIn(target);
        EXPECT_TRUE(places == old_places || places == big_places)
            << "after SIGKILL the map file holds " << places << " places";
        old_kept += places == old_places;
        new_complete += places == big_places;
    }
    std::printf(
        "killed during SAVE: old file kept %d times (%d of them with a half-written temp file), "
        "new file complete %d times\n",
        old_kept, mid_write, new_complete);
    EXPECT_GT(old_kept, 0) << "no kill landed before the SAVE finished: nothing was tested";
    // The next server starts and serves on the surviving file.
    StartServer();
    ASSERT_TRUE(client_->LoadMap(target.string(), 60s).get().status.ok());
    ExpectServes("after-kill");
    EXPECT_EQ(server_->Kill(SIGTERM), 0) << server_->Tail();
}

TEST_F(ServiceFaults, ADiskThatFillsDuringASaveIsAnErrorAndTheOldFileStays) {
    // A 1 MB tmpfs in a mount namespace of this test process (the server child inherits it).
    if (::unshare(CLONE_NEWNS) != 0)
        GTEST_SKIP() << "no mount namespace here (" << std::strerror(errno) << ")";
    if (::mount(nullptr, "/", nullptr, MS_REC | MS_PRIVATE, nullptr) != 0)
        GTEST_SKIP() << "cannot make mounts private (" << std::strerror(errno) << ")";
    const fs::path small = data_->maps_dir / "small";
    fs::create_directories(small);
    if (::mount("tmpfs", small.c_str(), "tmpfs", 0, "size=1m") != 0)
        GTEST_SKIP() << "cannot mount a tmpfs (" << std::strerror(errno) << ")";
    struct Unmount {
        fs::path dir;
        ~Unmount() { ::umount2(dir.c_str(), MNT_DETACH); }
    } unmount{small};
    const fs::path target = small / "target.map";
    fs::copy_file(data_->map_a, target);
    std::ifstream in(target, std::ios::binary);
    const std::string before((std::istreambuf_iterator<char>(in)), {});
    const fs::path big = BigMap(100);
    ASSERT_GT(fs::file_size(big), 1u << 20);

    StartServer();
    ASSERT_TRUE(client_->LoadMap(big.string(), 60s).get().status.ok());
    MapResult saved = client_->SaveMap(target.string(), 60s).get();
    EXPECT_FALSE(saved.status.ok());
    EXPECT_NE(saved.status.message().find("space"), std::string::npos) << saved.status.ToString();
    std::ifstream again(target, std::ios::binary);
    EXPECT_EQ(std::string((std::istreambuf_iterator<char>(again)), {}), before)
        << "the old map file changed";
    // Nothing left behind that would keep the disk full.
    for (const auto& e : fs::directory_iterator(small))
        EXPECT_EQ(e.path().filename(), "target.map") << "left behind: " << e.path();
    // Serving goes on with the loaded map, and a SAVE where there is room works.
    ExpectServes("disk-full");
    EXPECT_EQ(client_->MapInfo(10s).get().num_places, PlacesIn(big));
    EXPECT_TRUE(client_->SaveMap((data_->maps_dir / "roomy.map").string(), 60s).get().status.ok());
    EXPECT_EQ(server_->Kill(SIGTERM), 0) << server_->Tail();
}

}  // namespace
}  // namespace coral::testing
