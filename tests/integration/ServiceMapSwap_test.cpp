// Map hot swap against a real coral-server process (DDS domain 63): a LOAD during 10 Hz queries
// loses no reply and later replies carry the new map version; LOADs of a missing or corrupt
// file are refused while queries continue on the old map.
#include "tests/integration/ServiceFixture.hpp"

namespace coral::testing {
namespace {

constexpr int kDomain = 63;

class ServiceMapSwap : public ::testing::Test {
  protected:
    static void SetUpTestSuite() { data_ = ServiceData::Make("svcswap"); }
    static void TearDownTestSuite() { data_.reset(); }
    void SetUp() override {
        ASSERT_TRUE(data_) << "fixture failed";
        server_ =
            std::make_unique<ServerProcess>(data_->WriteConfig(kDomain), data_->dir / "server.log");
        client_ = std::make_unique<Client>(LoopbackClient(kDomain));
        ASSERT_TRUE(client_->WaitForServer(30s));
        run_ = data_->RunAt(2).name;
        ASSERT_TRUE(PublishFrames(*client_, *data_->data, robot_, run_, data_->frames - 1).ok());
    }
    void TearDown() override {
        client_.reset();
        if (server_) {
            EXPECT_EQ(server_->Kill(SIGINT), 0) << server_->Tail();
        }
    }

    static std::unique_ptr<ServiceData> data_;
    std::unique_ptr<ServerProcess> server_;
    std::unique_ptr<Client> client_;
    std::string run_;
    const std::string robot_ = "swap-robot";
};
std::unique_ptr<ServiceData> ServiceMapSwap::data_;

TEST_F(ServiceMapSwap, LoadDuringTenHertzQueriesLosesNoReply) {
    std::atomic<bool> stop{false};
    std::vector<RecognizeResult> results;
    std::thread querier([&] {
        auto next = std::chrono::steady_clock::now();
        // Until the new version has been seen for a while, and at least 20 queries.
        int after_swap = 0;
        while (!stop && (results.size() < 20 || after_swap < 5) && results.size() < 300) {
            next += 100ms;
            results.push_back(client_->Recognize(robot_, 3, 10s).get());
            if (results.back().map_version >= 2) ++after_swap;
            std::this_thread::sleep_until(next);
        }
    });
    // Swap once a few replies came back from the first map.
    Client admin(LoopbackClient(kDomain));
    ASSERT_TRUE(admin.WaitForServer(30s));
    MapResult info = admin.MapInfo(10s).get();
    ASSERT_TRUE(info.status.ok());
    EXPECT_EQ(info.map_version, 1u);
    MapResult loaded = admin.LoadMap(data_->map_b.string(), 30s).get();
    ASSERT_TRUE(loaded.status.ok()) << loaded.status.ToString();
    EXPECT_EQ(loaded.map_version, 2u);
    querier.join();
    ASSERT_GE(results.size(), 20u);
    uint64_t last_version = 0;
    for (const auto& r : results) {
        EXPECT_TRUE(r.replied) << "request " << r.request_id << " lost";
        EXPECT_TRUE(r.status.ok()) << r.status.ToString();
        EXPECT_GE(r.map_version, last_version) << "map versions must not go back";
        last_version = r.map_version;
    }
    EXPECT_EQ(results.back().map_version, 2u);
    // After the swap the matches come from map B.
    const auto map_b = LoadPlaceMap(data_->map_b.string());
    ASSERT_TRUE(map_b.ok());
    EXPECT_EQ(results.back().matches.at(0).source_run, map_b->places.front().run);
}

TEST_F(ServiceMapSwap, MissingOrCorruptMapsAreRefusedWhileQueriesContinue) {
    const fs::path corrupt = data_->maps_dir / "corrupt.map";
    {
        // A real map file with one flipped byte in the middle.
        fs::copy_file(data_->map_a, corrupt, fs::copy_options::overwrite_existing);
        std::fstream f(corrupt, std::ios::in | std::ios::out | std::ios::binary);
        const auto size = fs::file_size(corrupt);
        f.seekp(static_cast<std::streamoff>(size / 2));
        char c;
        f.seekg(static_cast<std::streamoff>(size / 2));
        f.get(c);
        f.seekp(static_cast<std::streamoff>(size / 2));
        f.put(static_cast<char>(c ^ 0x5a));
    }
    const fs::path truncated = data_->maps_dir / "truncated.map";
    fs::copy_file(data_->map_a, truncated, fs::copy_options::overwrite_existing);
    fs::resize_file(truncated, fs::file_size(truncated) / 3);

    auto missing = client_->LoadMap((data_->maps_dir / "missing.map").string(), 30s);
    auto bad = client_->LoadMap(corrupt.string(), 30s);
    // Queries keep being answered from map A meanwhile.
    for (int i = 0; i < 5; ++i) {
        RecognizeResult r = client_->Recognize(robot_, 1, 10s).get();
        ASSERT_TRUE(r.status.ok()) << r.status.ToString();
        EXPECT_EQ(r.map_version, 1u);
    }
    MapResult m = missing.get();
    EXPECT_EQ(m.status.code(), StatusCode::kNotFound) << m.status.ToString();
    MapResult b = bad.get();
    EXPECT_FALSE(b.status.ok());
    EXPECT_FALSE(b.status.message().empty());
    EXPECT_EQ(b.map_version, 1u);
    MapResult t = client_->LoadMap(truncated.string(), 30s).get();
    EXPECT_FALSE(t.status.ok());
    EXPECT_EQ(client_->LoadMap("/etc/hostname", 30s).get().status.code(), StatusCode::kDenied);
    RecognizeResult after = client_->Recognize(robot_, 1, 10s).get();
    ASSERT_TRUE(after.status.ok());
    EXPECT_EQ(after.map_version, 1u);
    // SAVE is atomic and loadable; it carries the served map.
    const fs::path saved = data_->maps_dir / "saved.map";
    ASSERT_TRUE(client_->SaveMap(saved.string(), 30s).get().status.ok());
    auto reread = LoadPlaceMap(saved.string());
    ASSERT_TRUE(reread.ok()) << reread.status().ToString();
    EXPECT_EQ(reread->places.size(), LoadPlaceMap(data_->map_a.string())->places.size());
}

}  // namespace
}  // namespace coral::testing
