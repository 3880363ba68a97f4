#pragma once
// One-line progress bar on stderr for long `coral` jobs: label, bar, count, rate and ETA.
// Redraws at most every 0.2 s; without a terminal it prints only the final line.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <string>

namespace coral::tools {

class ProgressBar {
  public:
    ProgressBar(std::string label, long total, std::string unit)
        : label_(std::move(label)), unit_(std::move(unit)), total_(total), tty_(::isatty(2)) {}

    void Set(long done) {
        done_ = done;
        const auto now = Clock::now();
        if (tty_ && now - last_ > std::chrono::milliseconds(200)) {
            last_ = now;
            Draw("", '\r');
        }
    }
    void Finish(const std::string& tail) {
        done_ = total_;
        Draw(tail, tty_ ? '\r' : '\0');
        std::fputc('\n', stderr);
    }

  private:
    using Clock = std::chrono::steady_clock;
    void Draw(const std::string& tail, char start) const {
        const double s = std::chrono::duration<double>(Clock::now() - start_).count();
        const double frac = total_ > 0 ? double(done_) / total_ : 1.0;
        const int filled = static_cast<int>(frac * 30);
        const double rate = s > 0 ? done_ / s : 0;
        const double eta = rate > 0 ? (total_ - done_) / rate : 0;
        if (start) std::fputc(start, stderr);
        std::fprintf(stderr, "%s [%-30s] %3d%% %ld/%ld %s  %.1f %s/s  %.0f s, ETA %.0f s  %s\033[K",
                     label_.c_str(), std::string(filled, '#').c_str(), static_cast<int>(frac * 100),
                     done_, total_, unit_.c_str(), rate, unit_.c_str(), s, eta, tail.c_str());
        std::fflush(stderr);
    }

    std::string label_, unit_;
    long total_ = 0, done_ = 0;
    bool tty_ = false;
    Clock::time_point start_ = Clock::now(), last_{};
};

}  // namespace coral::tools
