#pragma once

// Feeds a tf2_ros::Buffer from /tf and /tf_static, like tf2_ros::TransformListener, on its own callback queue and
// thread, but it recognises a jump back in time (a bag loop, a restarted player) by the transforms' stamps and
// clears the buffer *before* inserting the first transform of the new timeline. tf2_ros's listener compares
// ros::Time::now() with its last update when a message arrives: when the first /tf of a loop comes before the
// /clock that jumps back, it keeps that transform and clears it with the next one, and the loop's first scan has no
// transform (found by make soak: every loop lost its first scan). Static transforms survive a clear.
// It also clears the buffer when a dynamic transform comes back after a silence longer than `max_gap_s`: tf2 would
// interpolate a pose across the gap (a scan stamped near its end got a pose interpolated over 2 s of missing
// localisation, found by faults.test), where the poses in between are not known.
// A nodelet that must wait for a transform still to come (the ground segmentation's sweep end) sleeps on
// waitForNewer() and is woken by the next message, instead of polling the buffer every millisecond.
// Clouds still in flight across a jump (stamped before it, e.g. the last scan of a loop while the next loop's first
// /tf arrives) keep their transforms: the feed remembers the last kKeepS seconds of dynamic transforms and the static
// ones, and at a jump puts them into a buffer of the previous timeline, which bufferAt() hands out for stamps of that
// timeline (far ahead of the new one). Without it every loop lost its last scan or two in some stage (make soak).

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>

#include <ros/callback_queue.h>
#include <ros/node_handle.h>
#include <ros/spinner.h>
#include <tf2_msgs/TFMessage.h>
#include <tf2_ros/buffer.h>

namespace interaction_lane_grid {
namespace ros_glue {

class TfFeed {
 public:
  /// A transform stamped this much before the newest one seen starts a new timeline [s].
  static constexpr double kJumpBackS = 1.0;

  /// A dynamic transform silent for longer than this is not interpolated across the silence [s] (0: off).
  static constexpr double kDefaultMaxGapS = 1.0;

  /// Dynamic transforms kept for the previous timeline: those this much older than the newest one at most [s].
  static constexpr double kKeepS = 5.0;
  /// ... and at most this many (bounded whatever the tf rate).
  static constexpr std::size_t kKeepMax = 20000;
  /// The previous timeline's buffer serves this long after the jump [s, wall time]: a cloud in flight is in a
  /// nodelet's queue or being processed then. Later, a stamp far ahead of the current tf is the current timeline's
  /// with tf missing (faults.test stops tf for 2 s), which must not get the previous timeline's poses.
  static constexpr double kPreviousWallS = 2.0;

  TfFeed(tf2_ros::Buffer& buffer, const ros::NodeHandle& nh, double max_gap_s = kDefaultMaxGapS)
      : buffer_(buffer), nh_(nh), spinner_(1, &queue_), max_gap_s_(max_gap_s) {
    buffer_.setUsingDedicatedThread(true);  // lookups may wait: this feed runs on its own thread
    nh_.setCallbackQueue(&queue_);
    const auto hints = ros::TransportHints().tcpNoDelay();
    tf_sub_ = nh_.subscribe<tf2_msgs::TFMessage>(
        "/tf", 100, [this](const tf2_msgs::TFMessage::ConstPtr& m) { add(*m, false); }, ros::VoidConstPtr(), hints);
    static_sub_ = nh_.subscribe<tf2_msgs::TFMessage>(
        "/tf_static", 100, [this](const tf2_msgs::TFMessage::ConstPtr& m) { add(*m, true); }, ros::VoidConstPtr(),
        hints);
    spinner_.start();
  }
  TfFeed(const TfFeed&) = delete;
  TfFeed& operator=(const TfFeed&) = delete;

  /// Messages taken into the buffer so far: read it before checking the buffer, then waitForNewer() it.
  uint64_t version() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return version_;
  }
  /// Blocks until a message newer than @p seen (a version()) is in the buffer, or until @p until.
  void waitForNewer(uint64_t seen, std::chrono::steady_clock::time_point until) const {
    std::unique_lock<std::mutex> lock(mutex_);
    changed_.wait_until(lock, until, [&] { return version_ != seen; });
  }
  /// Jumps back in time seen so far: a lookup that failed while it changed lost its buffer to a jump.
  uint64_t timeline() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return timeline_;
  }

  /// The buffer holding the transforms of @p stamp's timeline: the previous timeline's (pre-jump) buffer for a stamp
  /// more than kJumpBackS ahead of the current timeline's newest transform and within the previous one, up to
  /// kPreviousWallS after the jump; else the fed buffer. Hold the pointer for the lookup: a later jump replaces the
  /// previous buffer.
  std::shared_ptr<const tf2_ros::Buffer> bufferAt(const ros::Time& stamp) const {
    const double s = stamp.toSec();  // no ros::Duration: it throws on far stamps
    std::lock_guard<std::mutex> lock(mutex_);
    if (previous_ && s > newest_ + kJumpBackS && s >= previous_oldest_ - kJumpBackS &&
        s <= previous_newest_ + kJumpBackS &&
        std::chrono::steady_clock::now() - previous_since_ < std::chrono::duration<double>(kPreviousWallS)) {
      return previous_;
    }
    return std::shared_ptr<const tf2_ros::Buffer>(std::shared_ptr<const tf2_ros::Buffer>(), &buffer_);  // not owned
  }

