#include "common/core/Checksum.hpp"

#include <array>
#include <cstring>

namespace coral {
namespace {

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "the slicing tables assume little-endian");

using Tables = std::array<std::array<uint32_t, 256>, 8>;

Tables MakeTables() {
    constexpr uint32_t kPoly = 0x82F63B78u;  // CRC-32C, reflected
    Tables t{};
    for (uint32_t i = 0; i < 256; ++i) {
        uint32_t c = i;
        for (int k = 0; k < 8; ++k) c = (c & 1u) ? (c >> 1) ^ kPoly : c >> 1;
        t[0][i] = c;
    }
    for (uint32_t i = 0; i < 256; ++i)
        for (int s = 1; s < 8; ++s) t[s][i] = (t[s - 1][i] >> 8) ^ t[0][t[s - 1][i] & 0xFFu];
    return t;
}

const Tables& T() {
    static const Tables tables = MakeTables();
    return tables;
}

#if defined(__x86_64__)
// The SSE4.2 crc32 instruction computes the same CRC-32C (same reflected polynomial, no
// inversions of its own) at 8 bytes per instruction: about 4x the tables' rate, which is what a
// multi-gigabyte map file needs to load in seconds.
__attribute__((target("sse4.2"))) uint32_t Crc32cHardware(const unsigned char* p, size_t size,
                                                          uint32_t crc) {
    uint64_t c = crc;
    for (; size >= 8; p += 8, size -= 8) {
        uint64_t v;
        std::memcpy(&v, p, 8);
        c = __builtin_ia32_crc32di(c, v);
    }
    auto c32 = static_cast<uint32_t>(c);
    while (size--) c32 = __builtin_ia32_crc32qi(c32, *p++);
    return c32;
}

bool HasCrcInstruction() {
    static const bool has = __builtin_cpu_supports("sse4.2");
    return has;
}
#endif

}  // namespace

uint32_t Crc32c(const void* data, size_t size, uint32_t crc) {
#if defined(__x86_64__)
    if (HasCrcInstruction())
        return ~Crc32cHardware(static_cast<const unsigned char*>(data), size, ~crc);
#endif
    return Crc32cTables(data, size, crc);
}

uint32_t Crc32cTables(const void* data, size_t size, uint32_t crc) {
    const auto* p = static_cast<const unsigned char*>(data);
    const Tables& t = T();
    crc = ~crc;
    while (size >= 8) {
        uint32_t lo, hi;
        std::memcpy(&lo, p, 4);
        std::memcpy(&hi, p + 4, 4);
        lo ^= crc;  // little-endian hosts only (asserted above)
        crc = t[7][lo & 0xFF] ^ t[6][(lo >> 8) & 0xFF] ^ t[5][(lo >> 16) & 0xFF] ^ t[4][lo >> 24] ^
              t[3][hi & 0xFF] ^ t[2][(hi >> 8) & 0xFF] ^ t[1][(hi >> 16) & 0xFF] ^ t[0][hi >> 24];
        p += 8;
        size -= 8;
    }
    while (size--) crc = (crc >> 8) ^ t[0][(crc ^ *p++) & 0xFFu];
    return ~crc;
}

}  // namespace coral
