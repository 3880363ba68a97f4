// Map files through LoadPlaceMap, twice per input: the bytes as they are (header, size and
// checksum checks), then with the header's file size and the CRC-32C repaired so that mutations
// reach the place records. A map that loads must save and load again unchanged in size.
#include <vector>

#include "common/core/Checksum.hpp"
#include "common/map/PlaceMap.hpp"
#include "tests/fuzz/FuzzSupport.hpp"

namespace {

constexpr size_t kFileSizeOffset = 32;  // FixedHeader::file_size (docs/map.md)
constexpr size_t kFixedHeaderBytes = 40;

void LoadAndRoundTrip(const coral::fuzz::ScratchFile& file, const std::vector<uint8_t>& bytes) {
    using namespace coral;
    static const fuzz::ScratchFile saved("saved.map");
    const Result<PlaceMap> map = LoadPlaceMap(file.Write(bytes.data(), bytes.size()), 0);
    if (!map.ok()) return;
    fuzz::Expect(SavePlaceMap(*map, saved.path()).ok(), "a loaded map does not save");
    const Result<PlaceMap> again = LoadPlaceMap(saved.path(), 0);
    fuzz::Expect(again.ok(), "a saved map does not load");
    fuzz::Expect(again->places.size() == map->places.size(), "a map lost places on saving");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    static const coral::fuzz::ScratchFile file("input.map");
    std::vector<uint8_t> bytes(data, data + size);
    LoadAndRoundTrip(file, bytes);
    if (size < kFixedHeaderBytes + 4) return 0;
    const uint64_t file_size = size;
    std::memcpy(bytes.data() + kFileSizeOffset, &file_size, sizeof(file_size));
    const uint32_t crc = coral::Crc32c(bytes.data(), size - 4);
    std::memcpy(bytes.data() + size - 4, &crc, sizeof(crc));
    LoadAndRoundTrip(file, bytes);
    return 0;
}
