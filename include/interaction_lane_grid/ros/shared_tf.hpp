#pragma once

// One tf buffer and feed per process: every nodelet of a manager looks its transforms up in the same
// tf2_ros::Buffer, fed by one TfFeed, so each /tf message is taken (deserialised, when it comes over a socket) and
// inserted once, not once per nodelet (issue 20: five feeds in the stack's manager, each on its own thread).
// tf2_ros::Buffer is thread-safe (lookups, waits and inserts lock it), and a lookup with a timeout waits for the
// feed's thread as with a buffer of its own. Nodelets that ask for a different ~tf_max_gap, or whose /tf or
// /tf_static resolve to other topics (a remapping), get a buffer of their own with those settings: sharing never
// changes what a nodelet sees.

#include <memory>
#include <string>

#include <ros/node_handle.h>
#include <tf2_ros/buffer.h>

#include "interaction_lane_grid/ros/tf_feed.hpp"

namespace interaction_lane_grid {
namespace ros_glue {

/// A tf buffer and the feed that fills it.
class SharedTf {
 public:
  SharedTf(const ros::NodeHandle& nh, double max_gap_s) : feed_(buffer_, nh, max_gap_s) {}
  SharedTf(const SharedTf&) = delete;
  SharedTf& operator=(const SharedTf&) = delete;

  tf2_ros::Buffer& buffer() { return buffer_; }
  const TfFeed& feed() const { return feed_; }

 private:
  tf2_ros::Buffer buffer_;  // before the feed, which fills it
  TfFeed feed_;
};

/// The process's tf buffer for nodelets with @p nh's /tf and /tf_static topics and this @p max_gap_s [s]: created
/// on the first call (subscribing through @p nh), shared by every later caller with the same settings, destroyed
/// with its last holder (a manager that unloads every nodelet keeps no subscription). Thread-safe. With the
/// environment variable ILG_TF_BUFFER_PER_NODELET=1 every call gets a buffer of its own (the behaviour before
/// sharing, to measure what it saves; not counted by sharedTfCount()).
std::shared_ptr<SharedTf> sharedTf(const ros::NodeHandle& nh, double max_gap_s);

/// SharedTf objects alive in this process (diagnostics and tests).
std::size_t sharedTfCount();

}  // namespace ros_glue
}  // namespace interaction_lane_grid
