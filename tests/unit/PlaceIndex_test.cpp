// PlaceIndex: exact search against brute force, FLANN agreement on a 100k route-like map,
// saved indexes loaded without rebuilding and rejected when they do not match the map or are
// larger than the size cap (then rebuilt).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <thread>

#include "common/map/PlaceIndex.hpp"
#include "common/map/SyntheticRoute.hpp"

namespace fs = std::filesystem;
using namespace coral;

namespace {

// A kind, or "ivf-bf16": the inverted file with bfloat16 cells.
IndexConfig Kind(const std::string& kind) {
    IndexConfig c;
    c.kind = kind == "ivf-bf16" ? "ivf" : kind;
    if (kind == "ivf-bf16") c.ivf_cells = "bf16";
    return c;
}

std::vector<std::pair<float, int>> BruteForce(const std::vector<Descriptor>& db,
                                              const Descriptor& q) {
    std::vector<std::pair<float, int>> d;
    for (size_t i = 0; i < db.size(); ++i) {
        double s = 0;
        for (size_t j = 0; j < q.size(); ++j) s += double(db[i][j] - q[j]) * (db[i][j] - q[j]);
        d.push_back({static_cast<float>(std::sqrt(s)), static_cast<int>(i)});
    }
    std::sort(d.begin(), d.end());
    return d;
}

class TempDir {
  public:
    TempDir() : path_(fs::temp_directory_path() / ("coral_index_" + std::to_string(::getpid()))) {
        fs::create_directories(path_);
    }
    ~TempDir() { fs::remove_all(path_); }
    std::string File(const std::string& name) const { return (path_ / name).string(); }

