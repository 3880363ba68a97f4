#include "common/core/ProgressBar.hpp"

#include <unistd.h>

#include <algorithm>
#include <cstdio>

namespace coral {

ProgressBar::ProgressBar(std::string label, long total, std::string unit)
    : label_(std::move(label)),
      unit_(std::move(unit)),
      total_(total > 0 ? total : 1),
      tty_(::isatty(2)),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_) {}

double ProgressBar::elapsed_s() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

void ProgressBar::Set(long done, const std::string& tail) {
    done_ = std::min(done, total_);
    Draw(tail, false);
}

void ProgressBar::Finish(const std::string& tail, bool keep_count) {
    if (!keep_count) done_ = total_;
    Draw(tail, true);
    if (tty_) std::fputc('\n', stderr);
}

void ProgressBar::Draw(const std::string& tail, bool force) {
    const auto now = std::chrono::steady_clock::now();
    const double since = std::chrono::duration<double>(now - last_draw_).count();
    if (!force && since < (tty_ ? 0.2 : 10.0)) return;
    last_draw_ = now;
    const double t = elapsed_s();
    const double rate = t > 0 ? done_ / t : 0.0;
    const double eta = rate > 0 ? (total_ - done_) / rate : 0.0;
    const double frac = std::min(1.0, double(done_) / total_);
    const int width = 24;
    const int filled = static_cast<int>(width * frac);
    const std::string bar = std::string(filled, '#') + std::string(width - filled, '.');
    std::fprintf(stderr, "%s%s [%s] %3d%% %ld/%ld %s, %.2f %s/s, %.0f s, ETA %.0f s %s%s",
                 tty_ ? "\r" : "", label_.c_str(), bar.c_str(), static_cast<int>(100 * frac), done_,
                 total_, unit_.c_str(), rate, unit_.c_str(), t, eta, tail.c_str(),
                 tty_ ? "\033[K" : "\n");
    std::fflush(stderr);
}

}  // namespace coral
