#pragma once
// floor() as an integer without a library call. Built for baseline x86-64 (SSE2), std::floor is
// a call into libm (rounding instructions came with SSE4.1), and the samplers of the elevation
// map and of registration floor two coordinates per sample, millions of times per query.
// Equal to static_cast<I>(std::floor(x)) wherever that is defined (x within I's range).
namespace coral {

template <typename I = int>
inline I FloorTo(double x) {
    const I i = static_cast<I>(x);  // truncates towards zero
    return i - static_cast<I>(x < static_cast<double>(i));
}

}  // namespace coral
