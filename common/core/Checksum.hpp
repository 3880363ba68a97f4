#pragma once
// CRC-32C (Castagnoli), software slicing-by-8: the checksum of map and index files (and any
// other file format that wants one).
#include <cstddef>
#include <cstdint>

namespace coral {

// Continues a running CRC: crc = Crc32c(data, size, crc). Start with 0.
uint32_t Crc32c(const void* data, size_t size, uint32_t crc = 0);

}  // namespace coral
