#pragma once
// The places of a served map as an immutable sequence that versions share. A map loaded from a
// file is one shared block; every place added after it (MAP_ADD_CURRENT) goes into small shared
// chunks, so the version with one more place copies at most one chunk and the chunk pointers,
// not the million places before it (a copy of a 1M-place map was about 3 GB and seconds).
// Place i stays at index i in every later version. Reading is safe from several threads; a
// store is never changed after it is made (Appended returns a new one).
#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "common/core/Status.hpp"
#include "common/map/PlaceMap.hpp"

namespace coral {

class PlaceStore {
  public:
    // Places appended after the base go into chunks of this many.
    static constexpr size_t kChunkPlaces = 256;

    PlaceStore() = default;
    explicit PlaceStore(std::vector<Place> base);

    size_t size() const { return size_; }
    bool empty() const { return size_ == 0; }
    // Place i (0 <= i < size()).
    const Place& operator[](size_t i) const;

    // This store with `place` at index size(); this store is unchanged and shares all its
    // places with the result except the last, not yet full chunk, which is copied.
    PlaceStore Appended(Place place) const;
    // The places one after another (what SAVE writes, or a tool that wants a PlaceMap).
    std::vector<Place> Copy() const;
    // How many places this store shares with `other` (the same objects in memory), for tests.
    size_t SharedWith(const PlaceStore& other) const;

  private:
    using Block = std::vector<Place>;
    std::shared_ptr<const Block> base_;
    std::vector<std::shared_ptr<const Block>> chunks_;  // all full but the last
    size_t size_ = 0;
};

// Writes `info` and `places` as SavePlaceMap writes a PlaceMap (the same checks, atomically),
// without copying the places into one.
Status SavePlaceMap(const PlaceMapInfo& info, const PlaceStore& places, const std::string& path);

}  // namespace coral
