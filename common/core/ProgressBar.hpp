#pragma once
// One-line progress bar on stderr for long jobs (coral sim, train, build-map, eval): label, bar,
// count, rate, elapsed time, ETA and a free-text tail (a loss, a place count). On a terminal it
// redraws in place at most 5 times a second; in a log file it writes a line every 10 s and the
// final one.
#include <chrono>
#include <string>

namespace coral {

class ProgressBar {
  public:
    ProgressBar(std::string label, long total, std::string unit);
    void Set(long done, const std::string& tail = "");
    void Advance(long n, const std::string& tail = "") { Set(done_ + n, tail); }
    // Draws the final state (done = total unless `keep_count`) and ends the line.
    void Finish(const std::string& tail, bool keep_count = false);
    double elapsed_s() const;

  private:
    void Draw(const std::string& tail, bool force);
    std::string label_, unit_;
    long total_ = 1, done_ = 0;
    bool tty_ = false;
    std::chrono::steady_clock::time_point start_, last_draw_;
};

}  // namespace coral
