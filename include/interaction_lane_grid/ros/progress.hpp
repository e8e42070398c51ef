#pragma once

// Progress of a command-line tool's long loop: "what: done/total (p %), rate unit/s, ETA" rewritten in place on
// stderr a few times a second when stderr is a terminal, nothing otherwise (logs and pipes stay clean). The
// environment variable ILG_PROGRESS=1 forces it on, ILG_PROGRESS=0 off.

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace interaction_lane_grid {
namespace ros_glue {

class Progress {
 public:
  /// @param total  expected number of items (0: unknown, no percentage)
  Progress(std::string what, std::size_t total, std::string unit)
      : what_(std::move(what)), unit_(std::move(unit)), total_(total), start_(Clock::now()), last_(start_) {
    const char* env = std::getenv("ILG_PROGRESS");
    enabled_ = env != nullptr && *env != '\0' ? std::string(env) != "0" : isatty(fileno(stderr)) != 0;
  }
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;
  ~Progress() { finish(); }

  bool enabled() const { return enabled_; }

  /// `done` items so far; prints at most every 0.25 s.
  void update(std::size_t done) {
    if (!enabled_) return;
    const auto now = Clock::now();
    if (now - last_ < std::chrono::milliseconds(250)) return;
    last_ = now;
    const double s = std::chrono::duration<double>(now - start_).count();
    const double rate = s > 0.0 ? static_cast<double>(done) / s : 0.0;
    if (total_ > 0) {
      const double eta = rate > 0.0 && done <= total_ ? static_cast<double>(total_ - done) / rate : 0.0;
      std::fprintf(stderr, "\r%s: %zu/%zu %s (%.0f %%), %.1f %s/s, %.0f s left   ", what_.c_str(), done, total_,
                   unit_.c_str(), 100.0 * static_cast<double>(done) / static_cast<double>(total_), rate, unit_.c_str(),
                   eta);
    } else {
      std::fprintf(stderr, "\r%s: %zu %s, %.1f %s/s   ", what_.c_str(), done, unit_.c_str(), rate, unit_.c_str());
    }
    std::fflush(stderr);
    shown_ = true;
  }

  /// Ends the progress line (once).
  void finish() {
    if (shown_) std::fprintf(stderr, "\n");
    shown_ = false;
  }

 private:
  using Clock = std::chrono::steady_clock;
  std::string what_, unit_;
  std::size_t total_;
  Clock::time_point start_, last_;
  bool enabled_ = false, shown_ = false;
};

}  // namespace ros_glue
}  // namespace interaction_lane_grid
