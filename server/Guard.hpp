#pragma once
// The last-resort guard of every server thread body and callback: an exception that escapes a
// task is logged (with `what`) and swallowed, so one bad message or file never ends the process
// (an escaped exception in a std::thread calls std::terminate). Validation is the first line of
// defence; this is the second.
#include <spdlog/spdlog.h>

#include <exception>
#include <utility>

namespace coral::server {

// Runs fn(); false (after logging) when it threw.
template <typename Fn>
bool RunGuarded(const char* what, Fn&& fn) noexcept {
    try {
        std::forward<Fn>(fn)();
        return true;
    } catch (const std::exception& e) {
        try {
            spdlog::error("{} failed with an exception (server keeps serving): {}", what, e.what());
        } catch (...) {
        }
    } catch (...) {
        try {
            spdlog::error("{} failed with a non-standard exception (server keeps serving)", what);
        } catch (...) {
        }
    }
    return false;
}

// Returns fn()'s value, or `fallback` (after logging) when it threw.
template <typename Fn, typename T>
T RunGuardedResult(Fn&& fn, T fallback) noexcept {
    T out = fallback;
    RunGuarded("a check", [&] { out = std::forward<Fn>(fn)(); });
    return out;
}

}  // namespace coral::server
