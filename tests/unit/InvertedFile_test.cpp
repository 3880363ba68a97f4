// InvertedFile: exact within the probed cells, more cells when they hold too few places,
// places added later found, and serialized cells checked member by member on the way back.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "common/map/InvertedFile.hpp"
#include "common/map/SyntheticRoute.hpp"

using namespace coral;

namespace {

std::vector<float> Rows(const std::vector<Descriptor>& d) {
    std::vector<float> out;
    for (const auto& r : d) out.insert(out.end(), r.begin(), r.end());
    return out;
}

struct Fixture {
    SyntheticRouteConfig route;
    std::vector<Descriptor> db;
    std::vector<float> rows;
    InvertedFile ivf;
    explicit Fixture(size_t n, int lists = 0) {
        route.dim = 32;
        db = MakeRouteDescriptors(n, route);
        rows = Rows(db);
        InvertedFileConfig c;
        c.lists = lists;
        EXPECT_TRUE(ivf.Build(rows.data(), n, route.dim, c).ok());
    }
};

}  // namespace

TEST(InvertedFile, AllCellsProbedIsExactSearch) {
    Fixture f(3000, 40);
    ASSERT_EQ(f.ivf.lists(), 40);
    const auto queries = MakeNoisyQueries(f.db, 30, f.route);
    for (const auto& q : queries) {
        const auto hits = f.ivf.Search(q.data(), 5, 40);
        ASSERT_EQ(hits.size(), 5u);
        // Brute force over every place.
        std::vector<std::pair<float, int>> all;
        for (size_t i = 0; i < f.db.size(); ++i) {
            float d = 0;
            for (int j = 0; j < f.route.dim; ++j) d += (f.db[i][j] - q[j]) * (f.db[i][j] - q[j]);
            all.push_back({d, static_cast<int>(i)});
        }
        std::sort(all.begin(), all.end());
        for (int i = 0; i < 5; ++i) {
            EXPECT_EQ(hits[i].id, all[i].second);
            EXPECT_NEAR(hits[i].dist2, all[i].first, 1e-4f);
        }
    }
}

TEST(InvertedFile, ScansMoreCellsWhenTheProbedOnesHoldFewerThanK) {
    Fixture f(400, 100);  // about 4 places per cell
    const auto hits = f.ivf.Search(f.db[7].data(), 50, 1);
    ASSERT_EQ(hits.size(), 50u);
    EXPECT_EQ(hits[0].id, 7);
    for (size_t i = 1; i < hits.size(); ++i) EXPECT_LE(hits[i - 1].dist2, hits[i].dist2);
    EXPECT_EQ(f.ivf.Search(f.db[7].data(), 1000, 1).size(), 400u);  // k beyond the map
}

TEST(InvertedFile, AddedPlacesAreFoundWithTheNextIds) {
    Fixture f(2000);
    SyntheticRouteConfig other = f.route;
    other.seed = 99;
    const auto extra = MakeRouteDescriptors(50, other);
    const auto rows = Rows(extra);
    f.ivf.Add(rows.data(), extra.size());
    EXPECT_EQ(f.ivf.size(), 2050u);
    for (size_t i = 0; i < extra.size(); i += 7)
        EXPECT_EQ(f.ivf.Search(extra[i].data(), 1, 8).at(0).id, static_cast<int>(2000 + i));
    EXPECT_EQ(f.ivf.Search(f.db[123].data(), 1, 8).at(0).id, 123);
}

TEST(InvertedFile, SerializedCellsRoundTrip) {
    Fixture f(3000);
    const std::vector<char> bytes = f.ivf.Serialize();
    InvertedFile back;
    const auto row = [&f](size_t i) { return f.rows.data() + i * 32; };
    ASSERT_TRUE(back.Deserialize(bytes.data(), bytes.size(), row, 3000, 32).ok());
    EXPECT_EQ(back.lists(), f.ivf.lists());
    for (size_t i = 0; i < 3000; i += 97) {
        const auto a = f.ivf.Search(f.db[i].data(), 3, 8), b = back.Search(f.db[i].data(), 3, 8);
        ASSERT_EQ(a.size(), b.size());
        for (size_t j = 0; j < a.size(); ++j) EXPECT_EQ(a[j].id, b[j].id);
    }
}

