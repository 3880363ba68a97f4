// PlaceStore: the places of a served map, shared between the versions a growing map goes
// through (common/map/PlaceStore.hpp).
#include "common/map/PlaceStore.hpp"

#include <gtest/gtest.h>

#include <filesystem>

namespace coral {
namespace {

Place PlaceNumbered(int i) {
    Place p;
    p.descriptor = {static_cast<float>(i), 1.f};
    p.frame = i;
    p.run = "r" + std::to_string(i % 3);
    return p;
}

std::vector<Place> Numbered(int first, int count) {
    std::vector<Place> out;
    for (int i = first; i < first + count; ++i) out.push_back(PlaceNumbered(i));
    return out;
}

TEST(PlaceStore, AppendedLeavesTheOriginalAsItWasAndKeepsIndices) {
    const PlaceStore base(Numbered(0, 10));
    ASSERT_EQ(base.size(), 10u);
    PlaceStore grown = base;
    std::vector<PlaceStore> versions{base};
    const int added = static_cast<int>(3 * PlaceStore::kChunkPlaces + 5);
    for (int i = 0; i < added; ++i) {
        grown = grown.Appended(PlaceNumbered(10 + i));
        versions.push_back(grown);
    }
    ASSERT_EQ(grown.size(), 10u + added);
    for (size_t i = 0; i < grown.size(); ++i) ASSERT_EQ(grown[i].frame, static_cast<int>(i));
    EXPECT_EQ(base.size(), 10u);
    for (size_t v = 0; v < versions.size(); ++v) {
        ASSERT_EQ(versions[v].size(), 10u + v);
        for (size_t i = 0; i < versions[v].size(); ++i)
            ASSERT_EQ(versions[v][i].frame, static_cast<int>(i)) << "version " << v;
    }
}

TEST(PlaceStore, VersionsShareTheirPlacesExceptTheLastChunk) {
    PlaceStore a(Numbered(0, 1000));
    PlaceStore b = a.Appended(PlaceNumbered(1000));
    EXPECT_EQ(b.SharedWith(a), 1000u);  // the base block is shared whole
    // Filling a chunk: each step copies only the chunk it appends to.
    PlaceStore c = b;
    for (size_t i = 1; i < PlaceStore::kChunkPlaces; ++i) {
        const PlaceStore next = c.Appended(PlaceNumbered(static_cast<int>(1000 + i)));
        EXPECT_EQ(next.SharedWith(c), 1000u) << "the partial chunk is copied, the base is not";
        c = next;
    }
    // A full chunk is shared from then on.
    const PlaceStore d =
        c.Appended(PlaceNumbered(1000 + static_cast<int>(PlaceStore::kChunkPlaces)));
    EXPECT_EQ(d.SharedWith(c), c.size());
}

TEST(PlaceStore, AnEmptyStoreGrowsAndCopiesOut) {
    PlaceStore s;
    EXPECT_TRUE(s.empty());
    EXPECT_TRUE(s.Copy().empty());
    for (int i = 0; i < 300; ++i) s = s.Appended(PlaceNumbered(i));
    const std::vector<Place> all = s.Copy();
    ASSERT_EQ(all.size(), 300u);
    for (int i = 0; i < 300; ++i) EXPECT_EQ(all[i].frame, i);
}

TEST(PlaceStore, SavesWhatAPlaceMapWithTheSamePlacesSaves) {
    namespace fs = std::filesystem;
    const fs::path dir =
        fs::temp_directory_path() / ("coral_placestore_" + std::to_string(::getpid()));
    fs::create_directories(dir);
    PlaceMap map;
    map.descriptor_dim = 2;
    map.model_fingerprint = "fp";
    map.places = Numbered(0, 20);
    PlaceStore store(Numbered(0, 7));
    for (int i = 7; i < 20; ++i) store = store.Appended(PlaceNumbered(i));
    ASSERT_TRUE(SavePlaceMap(map, (dir / "a.map").string()).ok());
    ASSERT_TRUE(SavePlaceMap(map, store, (dir / "b.map").string()).ok());
    auto a = LoadPlaceMap((dir / "a.map").string());
    auto b = LoadPlaceMap((dir / "b.map").string());
    ASSERT_TRUE(a.ok() && b.ok());
    ASSERT_EQ(b->places.size(), 20u);
    for (size_t i = 0; i < 20; ++i) {
        EXPECT_EQ(b->places[i].frame, a->places[i].frame);
        EXPECT_EQ(b->places[i].run, a->places[i].run);
        EXPECT_EQ(b->places[i].descriptor, a->places[i].descriptor);
    }
    // A place SavePlaceMap refuses is refused here too, and names its index.
    Place bad = PlaceNumbered(20);
    bad.descriptor = {1.f};
    const Status s = SavePlaceMap(map, store.Appended(bad), (dir / "c.map").string());
    EXPECT_FALSE(s.ok());
    EXPECT_NE(s.message().find("place 20"), std::string::npos) << s.ToString();
    EXPECT_FALSE(fs::exists(dir / "c.map"));
    fs::remove_all(dir);
}

}  // namespace
}  // namespace coral
