#include "tools/train/Progress.hpp"

#include <unistd.h>

#include <algorithm>
#include <cstdio>

namespace coral::train {

Progress::Progress(std::string label, long total, std::string unit)
    : label_(std::move(label)),
      unit_(std::move(unit)),
      total_(total > 0 ? total : 1),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_),
      tty_(::isatty(2)) {}

double Progress::elapsed_s() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

void Progress::Advance(long n, const std::string& tail) {
    done_ += n;
    Draw(tail, false);
}

void Progress::Finish(const std::string& tail) {
    Draw(tail, true);
    if (tty_) std::fputc('\n', stderr);
}

void Progress::Draw(const std::string& tail, bool force) {
    const auto now = std::chrono::steady_clock::now();
    // Redraw at most 5 times a second on a terminal, every 10 s in a log file.
    const double since = std::chrono::duration<double>(now - last_draw_).count();
    if (!force && since < (tty_ ? 0.2 : 10.0) && done_ < total_) return;
    last_draw_ = now;
    const double t = elapsed_s();
    const double rate = t > 0 ? done_ / t : 0.0;
    const double eta = rate > 0 ? (total_ - done_) / rate : 0.0;
    const int width = 24;
    const int filled = static_cast<int>(width * std::min(1.0, double(done_) / total_));
    std::string bar(filled, '#');
    bar += std::string(width - filled, '.');
    std::fprintf(stderr, "%s%s [%s] %ld/%ld %s, %.2f %s/s, %.0f s, ETA %.0f s %s%s",
                 tty_ ? "\r" : "", label_.c_str(), bar.c_str(), done_, total_, unit_.c_str(), rate,
                 unit_.c_str(), t, eta, tail.c_str(), tty_ ? "\033[K" : "\n");
    std::fflush(stderr);
}

}  // namespace coral::train