TEST(InvertedFile, DamagedCellsAreRefusedWithTheReason) {
    Fixture f(500, 10);
    const std::vector<char> good = f.ivf.Serialize();
    const size_t centres = 16 + 10 * 32 * sizeof(float);  // header, then the centres
    auto refuse = [&](std::vector<char> bytes, const std::string& why, size_t n = 500) {
        InvertedFile back;
        const auto row = [&f](size_t i) { return f.rows.data() + i * 32; };
        const Status s = back.Deserialize(bytes.data(), bytes.size(), row, n, 32);
        EXPECT_FALSE(s.ok()) << why;
        EXPECT_NE(s.message().find(why), std::string::npos) << s.message();
    };
    refuse(std::vector<char>(good.begin(), good.begin() + 10), "truncated header");
    refuse(std::vector<char>(good.begin(), good.end() - 4), "bytes after the header");
    refuse(good, "built over 500", 499);
    {
        auto b = good;
        const float nan = std::numeric_limits<float>::quiet_NaN();
        std::memcpy(b.data() + 16, &nan, 4);
        refuse(b, "not finite");
    }
    uint32_t count0 = 0;
    std::memcpy(&count0, good.data() + centres, 4);
    ASSERT_GE(count0, 2u);
    {
        auto b = good;  // the first cell's second member repeats its first
        std::memcpy(b.data() + centres + 8, b.data() + centres + 4, 4);
        refuse(b, "which another cell lists too");
    }
    {
        auto b = good;
        const int bad = 500;
        std::memcpy(b.data() + centres + 4, &bad, 4);
        refuse(b, "which the map does not have");
    }
    {
        auto b = good;  // a count beyond the map
        const uint32_t big = 100000;
        std::memcpy(b.data() + centres, &big, 4);
        refuse(b, "holds more places than the map");
    }
    {
        auto b = good;
        const uint32_t zero = 0;
        std::memcpy(b.data(), &zero, 4);
        refuse(b, "0 cells");
    }
}

TEST(InvertedFile, BadConfigIsRefused) {
    std::vector<float> rows(64, 0.5f);
    InvertedFile ivf;
    InvertedFileConfig c;
    c.probes = 0;
    EXPECT_FALSE(ivf.Build(rows.data(), 2, 32, c).ok());
    EXPECT_FALSE(InvertedFile().Build(rows.data(), 0, 32, {}).ok());
    EXPECT_TRUE(InvertedFile().Build(rows.data(), 2, 32, {}).ok());
}

namespace {

// bfloat16 as defined (the float's upper 16 bits, rounded to nearest even), back as a float.
float RoundToBf16(float f) {
    uint32_t bits;
    std::memcpy(&bits, &f, 4);
    bits += 0x7fffu + ((bits >> 16) & 1u);
    bits &= 0xffff0000u;
    std::memcpy(&f, &bits, 4);
    return f;
}

}  // namespace

// bfloat16 cells (index.ivf_cells: bf16): with every cell probed, the hits are exact search over
// the rounded descriptors, at a dimension that is not a multiple of the 16-wide loop; they keep
// the format through Add and a serialized round trip, and mostly agree with fp32 cells.
TEST(InvertedFile, Bf16CellsAreExactSearchOverTheRoundedDescriptors) {
    SyntheticRouteConfig route;
    route.dim = 37;
    const auto db = MakeRouteDescriptors(1500, route);
    const auto rows = Rows(db);
    InvertedFileConfig c;
    c.lists = 20;
    InvertedFile fp32, bf16;
    ASSERT_TRUE(fp32.Build(rows.data(), db.size(), route.dim, c).ok());
    c.cells = CellFormat::kBf16;
    ASSERT_TRUE(bf16.Build(rows.data(), db.size(), route.dim, c).ok());
    EXPECT_EQ(bf16.cell_format(), CellFormat::kBf16);
    SyntheticRouteConfig other = route;
    other.seed = 5;
    const auto extra = MakeRouteDescriptors(40, other);
    const auto extra_rows = Rows(extra);
    fp32.Add(extra_rows.data(), extra.size());
    bf16.Add(extra_rows.data(), extra.size());
    std::vector<Descriptor> all = db;
    all.insert(all.end(), extra.begin(), extra.end());
    const auto all_rows = Rows(all);

    InvertedFile back;
    const std::vector<char> bytes = bf16.Serialize();
    const auto row = [&](size_t i) { return all_rows.data() + i * route.dim; };
    ASSERT_TRUE(
        back.Deserialize(bytes.data(), bytes.size(), row, all.size(), route.dim, CellFormat::kBf16)
            .ok());

    int same_top1 = 0;
    const auto queries = MakeNoisyQueries(all, 40, route);
    for (const auto& q : queries) {
        std::vector<std::pair<float, int>> exact;  // over the rounded descriptors
        for (size_t i = 0; i < all.size(); ++i) {
            float d = 0;
            for (int j = 0; j < route.dim; ++j) {
                const float e = RoundToBf16(all[i][j]) - q[j];
                d += e * e;
            }
            exact.push_back({d, static_cast<int>(i)});
        }
        std::sort(exact.begin(), exact.end());
        for (const InvertedFile* index : {&bf16, &back}) {
            const auto hits = index->Search(q.data(), 3, c.lists);
            ASSERT_EQ(hits.size(), 3u);
            for (int i = 0; i < 3; ++i) {
                EXPECT_EQ(hits[i].id, exact[i].second);
                EXPECT_NEAR(hits[i].dist2, exact[i].first, 1e-4f);
            }
        }
        same_top1 +=
            bf16.Search(q.data(), 1, c.lists)[0].id == fp32.Search(q.data(), 1, c.lists)[0].id;
    }
    EXPECT_GE(same_top1, 36) << "of 40 queries";
}
