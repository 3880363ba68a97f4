// CRC-32C: the published check value, continuation, and the SSE4.2 path against the tables at
// every length and alignment.
#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <vector>

#include "common/core/Checksum.hpp"

using namespace coral;

TEST(Checksum, CheckValueOfTheStandard) {
    // CRC-32C of "123456789" (RFC 3720, appendix B.4 lists the polynomial; the check value is
    // the catalogue's "CRC-32/ISCSI").
    const char* s = "123456789";
    EXPECT_EQ(Crc32c(s, 9), 0xE3069283u);
    EXPECT_EQ(Crc32cTables(s, 9), 0xE3069283u);
    EXPECT_EQ(Crc32c(s, 0), 0u);
}

TEST(Checksum, InstructionAndTablesAgreeAtEveryLengthAndOffset) {
    std::mt19937 rng(7);
    std::vector<unsigned char> bytes(4096 + 16);
    for (auto& b : bytes) b = static_cast<unsigned char>(rng());
    for (size_t offset = 0; offset < 8; ++offset)
        for (size_t len = 0; len < 300; ++len)
            ASSERT_EQ(Crc32c(bytes.data() + offset, len), Crc32cTables(bytes.data() + offset, len))
                << "offset " << offset << " length " << len;
    EXPECT_EQ(Crc32c(bytes.data(), 4096), Crc32cTables(bytes.data(), 4096));
}

TEST(Checksum, ContinuingARunningCrcEqualsOneCall) {
    std::vector<unsigned char> bytes(10007);
    for (size_t i = 0; i < bytes.size(); ++i) bytes[i] = static_cast<unsigned char>(i * 31 + 7);
    const uint32_t whole = Crc32c(bytes.data(), bytes.size());
    for (size_t cut : {size_t(1), size_t(7), size_t(4096), size_t(10006)}) {
        const uint32_t first = Crc32c(bytes.data(), cut);
        EXPECT_EQ(Crc32c(bytes.data() + cut, bytes.size() - cut, first), whole) << cut;
        EXPECT_EQ(Crc32cTables(bytes.data() + cut, bytes.size() - cut, first), whole) << cut;
    }
}
