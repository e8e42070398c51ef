#include "interaction_lane_grid/ros/deskew_cloud.hpp"

#include <cmath>
#include <exception>

#include <tf2_eigen/tf2_eigen.h>

#include "interaction_lane_grid/core/errors.hpp"
#include "interaction_lane_grid/ros/point_cloud.hpp"

namespace interaction_lane_grid {
namespace ros_glue {

namespace {

// The stamp plus t seconds, or nothing when that leaves ros::Time's range.
std::optional<ros::Time> offsetStamp(const ros::Time& stamp, double t_s) {
  const double s = stamp.toSec() + t_s;
  if (!(s >= 0.0 && s < 4294967295.0)) return std::nullopt;
  return ros::Time(s);
}

}  // namespace

std::optional<ros::Time> latestPoseTime(const sensor_msgs::PointCloud2& in) {
  std::string why;
  const auto view = makeView(in, &why);
  if (!view || !view->hasTime()) return std::nullopt;
  const core::PointTimeSpan span = core::measurePointTimes(*view);
  return offsetStamp(in.header.stamp, std::isfinite(span.max_s) ? std::max(span.max_s, 0.0) : 0.0);
}

DeskewOutcome deskewCloud(const sensor_msgs::PointCloud2& in, const tf2::BufferCore& tf, const std::string& fixed_frame,
                          double pose_step_s, core::Deskewer& deskewer, sensor_msgs::PointCloud2& out) {
  using Status = DeskewOutcome::Status;
  DeskewOutcome r;
  const auto view = makeView(in, &r.message);
  if (!view) {
    r.status = Status::kBadLayout;
    return r;
  }
  core::PointCloudView probe = *view;
  r.time_field = detectTimeField(in, probe);
  if (!view->hasTime()) {
    r.status = Status::kNoTimeField;
    return r;
  }
  r.span = core::measurePointTimes(*view);
  r.convention = core::stampConvention(r.span);
  if (const auto bad = core::checkPointTimes(r.span, deskewer.params())) {
    r.status = Status::kBadTimes;
    r.message = *bad;
    return r;
  }
  std::vector<core::PoseKnot> knots;
  for (const double t : core::poseKnotTimes(r.span, pose_step_s)) {
    const auto at = offsetStamp(in.header.stamp, t);
    if (!at) {
      r.status = Status::kNoTransform;
      r.message = "stamp " + std::to_string(in.header.stamp.toSec()) + " + " + std::to_string(t) + " s is out of range";
      return r;
    }
    try {
      knots.push_back({t, tf2::transformToEigen(tf.lookupTransform(fixed_frame, in.header.frame_id, *at))});
    } catch (const std::exception& e) {  // tf2's, and ros::Time's on an out-of-range stamp
      r.status = Status::kNoTransform;
      r.message = "no transform " + in.header.frame_id + " -> " + fixed_frame + " at stamp " +
                  (t >= 0.0 ? "+ " : "- ") + std::to_string(std::abs(t)) +
                  " s (sensor motion over the sweep): " + e.what();
      return r;
    }
  }
  out.header = in.header;
  out.height = in.height;
  out.width = in.width;
  out.fields = in.fields;
  out.is_bigendian = in.is_bigendian;
  out.point_step = in.point_step;
  out.row_step = in.row_step;
  out.is_dense = in.is_dense;
  out.data = in.data;
  try {
    deskewer.deskew(*view, r.span, knots, out.data.data());
  } catch (const core::Error& e) {
    r.status = Status::kBadTimes;
    r.message = e.what();
    return r;
  }
  r.max_travel_m = deskewer.lastMaxTravel();
  r.status = Status::kDeskewed;
  return r;
}

}  // namespace ros_glue
}  // namespace interaction_lane_grid
