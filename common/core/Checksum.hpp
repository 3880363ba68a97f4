#pragma once
// CRC-32C (Castagnoli): the checksum of map and index files (and any other file format that
// wants one). The SSE4.2 crc32 instruction where the CPU has it, software slicing-by-8 otherwise.
#include <cstddef>
#include <cstdint>

namespace coral {

// Continues a running CRC: crc = Crc32c(data, size, crc). Start with 0.
uint32_t Crc32c(const void* data, size_t size, uint32_t crc = 0);
// The same CRC by the tables alone (what a CPU without SSE4.2 runs; tests compare the two).
uint32_t Crc32cTables(const void* data, size_t size, uint32_t crc = 0);

}  // namespace coral
