#pragma once

// The plumbing every nodelet of the stack sets up the same way in onInit: the process's tf buffer with its feed
// (sharedTf(): one per manager, not one per nodelet), a
// diagnostic updater named after the stage, the opt-in address log (~log_addresses) and, for per-frame stages, the
// frame statistics it publishes. One object per nodelet, built in onInit once the parameters are valid.

#include <memory>
#include <optional>
#include <string>

#include <diagnostic_updater/diagnostic_updater.h>
#include <ros/node_handle.h>
#include <ros/time.h>
#include <tf2_ros/buffer.h>

#include "interaction_lane_grid/ros/address_log.hpp"
#include "interaction_lane_grid/ros/frame_stats.hpp"
#include "interaction_lane_grid/ros/shared_tf.hpp"
#include "interaction_lane_grid/ros/tf_feed.hpp"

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
