#pragma once

// Where a scan's end-to-end latency goes (issue 20): when enabled, the stack's nodelets record, per scan stamp, the
// steady-clock time at which each stage began and ended its work on that scan, into one process-wide timeline (the
// nodelets of one manager share it). The LatencyPlayer nodelet enables it (~timeline), matches the entries to the
// time it published each cloud and reports per stage when it started and how long it ran, so waits (for an input of
// the same scan, for a transform) show as gaps between one stage's end and the next one's start, and the CPU time its
// thread spent in it (on a loaded machine the wall spans include other processes' time slices; the CPU time does
// not). Off by default: then a StageTimer costs one relaxed atomic load.

#include <time.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <mutex>
#include <vector>

#include <ros/time.h>

namespace interaction_lane_grid {
namespace ros_glue {

class StageTimeline {
 public:
  struct Entry {
    const char* stage;  ///< a string literal naming the stage and step ("ground", "objects.compensate", ...)
    uint64_t stamp_ns;  ///< the scan's stamp
    int64_t begin_ns;   ///< steady clock
    int64_t end_ns;     ///< steady clock
    int64_t cpu_ns;     ///< CPU time of the recording thread between begin and end
  };

  /// The process's timeline.
  static StageTimeline& instance();

  static int64_t nowNs() {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
        .count();
  }

  /// CPU time of the calling thread [ns].
  static int64_t threadCpuNs() {
    timespec t{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return static_cast<int64_t>(t.tv_sec) * 1000000000 + t.tv_nsec;
  }

  bool enabled() const { return enabled_.load(std::memory_order_relaxed); }
  /// Starts (clearing what was recorded) or stops recording.
  void enable(bool on);
  void record(const char* stage, const ros::Time& stamp, int64_t begin_ns, int64_t end_ns, int64_t cpu_ns = 0);
  /// What was recorded so far; the timeline is then empty.
  std::vector<Entry> take();

 private:
  static constexpr std::size_t kMaxEntries = 200000;  // bounded: a forgotten enable() must not grow without end
  std::atomic<bool> enabled_{false};
  std::mutex mutex_;
  std::vector<Entry> entries_;
};

/// Records the span from its construction to its destruction (or stop()) as @p stage of the scan at @p stamp.
class StageTimer {
 public:
  StageTimer(const char* stage, const ros::Time& stamp)
      : stage_(stage), stamp_(stamp), begin_ns_(StageTimeline::instance().enabled() ? StageTimeline::nowNs() : 0) {
    if (begin_ns_ != 0) cpu_begin_ns_ = StageTimeline::threadCpuNs();
  }
  StageTimer(const StageTimer&) = delete;
  StageTimer& operator=(const StageTimer&) = delete;
  ~StageTimer() { stop(); }
  void stop() {
    if (begin_ns_ == 0) return;
    StageTimeline::instance().record(stage_, stamp_, begin_ns_, StageTimeline::nowNs(),
                                     StageTimeline::threadCpuNs() - cpu_begin_ns_);
    begin_ns_ = 0;
  }

 private:
  const char* stage_;
  ros::Time stamp_;
  int64_t begin_ns_;
  int64_t cpu_begin_ns_ = 0;
};

}  // namespace ros_glue
}  // namespace interaction_lane_grid