  ~TfFeed() {
    spinner_.stop();
    tf_sub_.shutdown();
    static_sub_.shutdown();
  }

 private:
  void add(const tf2_msgs::TFMessage& msg, bool is_static) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      addLocked(msg, is_static);
      ++version_;
    }
    changed_.notify_all();
  }

  // Caller holds mutex_.
  void addLocked(const tf2_msgs::TFMessage& msg, bool is_static) {
    for (const auto& t : msg.transforms) {
      if (!is_static) {
        const double stamp = t.header.stamp.toSec();  // no ros::Duration: it throws on far stamps
        if (stamp < newest_ - kJumpBackS) {
          ROS_WARN(
              "tf jumped back in time by %.3f s (bag loop?): tf buffer cleared; the last %.1f s before the jump kept "
              "for clouds still in flight",
              newest_ - stamp,
              std::min(kKeepS, newest_ - (recent_.empty() ? newest_ : recent_.front().header.stamp.toSec())));
          keepPreviousTimeline();
          buffer_.clear();
          newest_ = stamp;
          last_by_child_.clear();
          recent_.clear();
          ++timeline_;
        }
        if (stamp > newest_) newest_ = stamp;
        // The new timeline has come within kJumpBackS of the previous one's end: its clouds can no longer be told
        // from the previous one's by their stamps (which have long been processed).
        if (previous_ && newest_ + kJumpBackS >= previous_newest_) previous_.reset();
        recent_.push_back(t);
        while (!recent_.empty() &&
               (recent_.size() > kKeepMax || recent_.front().header.stamp.toSec() < newest_ - kKeepS)) {
          recent_.pop_front();
        }
        if (last_by_child_.size() > 1000) last_by_child_.clear();  // bounded: frame names come from messages
        auto it = last_by_child_.find(t.child_frame_id);
        if (it != last_by_child_.end() && max_gap_s_ > 0.0 && stamp > it->second + max_gap_s_) {
          ROS_WARN(
              "tf %s -> %s was silent for %.3f s (more than ~tf_max_gap = %.3f s): tf buffer cleared, no pose is "
              "interpolated across the gap",
              t.header.frame_id.c_str(), t.child_frame_id.c_str(), stamp - it->second, max_gap_s_);
          buffer_.clear();
          recent_.clear();  // a previous timeline must not interpolate across the gap either
        }
        if (it == last_by_child_.end()) {
          last_by_child_.emplace(t.child_frame_id, stamp);
        } else if (stamp > it->second) {
          it->second = stamp;
        }
      }
      if (is_static) {
        if (statics_.size() > 1000) statics_.clear();  // bounded: frame names come from messages
        statics_[t.child_frame_id] = t;
      }
      try {
        buffer_.setTransform(t, "tf_feed", is_static);
      } catch (const std::exception& e) {  // tf2 rejects NaN rotations, empty frames, ...
        ROS_WARN_THROTTLE(2.0, "transform %s -> %s ignored: %s", t.header.frame_id.c_str(), t.child_frame_id.c_str(),
                          e.what());
      }
    }
  }

  // Caller holds mutex_. The previous timeline's buffer: the static transforms and the recent dynamic ones.
  void keepPreviousTimeline() {
    auto previous = std::make_shared<tf2_ros::Buffer>();
    previous->setUsingDedicatedThread(true);  // never fed again: a lookup with a timeout must not wait on it
    auto put = [&](const geometry_msgs::TransformStamped& t, bool is_static) {
      try {
        previous->setTransform(t, "tf_feed", is_static);
      } catch (const std::exception&) {  // reported when it was first fed
      }
    };
    for (const auto& kv : statics_) put(kv.second, true);
    for (const auto& t : recent_) put(t, false);
    previous_oldest_ = recent_.empty() ? newest_ : recent_.front().header.stamp.toSec();
    previous_newest_ = newest_;
    previous_ = std::move(previous);
    previous_since_ = std::chrono::steady_clock::now();
  }

  tf2_ros::Buffer& buffer_;
  ros::NodeHandle nh_;
  ros::CallbackQueue queue_;
  ros::AsyncSpinner spinner_;
  ros::Subscriber tf_sub_, static_sub_;
  mutable std::mutex mutex_;
  mutable std::condition_variable changed_;  // a message went into the buffer
  uint64_t version_ = 0;                     // messages taken so far
  double newest_ = 0.0;                      // newest dynamic transform stamp [s]
  double max_gap_s_;
  std::unordered_map<std::string, double> last_by_child_;  // newest stamp per dynamic child frame [s]
  std::deque<geometry_msgs::TransformStamped> recent_;     // dynamic transforms of the last kKeepS [s]
  std::unordered_map<std::string, geometry_msgs::TransformStamped> statics_;  // by child frame
  std::shared_ptr<const tf2_ros::Buffer> previous_;       // the previous timeline's transforms (nullptr: no jump yet)
  double previous_oldest_ = 0.0, previous_newest_ = 0.0;  // its stamps [s]
  std::chrono::steady_clock::time_point previous_since_;  // when it was kept
  uint64_t timeline_ = 0;                                 // jumps back so far
};

}  // namespace ros_glue
}  // namespace interaction_lane_grid
