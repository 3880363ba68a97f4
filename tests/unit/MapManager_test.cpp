// MapManager: a LOAD whose thread cannot start leaves the manager able to load (issue 12 item 2:
// loading_ stayed set and every later LOAD was OVERLOADED), and ADD / SAVE during a LOAD are
// refused rather than lost (item 5).
#include <gtest/gtest.h>

#include <filesystem>
#include <future>
#include <system_error>

#include "server/MapManager.hpp"

namespace coral::server {
namespace {

namespace fs = std::filesystem;

PlaceMap SmallMap(int n) {
    PlaceMap map;
    map.descriptor_dim = 4;
    map.model_fingerprint = "fp";
    for (int i = 0; i < n; ++i) {
        Place p;
        p.descriptor = {float(i), 0.f, 0.f, 1.f};
        p.T_world_lidar.translation() << 10.0 * i, 0, 0;
        p.run = "line";
        p.frame = i;
        map.places.push_back(p);
    }
    return map;
}

IndexConfig Linear() {
    IndexConfig c;
    c.kind = "linear";
    return c;
}

class MapManagerTest : public ::testing::Test {
  protected:
    void SetUp() override {
        dir_ = fs::temp_directory_path() / ("coral_mapmanager_" + std::to_string(::getpid()));
        fs::create_directories(dir_);
    }
    void TearDown() override { fs::remove_all(dir_); }
    std::string Write(const std::string& name, int n) {
        const std::string path = (dir_ / name).string();
        EXPECT_TRUE(SavePlaceMap(SmallMap(n), path).ok());
        return path;
    }
    fs::path dir_;
};

TEST_F(MapManagerTest, AFailedThreadStartLeavesNoLoadRunning) {
    const std::string path = Write("a.map", 5);
    int starts = 0;
    MapManager maps(Linear(), "fp", 4, kDefaultMaxMapBytes,
                    [&](std::function<void()> body) -> std::thread {
                        if (++starts == 1)
                            throw std::system_error(
                                std::make_error_code(std::errc::resource_unavailable_try_again),
                                "no more threads");
                        return std::thread(std::move(body));
                    });
    Status first = maps.LoadAsync(path, [](const Status&) {});
    EXPECT_EQ(first.code(), StatusCode::kInternal) << first.ToString();
    EXPECT_NE(first.message().find("thread"), std::string::npos);
    EXPECT_FALSE(maps.loading());
    std::promise<Status> done;
    ASSERT_TRUE(maps.LoadAsync(path, [&](const Status& s) { done.set_value(s); }).ok());
    EXPECT_TRUE(done.get_future().get().ok());
    maps.WaitForLoad();
    ASSERT_NE(maps.Current(), nullptr);
    EXPECT_EQ(maps.Current()->places.size(), 5u);
}

TEST_F(MapManagerTest, AddAndSaveDuringALoadAreRefused) {
    const std::string big = Write("big.map", 1000);
    std::promise<void> release;
    std::shared_future<void> released = release.get_future().share();
    // The load thread waits until the test has tried ADD and SAVE, so the timing is certain.
    MapManager slow(Linear(), "fp", 4, kDefaultMaxMapBytes,
                    [released](std::function<void()> body) -> std::thread {
                        return std::thread([released, body] {
                            released.wait();
                            body();
                        });
                    });
    ASSERT_TRUE(slow.Load(Write("small2.map", 3)).ok());
    std::promise<Status> done;
    ASSERT_TRUE(slow.LoadAsync(big, [&](const Status& s) { done.set_value(s); }).ok());
    Place p;
    p.descriptor = {9.f, 9.f, 9.f, 1.f};
    auto added = slow.AddPlace(p);
    EXPECT_EQ(added.status().code(), StatusCode::kOverloaded);
    EXPECT_NE(added.status().message().find("LOAD"), std::string::npos);
    EXPECT_EQ(slow.Save((dir_ / "out.map").string()).code(), StatusCode::kOverloaded);
    EXPECT_FALSE(fs::exists(dir_ / "out.map"));
    release.set_value();
    EXPECT_TRUE(done.get_future().get().ok());
    slow.WaitForLoad();
    EXPECT_EQ(slow.Current()->places.size(), 1000u);
    auto after = slow.AddPlace(p);
    ASSERT_TRUE(after.ok()) << after.status().ToString();
    EXPECT_EQ(*after, 1000);
    EXPECT_TRUE(slow.Save((dir_ / "out.map").string()).ok());
}

// A place added to a map served by an inverted file goes into its nearest cell (the index is
// copied, not trained again); the old map keeps serving unchanged, and the new place is found.
TEST_F(MapManagerTest, AddToAnInvertedFileKeepsItsCellsAndFindsThePlace) {
    IndexConfig ivf;
    ivf.kind = "ivf";
    MapManager maps(ivf, "fp", 4, kDefaultMaxMapBytes);
    ASSERT_TRUE(maps.Load(Write("line.map", 2000)).ok());
    const auto before = maps.Current();
    ASSERT_EQ(before->index.kind(), "ivf");
    Place p;
    p.descriptor = {777.25f, 0.f, 0.f, 1.f};
    auto added = maps.AddPlace(p);
    ASSERT_TRUE(added.ok()) << added.status().ToString();
    EXPECT_EQ(*added, 2000);
    const auto after = maps.Current();
    EXPECT_EQ(after->index.kind(), "ivf");
    EXPECT_EQ(after->index.size(), 2001u);
    EXPECT_EQ(after->places.size(), 2001u);
    // The new version holds the 2000 places of the old one, not copies of them.
    EXPECT_EQ(after->places.SharedWith(before->places), 2000u);
    EXPECT_EQ(after->index.Query(p.descriptor, 1).at(0).place, 2000);
    EXPECT_EQ(after->index.Query({1500.f, 0.f, 0.f, 1.f}, 1).at(0).place, 1500);
    EXPECT_EQ(before->index.size(), 2000u);  // the map it replaced is untouched
    EXPECT_EQ(before->index.Query(p.descriptor, 1).at(0).place, 777);
    // Saved and loaded again: the index saved beside the map holds the added place.
    const std::string saved = (dir_ / "grown.map").string();
    ASSERT_TRUE(maps.Save(saved).ok());
    MapManager again(ivf, "fp", 4, kDefaultMaxMapBytes);
    ASSERT_TRUE(again.Load(saved).ok());
    EXPECT_EQ(again.Current()->index.Query(p.descriptor, 1).at(0).place, 2000);
    auto reread = LoadPlaceMap(saved);
    ASSERT_TRUE(reread.ok()) << reread.status().ToString();
    EXPECT_TRUE(PlaceIndex(ivf).Load(IndexPathFor(saved), *reread).ok());
}

TEST_F(MapManagerTest, AMapThatGrowsPlaceByPlaceSharesItsPlacesAndKeepsEveryVersion) {
    IndexConfig ivf;
    ivf.kind = "ivf";
    MapManager maps(ivf, "fp", 4, kDefaultMaxMapBytes);
    ASSERT_TRUE(maps.Load(Write("base.map", 1000)).ok());
    std::vector<std::shared_ptr<const ServedMap>> versions{maps.Current()};
    const int added = static_cast<int>(2 * PlaceStore::kChunkPlaces + 10);
    for (int i = 0; i < added; ++i) {
        Place p;
        p.descriptor = {0.f, 10.f + i, 0.f, 1.f};  // apart from the base's line
        p.frame = 1000 + i;
        auto id = maps.AddPlace(p);
        ASSERT_TRUE(id.ok()) << id.status().ToString();
        ASSERT_EQ(*id, 1000 + i);
        versions.push_back(maps.Current());
    }
    for (size_t v = 1; v < versions.size(); ++v) {
        const ServedMap& old = *versions[v - 1];
        const ServedMap& now = *versions[v];
        ASSERT_EQ(now.places.size(), old.places.size() + 1);
        // At most the last, partly filled chunk is copied.
        EXPECT_GE(now.places.SharedWith(old.places) + PlaceStore::kChunkPlaces, old.places.size())
            << "version " << v;
        EXPECT_EQ(now.places.SharedWith(versions.front()->places), 1000u);
    }
    // Every version still answers as it did: its own last place, and no later one.
    for (size_t v = 0; v < versions.size(); v += 97) {
        const ServedMap& m = *versions[v];
        EXPECT_EQ(m.places.size(), 1000u + v);
        EXPECT_EQ(m.index.size(), 1000u + v);
        if (v > 0) {
            const int last = static_cast<int>(1000 + v - 1);
            EXPECT_EQ(m.places[last].frame, last);
            EXPECT_EQ(m.index.Query({0.f, 10.f + (v - 1), 0.f, 1.f}, 1).at(0).place, last);
            EXPECT_EQ(m.index.Query({0.f, 10.f + added, 0.f, 1.f}, 1).at(0).place, last)
                << "version " << v << " found a place added after it";
        }
    }
    // SAVE writes all of them in order.
    const std::string saved = (dir_ / "grown.map").string();
    ASSERT_TRUE(maps.Save(saved).ok());
    auto reread = LoadPlaceMap(saved);
    ASSERT_TRUE(reread.ok()) << reread.status().ToString();
    ASSERT_EQ(reread->places.size(), 1000u + added);
    for (size_t i = 0; i < reread->places.size(); i += 37)
        EXPECT_EQ(reread->places[i].descriptor, maps.Current()->places[i].descriptor) << i;
}

}  // namespace
}  // namespace coral::server
