// LatencyWindow: percentiles over the window, bounded memory whatever the rate (issue 12
// item 6: every reply used to add a sample that Summary copied and sorted under the lock).
#include <gtest/gtest.h>

#include "server/LatencyWindow.hpp"

namespace coral::server {
namespace {

using namespace std::chrono_literals;

TEST(LatencyWindow, PercentilesOfTheSamplesInTheWindow) {
    LatencyWindow w(60.0, 4096);
    const auto t0 = LatencyClock::now();
    for (int i = 1; i <= 100; ++i) w.Add(static_cast<float>(i), t0);
    const LatencySummary s = w.Summary(t0 + 1s);
    EXPECT_EQ(s.count, 100u);
    EXPECT_FLOAT_EQ(s.p50_ms, 50.f);
    EXPECT_FLOAT_EQ(s.p90_ms, 90.f);
    EXPECT_FLOAT_EQ(s.p99_ms, 99.f);
    EXPECT_FLOAT_EQ(s.max_ms, 100.f);
    const LatencySummary later = w.Summary(t0 + 61s);  // all outside the window
    EXPECT_EQ(later.count, 0u);
    EXPECT_FLOAT_EQ(later.max_ms, 0.f);
}

TEST(LatencyWindow, FiveMillionSamplesStayBounded) {
    LatencyWindow w(60.0, 4096);
    const auto t0 = LatencyClock::now();
    // 5e6 samples within 50 s: 1 ms each for the first 4e6, then the newest 1e6 at 7 ms.
    for (int i = 0; i < 5000000; ++i) {
        const auto at = t0 + std::chrono::microseconds(i * 10);
        w.Add(i < 4000000 ? 1.f : 7.f, at);
    }
    EXPECT_EQ(w.stored(), 4096u);
    const LatencySummary s = w.Summary(t0 + 50s);
    EXPECT_EQ(s.count, 5000000u);    // counted exactly, kept bounded
    EXPECT_FLOAT_EQ(s.p50_ms, 7.f);  // the newest samples decide the percentiles
    EXPECT_FLOAT_EQ(s.max_ms, 7.f);
}

TEST(LatencyWindow, OldSecondsLeaveTheCount) {
    LatencyWindow w(10.0, 16);
    const auto t0 = LatencyClock::now();
    for (int i = 0; i < 30; ++i) w.Add(1.f, t0 + std::chrono::seconds(i));
    const LatencySummary s = w.Summary(t0 + 29s);
    EXPECT_GE(s.count, 10u);
    EXPECT_LE(s.count, 11u);
}

}  // namespace
}  // namespace coral::server
