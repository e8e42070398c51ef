#pragma once

// The plumbing every nodelet of the stack sets up the same way in onInit: the process's tf buffer with its feed
// (sharedTf(): one per manager, not one per nodelet), a
// diagnostic updater named after the stage, the opt-in address log (~log_addresses) and, for per-frame stages, the
// frame statistics it publishes. One object per nodelet, built in onInit once the parameters are valid.

#include <algorithm>
#include <chrono>
#include <memory>
#include <optional>
#include <string>

#include <diagnostic_updater/diagnostic_updater.h>
#include <ros/node_handle.h>
#include <ros/time.h>
#include <tf2_eigen/tf2_eigen.h>
#include <tf2_ros/buffer.h>
#include <Eigen/Geometry>

#include "interaction_lane_grid/ros/address_log.hpp"
#include "interaction_lane_grid/ros/frame_stats.hpp"
#include "interaction_lane_grid/ros/shared_tf.hpp"
#include "interaction_lane_grid/ros/tf_feed.hpp"
#include "interaction_lane_grid/ros/tf_lookup.hpp"

namespace interaction_lane_grid {
namespace ros_glue {

class NodeletCommon {
 public:
  /// @param name   the nodelet's name (getName()), for the diagnostics
  /// @param stage  the stage, as the diagnostics' hardware id (e.g. "free_space")
  NodeletCommon(ros::NodeHandle& nh, ros::NodeHandle& pnh, const std::string& name, const std::string& stage)
      : tf_(sharedTf(nh, maxTfGap(pnh))), diagnostics_(nh, pnh, name) {
    diagnostics_.setHardwareID(stage);
    addresses_.init(pnh);
  }
  NodeletCommon(const NodeletCommon&) = delete;
  NodeletCommon& operator=(const NodeletCommon&) = delete;

  /// Frame statistics published as the diagnostic task `task`; call once.
  FrameStats& addFrameStats(const std::string& task, double expected_rate_hz) {
    stats_ = std::make_unique<FrameStats>(expected_rate_hz);
    diagnostics_.add(task, stats_.get(), &FrameStats::diagnose);
    return *stats_;
  }

  /// How far `stamp` went back from the previous one given here [s] (a bag loop), or nothing; remembers `stamp`.
  std::optional<double> wentBack(const ros::Time& stamp) {
    std::optional<double> back;
    if (stamp < last_stamp_) back = last_stamp_.toSec() - stamp.toSec();  // no ros::Duration: it throws past 2^31 s
    last_stamp_ = stamp;
    return back;
  }

  tf2_ros::Buffer& tf() { return tf_->buffer(); }
  /// The tf buffer of @p stamp's timeline (TfFeed::bufferAt): the pre-jump transforms for a frame still in flight
  /// when tf jumped back in time. Hold it for the lookup.
  std::shared_ptr<const tf2_ros::Buffer> tfAt(const ros::Time& stamp) const { return tf_->feed().bufferAt(stamp); }

  /// The transform taking points from @p source into @p target at @p stamp (ros::Time(0): the latest) in
  /// tfAt(stamp), waiting for it up to @p timeout_s [s] of WALL time, woken by the tf feed; or std::nullopt with
  /// @p error naming both frames. Never tf2's own timeout: it runs on the ROS clock, and with simulated time, after a
  /// jump back of less than 3 s (a short bag looping), it waited until the clock came back to the old stamp (the
  /// lane-map server's AOI stalled for a whole loop). A frame in flight when tf jumps back in time (a bag loop) is
  /// looked up in the transforms kept from before the jump; when they lack it, @p error says so.
  std::optional<geometry_msgs::TransformStamped> lookupStamped(const std::string& target, const std::string& source,
                                                               const ros::Time& stamp, double timeout_s,
                                                               std::string* error) const {
    using Clock = std::chrono::steady_clock;
    const Clock::time_point until =
        Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(timeout_s));
    const uint64_t timeline = tf_->feed().timeline();
    while (ros::ok()) {
      const uint64_t seen = tf_->feed().version();
      try {
        if (tfAt(stamp)->canTransform(target, source, stamp)) break;
      } catch (const std::exception&) {  // ros::Time arithmetic on an out-of-range stamp: reported by the lookup
        break;
      }
      const Clock::time_point now = Clock::now();
      if (now >= until) break;
      tf_->feed().waitForNewer(seen, std::min(until, now + std::chrono::milliseconds(10)));  // ros::ok() at 100 Hz
    }
    auto found = lookupTransformStamped(*tfAt(stamp), target, source, stamp, error);
    if (!found && error != nullptr && tf_->feed().timeline() != timeline) {
      *error = "frame stamped " + std::to_string(stamp.toSec()) +
               " s was in flight when tf jumped back in time (bag loop?), and the transforms kept from before the "
               "jump lack it: " +
               *error;
    }
    return found;
  }
  /// lookupStamped() as an Eigen isometry.
  std::optional<Eigen::Isometry3d> lookup(const std::string& target, const std::string& source, const ros::Time& stamp,
                                          double timeout_s, std::string* error) const {
    if (source == target) return Eigen::Isometry3d::Identity();
    const auto t = lookupStamped(target, source, stamp, timeout_s, error);
    if (!t) return std::nullopt;
    return tf2::transformToEigen(*t);
  }
  const TfFeed& tfFeed() const { return tf_->feed(); }
  diagnostic_updater::Updater& diagnostics() { return diagnostics_; }
  AddressLog& addresses() { return addresses_; }
  FrameStats& stats() { return *stats_; }  ///< after addFrameStats()

  /// ~tf_max_gap [s], in [0, 60] (0: off; TfFeed): a bad value is reported and the default used.
  static double maxTfGap(const ros::NodeHandle& pnh) {
    double v = TfFeed::kDefaultMaxGapS;
    pnh.param("tf_max_gap", v, v);
    if (!(v >= 0.0 && v <= 60.0)) {
      ROS_ERROR("parameter %s = %g must be in [0, 60] s; %g used", pnh.resolveName("tf_max_gap").c_str(), v,
                TfFeed::kDefaultMaxGapS);
      v = TfFeed::kDefaultMaxGapS;
    }
    return v;
  }

 private:
  std::shared_ptr<SharedTf> tf_;
  diagnostic_updater::Updater diagnostics_;
  AddressLog addresses_;
  std::unique_ptr<FrameStats> stats_;
  ros::Time last_stamp_;
};

}  // namespace ros_glue
}  // namespace interaction_lane_grid
