#pragma once
// Polls `pred` every 10 ms until it holds or `timeout` passes; returns its last value. For
// waits on DDS discovery and delivery in tests.
#include <chrono>
#include <thread>

namespace coral::testing {

template <typename Pred>
bool WaitUntil(Pred pred, std::chrono::milliseconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
        if (pred()) return true;
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return pred();
}

}  // namespace coral::testing
