#pragma once
// A one-line progress bar on stderr: label, bar, count, rate, ETA and a free-text tail (loss).
#include <chrono>
#include <string>

namespace coral::train {

class Progress {
  public:
    Progress(std::string label, long total, std::string unit);
    void Advance(long n, const std::string& tail);
    void Finish(const std::string& tail);
    double elapsed_s() const;

  private:
    void Draw(const std::string& tail, bool force);
    std::string label_, unit_;
    long total_, done_ = 0;
    std::chrono::steady_clock::time_point start_, last_draw_;
    bool tty_;
};

}  // namespace coral::train
