// FloorTo (common/core/FastFloor.hpp) against std::floor: integers, halves, values just beside
// integers, negatives and the extremes of the samplers' coordinates.
#include "common/core/FastFloor.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

namespace coral {
namespace {

TEST(FastFloor, EqualsStdFloorCast) {
    std::vector<double> xs = {0.0,       -0.0,       1.0,          -1.0,         0.5,
                              -0.5,      2.999999,   -2.999999,    1e-300,       -1e-300,
                              123456.75, -123456.75, 2147483646.5, -2147483647.5};
    for (double k = -5; k <= 5; k += 1) {
        xs.push_back(std::nextafter(k, -1e9));
        xs.push_back(std::nextafter(k, 1e9));
    }
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(-1e6, 1e6);
    for (int i = 0; i < 10000; ++i) xs.push_back(u(rng));
    for (double x : xs) {
        EXPECT_EQ(FloorTo(x), static_cast<int>(std::floor(x))) << x;
        EXPECT_EQ(FloorTo<long>(x * 1e6), static_cast<long>(std::floor(x * 1e6))) << x;
    }
}

}  // namespace
}  // namespace coral