  private:
    fs::path path_;
};

TEST(PlaceIndex, LinearMatchesBruteForceTopK) {
    SyntheticRouteConfig route;
    route.dim = 64;
    const auto db = MakeRouteDescriptors(500, route);
    const auto queries = MakeNoisyQueries(db, 20, route);
    PlaceIndex index(Kind("linear"));
    ASSERT_TRUE(index.Build(db, 64).ok());
    EXPECT_EQ(index.kind(), "linear");
    const auto batch = index.QueryBatch(queries, 7);
    for (size_t q = 0; q < queries.size(); ++q) {
        const auto truth = BruteForce(db, queries[q]);
        const auto got = index.Query(queries[q], 7);
        ASSERT_EQ(got.size(), 7u);
        for (int i = 0; i < 7; ++i) {
            EXPECT_EQ(got[i].place, truth[i].second);
            EXPECT_NEAR(got[i].distance, truth[i].first, 1e-3);
            EXPECT_EQ(batch[q][i].place, got[i].place);
        }
    }
}

TEST(PlaceIndex, ClipsKAndRejectsWrongQueryLength) {
    PlaceIndex index(Kind("auto"));
    ASSERT_TRUE(index.Build({{1, 0}, {0, 1}, {1, 1}}, 2).ok());
    EXPECT_EQ(index.Query({1, 0}, 10).size(), 3u);
    EXPECT_EQ(index.Query({1, 0}, 1)[0].place, 0);
    EXPECT_TRUE(index.Query({1, 0, 0}, 1).empty());
    EXPECT_FALSE(index.Build({{1, 0}, {0}}, 2).ok());
    PlaceIndex bad(Kind("octree"));
    EXPECT_FALSE(bad.Build(MakeRouteDescriptors(100, {}), 256).ok());
}

TEST(PlaceIndex, AddRebuildsOverAllPlaces) {
    SyntheticRouteConfig route;
    route.dim = 32;
    auto db = MakeRouteDescriptors(2000, route);
    const std::vector<Descriptor> first(db.begin(), db.begin() + 1000);
    const std::vector<Descriptor> second(db.begin() + 1000, db.end());
    for (const char* kind : {"linear", "ivf", "kmeans"}) {
        PlaceIndex index(Kind(kind));
        ASSERT_TRUE(index.Build(first, 32).ok());
        ASSERT_TRUE(index.Add(second).ok());
        EXPECT_EQ(index.size(), 2000u);
        EXPECT_EQ(index.kind(), kind);
        EXPECT_EQ(index.Query(db[1500], 1).at(0).place, 1500) << kind;
        EXPECT_EQ(index.Query(db[10], 1).at(0).place, 10) << kind;
    }
}

TEST(PlaceIndex, AutoPicksTheInvertedFileForLargeMaps) {
    IndexConfig c;
    c.auto_flann_min_places = 1000;
    PlaceIndex small(c), large(c);
    ASSERT_TRUE(small.Build(MakeRouteDescriptors(999, {}), 256).ok());
    ASSERT_TRUE(large.Build(MakeRouteDescriptors(1000, {}), 256).ok());
    EXPECT_EQ(small.kind(), "linear");
    EXPECT_EQ(large.kind(), "ivf");
}

// The acceptance test of the issue: >= 99% top-1 agreement with exact search at 100k places,
// for the default configuration the server uses on large maps (auto -> the inverted file) and
// for FLANN's k-means tree.
TEST(PlaceIndex, ApproximateIndexesAgreeWithExactOn100kRouteMap) {
    SyntheticRouteConfig route;
    const auto db = MakeRouteDescriptors(100000, route);
    const auto queries = MakeNoisyQueries(db, 1000, route);
    PlaceIndex exact(Kind("linear"));
    ASSERT_TRUE(exact.Build(db, 256).ok());
    const auto truth = exact.QueryBatch(queries, 1);
    for (const char* kind : {"auto", "kmeans"}) {
        PlaceIndex approx(Kind(kind));
        ASSERT_TRUE(approx.Build(db, 256).ok());
        ASSERT_EQ(approx.kind(), std::string(kind) == "auto" ? "ivf" : kind);
        int agree = 0;
        for (size_t q = 0; q < queries.size(); ++q) {
            const auto m = approx.Query(queries[q], 1);
            agree += !m.empty() && m[0].place == truth[q][0].place;
        }
        std::printf("%s top-1 agrees with exact search on %d of 1000 queries\n",
                    approx.kind().c_str(), agree);
        EXPECT_GE(agree, 990) << approx.kind() << ": " << agree << " of 1000 agree";
    }
}

TEST(PlaceIndex, ConcurrentQueriesMatchSequentialOnes) {
    SyntheticRouteConfig route;
    route.dim = 64;
    const auto db = MakeRouteDescriptors(4000, route);
    const auto queries = MakeNoisyQueries(db, 200, route);
    for (const char* kind : {"linear", "ivf", "kmeans", "kdtree"}) {
        PlaceIndex index(Kind(kind));
        ASSERT_TRUE(index.Build(db, 64).ok());
        std::vector<std::vector<Match>> expected;
        for (const auto& q : queries) expected.push_back(index.Query(q, 3));
        std::vector<std::vector<std::vector<Match>>> got(
            4, std::vector<std::vector<Match>>(queries.size()));
        std::vector<std::thread> threads;
        for (int t = 0; t < 4; ++t)
            threads.emplace_back([&, t] {
                for (size_t q = 0; q < queries.size(); ++q) got[t][q] = index.Query(queries[q], 3);
            });
        for (auto& th : threads) th.join();
        for (int t = 0; t < 4; ++t)
            for (size_t q = 0; q < queries.size(); ++q) {
                ASSERT_EQ(got[t][q].size(), expected[q].size()) << kind;
                for (size_t i = 0; i < expected[q].size(); ++i)
                    EXPECT_EQ(got[t][q][i].place, expected[q][i].place) << kind;
            }
    }
}

class SavedIndex : public ::testing::TestWithParam<std::string> {};

TEST_P(SavedIndex, LoadsWithoutRebuildAndRejectsOtherDescriptors) {
    TempDir dir;
    SyntheticRouteConfig route;
    route.dim = 64;
    const auto db = MakeRouteDescriptors(5000, route);
    const auto queries = MakeNoisyQueries(db, 50, route);
    PlaceIndex built(Kind(GetParam()));
    ASSERT_TRUE(built.Build(db, 64).ok());
    const std::string file = dir.File("a.index");
    ASSERT_TRUE(built.Save(file).ok());

    PlaceIndex loaded(Kind(GetParam()));
    const Status s = loaded.Load(file, db, 64);
    ASSERT_TRUE(s.ok()) << s.ToString();
    EXPECT_EQ(loaded.kind(), Kind(GetParam()).kind);
    for (const auto& q : queries) {
        const auto a = built.Query(q, 5), b = loaded.Query(q, 5);
        ASSERT_EQ(a.size(), b.size());
        for (size_t i = 0; i < a.size(); ++i) {
            EXPECT_EQ(a[i].place, b[i].place);
            EXPECT_EQ(a[i].distance, b[i].distance);  // bf16 cells loaded as bf16 again
        }
    }

    auto other = db;
    other[42][3] += 0.5f;  // one changed place: the saved index no longer fits
    const Status mismatch = PlaceIndex(Kind(GetParam())).Load(file, other, 64);
    ASSERT_FALSE(mismatch.ok());
    EXPECT_NE(mismatch.message().find("other descriptors"), std::string::npos)
        << mismatch.message();

    std::vector<char> bytes;
    {
        std::ifstream in(file, std::ios::binary);
        bytes.assign(std::istreambuf_iterator<char>(in), {});
    }
    bytes[bytes.size() / 2] ^= 1;
    {
        std::ofstream out(file, std::ios::binary | std::ios::trunc);
        out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    }
    const Status corrupt = PlaceIndex(Kind(GetParam())).Load(file, db, 64);
    ASSERT_FALSE(corrupt.ok());
    EXPECT_NE(corrupt.message().find("checksum"), std::string::npos) << corrupt.message();
}

INSTANTIATE_TEST_SUITE_P(Kinds, SavedIndex,
                         ::testing::Values("ivf", "ivf-bf16", "kmeans", "kdtree"),
                         [](const auto& info) {
                             std::string name = info.param;
                             std::replace(name.begin(), name.end(), '-', '_');
                             return name;
                         });

TEST(PlaceIndex, LoadOrBuildSavesBesideTheMapAndReusesIt) {
    TempDir dir;
    PlaceMap map;
    map.descriptor_dim = 64;
    SyntheticRouteConfig route;
    route.dim = 64;
    for (auto& d : MakeRouteDescriptors(3000, route))
        map.places.push_back({d, {}, "r", 0, 0, "sun", {}});
    const std::string map_path = dir.File("ref.map");
    IndexConfig c;
    c.auto_flann_min_places = 1000;
    auto first = LoadOrBuildIndex(map, map_path, c, true);
    ASSERT_TRUE(first.ok()) << first.status().ToString();
    EXPECT_EQ(first->kind(), "ivf");
    ASSERT_TRUE(fs::exists(IndexPathFor(map_path)));
    const auto stamp = fs::last_write_time(IndexPathFor(map_path));
    auto second = LoadOrBuildIndex(map, map_path, c, true);
    ASSERT_TRUE(second.ok());
    EXPECT_EQ(fs::last_write_time(IndexPathFor(map_path)), stamp);  // loaded, not rebuilt
    EXPECT_EQ(second->Query(map.places[123].descriptor, 1).at(0).place, 123);

    map.places[5].descriptor[0] += 1.f;  // map changed: the stale index is replaced
    auto third = LoadOrBuildIndex(map, map_path, c, true);
    ASSERT_TRUE(third.ok());
    EXPECT_TRUE(PlaceIndex(c).Load(IndexPathFor(map_path), map).ok());
}

PlaceMap RouteMap(size_t count, int dim) {
    PlaceMap map;
    map.descriptor_dim = dim;
    SyntheticRouteConfig route;
    route.dim = dim;
    for (auto& d : MakeRouteDescriptors(count, route))
        map.places.push_back({d, {}, "r", 0, 0, "sun", {}});
    return map;
}

TEST(PlaceIndex, IndexFileOverTheCapIsRefusedAndLoadOrBuildRebuilds) {
    TempDir dir;
    const PlaceMap map = RouteMap(2000, 16);
    const std::string map_path = dir.File("ref.map");
    const std::string index_path = IndexPathFor(map_path);
    const IndexConfig c = Kind("kmeans");
    ASSERT_TRUE(LoadOrBuildIndex(map, map_path, c, true).ok());
    const uint64_t size = fs::file_size(index_path);

    const Status s = PlaceIndex(c).Load(index_path, map, size - 1);
    ASSERT_FALSE(s.ok());
    EXPECT_EQ(s.code(), StatusCode::kBadInput);
    EXPECT_NE(s.message().find(index_path), std::string::npos) << s.message();
    EXPECT_NE(s.message().find(std::to_string(size) + " bytes"), std::string::npos) << s.message();
    EXPECT_NE(s.message().find("exceeds the limit of " + std::to_string(size - 1) + " bytes"),
              std::string::npos)
        << s.message();
    EXPECT_TRUE(PlaceIndex(c).Load(index_path, map, size).ok());

    auto rebuilt = LoadOrBuildIndex(map, map_path, c, false, size - 1);
    ASSERT_TRUE(rebuilt.ok()) << rebuilt.status().ToString();
    EXPECT_EQ(rebuilt->kind(), "kmeans");
    EXPECT_EQ(rebuilt->Query(map.places[77].descriptor, 1).at(0).place, 77);
}

// A sparse 1 TB index file with a valid header is refused by the default cap after reading only
// the header (the old loader allocated its size); LoadOrBuildIndex builds instead.
TEST(PlaceIndex, SparseTerabyteIndexFileIsRefusedWithoutAllocatingIt) {
    TempDir dir;
    const PlaceMap map = RouteMap(500, 16);
    const std::string map_path = dir.File("ref.map");
    const std::string index_path = IndexPathFor(map_path);
    constexpr uint64_t kTerabyte = 1ull << 40;
    char header[40] = {};
    std::memcpy(header, "CORALIDX", 8);
    const uint32_t fields[4] = {1, 1, 16, 0};  // version, kind k-means, dim, descriptors CRC
    const uint64_t count = map.places.size(), blob = kTerabyte - sizeof(header) - 4;
    std::memcpy(header + 8, fields, sizeof(fields));
    std::memcpy(header + 24, &count, 8);
    std::memcpy(header + 32, &blob, 8);
    const int fd = ::open(index_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ASSERT_GE(fd, 0);
    const bool sparse = ::ftruncate(fd, static_cast<off_t>(kTerabyte)) == 0 &&
                        ::pwrite(fd, header, sizeof(header), 0) == sizeof(header);
    ::close(fd);
    if (!sparse) GTEST_SKIP() << "this filesystem refuses a 1 TB sparse file";

    const Status s = PlaceIndex(Kind("kmeans")).Load(index_path, map);
    ASSERT_FALSE(s.ok());
    EXPECT_EQ(s.code(), StatusCode::kBadInput);
    EXPECT_NE(s.message().find(std::to_string(kTerabyte)), std::string::npos) << s.message();
    EXPECT_NE(s.message().find("exceeds the limit"), std::string::npos) << s.message();

    auto built = LoadOrBuildIndex(map, map_path, Kind("kmeans"), false);
    ASSERT_TRUE(built.ok()) << built.status().ToString();
    EXPECT_EQ(built->kind(), "kmeans");
}

}  // namespace
