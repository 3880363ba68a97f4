#pragma once
// bfloat16 widened to float: its 16 bits are the float's upper half, so the conversion is exact
// (and vectorises where the compiler sees a loop of it).
#include <cstdint>
#include <cstring>

namespace coral {

inline float Bf16ToFloat(uint16_t bits) {
    const uint32_t word = static_cast<uint32_t>(bits) << 16;
    float v;
    std::memcpy(&v, &word, sizeof v);
    return v;
}

}  // namespace coral
