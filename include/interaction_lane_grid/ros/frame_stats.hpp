#pragma once

// Input rate, processing time and dropped frames of a per-frame nodelet, for diagnostic_updater.

#include <cstdint>
#include <deque>
#include <mutex>
#include <string>

#include <diagnostic_updater/diagnostic_updater.h>
#include <ros/time.h>

namespace interaction_lane_grid {
namespace ros_glue {

class FrameStats {
 public:
  explicit FrameStats(double expected_rate_hz = 10.0) : expected_rate_(expected_rate_hz) {}

  void received() {
    std::lock_guard<std::mutex> l(m_);
    const ros::WallTime now = ros::WallTime::now();
    arrivals_.push_back(now);
    while (arrivals_.size() > 1 && (now - arrivals_.front()).toSec() > 5.0) arrivals_.pop_front();
    ++received_;
  }
  void processed(double ms) {
    std::lock_guard<std::mutex> l(m_);
    ++processed_;
    last_ms_ = ms;
    max_ms_ = std::max(max_ms_, ms);
  }
  void dropped(const std::string& why) {
    std::lock_guard<std::mutex> l(m_);
    ++dropped_;
    last_drop_ = why;
  }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& s) {
    std::lock_guard<std::mutex> l(m_);
    const double span = arrivals_.size() > 1 ? (arrivals_.back() - arrivals_.front()).toSec() : 0.0;
    const double rate = span > 0.0 ? (arrivals_.size() - 1) / span : 0.0;
    using DS = diagnostic_msgs::DiagnosticStatus;
    if (received_ == 0) {
      s.summary(DS::WARN, "no input yet");
    } else if (rate < 0.5 * expected_rate_) {
      s.summary(DS::WARN, "input rate low");
    } else if (!last_drop_.empty() && dropped_ > dropped_reported_) {
      s.summary(DS::WARN, "dropped frames: " + last_drop_);
    } else {
      s.summary(DS::OK, "ok");
    }
    dropped_reported_ = dropped_;
    s.add("input rate [Hz]", rate);
    s.add("frames received", received_);
    s.add("frames processed", processed_);
    s.add("frames dropped", dropped_);
    s.add("last drop reason", last_drop_);
    s.add("last processing time [ms]", last_ms_);
    s.add("max processing time [ms]", max_ms_);
  }

 private:
  std::mutex m_;
  double expected_rate_;
  std::deque<ros::WallTime> arrivals_;
  uint64_t received_ = 0, processed_ = 0, dropped_ = 0, dropped_reported_ = 0;
  double last_ms_ = 0.0, max_ms_ = 0.0;
  std::string last_drop_;
};

}  // namespace ros_glue
}  // namespace interaction_lane_grid
