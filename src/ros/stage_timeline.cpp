#include "interaction_lane_grid/ros/stage_timeline.hpp"

#include <utility>

namespace interaction_lane_grid {
namespace ros_glue {

StageTimeline& StageTimeline::instance() {
  static StageTimeline timeline;
  return timeline;
}

void StageTimeline::enable(bool on) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (on) {
    entries_.clear();
    entries_.reserve(4096);
  }
  enabled_.store(on, std::memory_order_relaxed);
}

void StageTimeline::record(const char* stage, const ros::Time& stamp, int64_t begin_ns, int64_t end_ns,
                           int64_t cpu_ns) {
  if (!enabled()) return;
  std::lock_guard<std::mutex> lock(mutex_);
  if (entries_.size() >= kMaxEntries) return;
  entries_.push_back({stage, stamp.toNSec(), begin_ns, end_ns, cpu_ns});
}

std::vector<StageTimeline::Entry> StageTimeline::take() {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<Entry> out;
  out.swap(entries_);
  return out;
}

}  // namespace ros_glue
}  // namespace interaction_lane_grid
