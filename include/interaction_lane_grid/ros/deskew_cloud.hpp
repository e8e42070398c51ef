#pragma once

// Deskewing a sensor_msgs/PointCloud2 with the sensor's motion from tf: the ROS side of core/perception/deskew.hpp, shared by
// the ground-segmentation nodelet (where the cloud enters the stack) and offline_lane_grid.

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <sensor_msgs/PointCloud2.h>
#include <tf2/buffer_core.h>

#include "interaction_lane_grid/core/perception/deskew.hpp"

namespace interaction_lane_grid {
namespace ros_glue {

/// What deskewCloud() did with one cloud.
struct DeskewOutcome {
  enum class Status {
    kDeskewed,     ///< `out` holds the deskewed copy
    kNoTimeField,  ///< the cloud has no usable per-point time: `out` untouched, process the cloud as it is
    kBadTimes,     ///< NaN times or a span beyond max_time_span_s: drop the frame (`message` says why)
    kNoTransform,  ///< the sensor's pose over the sweep is not in tf: drop the frame (`message` says why)
    kBadLayout,    ///< the cloud's x / y / z layout is unusable (makeView's reason in `message`)
  };
  Status status = Status::kNoTimeField;
  std::string message;
  std::string time_field;  ///< detectTimeField()'s description, e.g. "'time': float32 s after the stamp (Velodyne)"
  core::PointTimeSpan span;
  core::StampConvention convention = core::StampConvention::kSweepStart;
  double max_travel_m = 0.0;  ///< Deskewer::lastMaxTravel()
  /// How far past tf's newest pose the sweep's poses were extrapolated [s] (0: none). A cloud stamped at the sweep
  /// start arrives before the odometry has the sweep's end: poses after tf's newest are extrapolated at the velocity
  /// of its last 20 ms, up to 0.15 s (further: kNoTransform).
  double extrapolated_s = 0.0;
};

/// The pose of @p frame_id in @p fixed_frame from @p tf at @p stamp + each of @p times_s (sorted; e.g.
/// core::poseKnotTimes), as deskewCloud() samples the sweep: poses after tf's newest one are extrapolated at the
/// velocity of its last 20 ms, up to 0.15 s (the largest extrapolation in @p extrapolated_s when given). Also the
/// FreeSpace nodelet's and offline_lane_grid's poses for the field of view along the sweep. Returns why it failed
/// (then @p knots is incomplete), or nothing.
std::optional<std::string> lookupSweepPoses(const tf2::BufferCore& tf, const std::string& fixed_frame,
                                            const std::string& frame_id, const ros::Time& stamp,
                                            const std::vector<double>& times_s, std::vector<core::PoseKnot>& knots,
                                            double* extrapolated_s = nullptr);

/// Moves every point of @p in into the sensor frame at in.header.stamp (core::Deskewer), with the sensor pose in
/// @p fixed_frame from @p tf at the stamp and at times at most @p pose_step_s apart over the sweep
/// (core::poseKnotTimes; tf interpolates between its own samples). @p out becomes a copy of @p in (header, fields,
/// layout, every other byte) with the deskewed x, y, z. @p wait_for, when set, is called with the latest time a pose is
/// needed at (the stamp, or the last point time when later) before any lookup: a live caller waits there for tf.
DeskewOutcome deskewCloud(const sensor_msgs::PointCloud2& in, const tf2::BufferCore& tf, const std::string& fixed_frame,
                          double pose_step_s, core::Deskewer& deskewer, sensor_msgs::PointCloud2& out,
                          const std::function<void(const ros::Time&)>& wait_for = {});

}  // namespace ros_glue
}  // namespace interaction_lane_grid
