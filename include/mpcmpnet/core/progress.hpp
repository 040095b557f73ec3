#pragma once
// A progress line with rate and ETA on stderr: redrawn in place on a terminal, one line every
// 30 s otherwise (logs stay readable). Not thread-safe: callers serialise advance().
#include <unistd.h>

#include <cstdio>
#include <string>

#include "mpcmpnet/core/timer.hpp"

namespace mpcmpnet {

class Progress {
 public:
  Progress(std::string label, std::size_t total, bool enabled = true)
      : label_(std::move(label)), total_(total), enabled_(enabled), tty_(::isatty(2)) {}

  void advance(std::size_t n = 1, const std::string& note = "") {
    done_ += n;
    if (!enabled_) return;
    const double t = clock_.seconds();
    if (done_ < total_ && t - last_ < (tty_ ? 0.2 : 30.0)) return;
    last_ = t;
    draw(note);
  }

  void finish() {
    if (enabled_ && tty_ && total_ > 0) std::fputc('\n', stderr);
  }

 private:
  static std::string hms(double s) {
    const long v = static_cast<long>(s + 0.5);
    char buf[32];
    std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", v / 3600, (v / 60) % 60, v % 60);
    return buf;
  }
  void draw(const std::string& note) {
    const double t = clock_.seconds();
    const double frac = total_ ? static_cast<double>(done_) / total_ : 1.0;
    const int width = 24, filled = static_cast<int>(frac * width);
    std::string bar(filled, '#');
    bar.append(width - filled, '.');
    const double eta = done_ ? t / done_ * (total_ - done_) : 0.0;
    std::fprintf(stderr, "%s%s [%s] %zu/%zu  %s  elapsed %s  ETA %s%s", tty_ ? "\r" : "",
                 label_.c_str(), bar.c_str(), done_, total_, note.c_str(), hms(t).c_str(),
                 hms(eta).c_str(), tty_ ? "   " : "\n");
    std::fflush(stderr);
  }

  std::string label_;
  std::size_t total_, done_ = 0;
  bool enabled_, tty_;
  Stopwatch clock_;
  double last_ = -1e9;
};

}  // namespace mpcmpnet
