#include "common/map/PlaceStore.hpp"

#include <utility>

namespace coral {

PlaceStore::PlaceStore(std::vector<Place> base)
    : base_(std::make_shared<const Block>(std::move(base))), size_(base_->size()) {}

const Place& PlaceStore::operator[](size_t i) const {
    const size_t in_base = base_ ? base_->size() : 0;
    if (i < in_base) return (*base_)[i];
    const size_t j = i - in_base;
    return (*chunks_[j / kChunkPlaces])[j % kChunkPlaces];
}

PlaceStore PlaceStore::Appended(Place place) const {
    PlaceStore next = *this;  // shares the base and every chunk
    auto chunk = std::make_shared<Block>();
    chunk->reserve(kChunkPlaces);
    if (next.chunks_.empty() || next.chunks_.back()->size() == kChunkPlaces) {
        next.chunks_.push_back(nullptr);
    } else {
        // The last chunk is shared with this store: the new version gets its own copy of it.
        const Block& last = *next.chunks_.back();
        chunk->insert(chunk->end(), last.begin(), last.end());
    }
    chunk->push_back(std::move(place));
    next.chunks_.back() = std::move(chunk);
    ++next.size_;
    return next;
}

std::vector<Place> PlaceStore::Copy() const {
    std::vector<Place> out;
    out.reserve(size_);
    for (size_t i = 0; i < size_; ++i) out.push_back((*this)[i]);
    return out;
}

size_t PlaceStore::SharedWith(const PlaceStore& other) const {
    size_t shared = 0;
    for (size_t i = 0; i < size_ && i < other.size_; ++i) shared += &(*this)[i] == &other[i];
    return shared;
}

Status SavePlaceMap(const PlaceMapInfo& info, const PlaceStore& places, const std::string& path) {
    return SavePlaceMap(
        info, places.size(), [&](size_t i) -> const Place& { return places[i]; }, path);
}

}  // namespace coral
