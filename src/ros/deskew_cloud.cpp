#include "interaction_lane_grid/ros/deskew_cloud.hpp"

#include <algorithm>
#include <cmath>
#include <exception>
#include <stdexcept>
#include <utility>

#include <tf2_eigen/tf2_eigen.h>

#include "interaction_lane_grid/core/common/errors.hpp"
#include "interaction_lane_grid/ros/point_cloud.hpp"

namespace interaction_lane_grid {
namespace ros_glue {

namespace {

constexpr double kMaxExtrapolationS = 0.15;  // a 10 Hz sweep and some odometry latency
constexpr double kVelocityWindowS = 0.02;

// The stamp plus t seconds, or nothing when that leaves ros::Time's range.
std::optional<ros::Time> offsetStamp(const ros::Time& stamp, double t_s) {
  const double s = stamp.toSec() + t_s;
  if (!(s >= 0.0 && s < 4294967295.0)) return std::nullopt;
  return ros::Time(s);
}

}  // namespace

std::optional<std::string> lookupSweepPoses(const tf2::BufferCore& tf, const std::string& fixed_frame,
                                            const std::string& frame_id, const ros::Time& stamp,
                                            const std::vector<double>& times_s, std::vector<core::PoseKnot>& knots,
                                            double* extrapolated_s) {
  knots.clear();
  double extrapolated = 0.0;
  // The newest pose tf has (0: a static chain, any time works). Knots after it are extrapolated at the velocity of
  // its last kVelocityWindowS, up to kMaxExtrapolationS: a cloud stamped at the sweep start arrives before the
  // odometry has the sweep's end.
  ros::Time newest;
  try {
    newest = tf.lookupTransform(fixed_frame, frame_id, ros::Time(0)).header.stamp;
  } catch (const std::exception&) {
    newest = ros::Time(0);  // reported by the lookups below
  }
  std::optional<Eigen::Isometry3d> newest_pose, before_newest;
  for (const double t : times_s) {
    const auto at = offsetStamp(stamp, t);
    if (!at) return "stamp " + std::to_string(stamp.toSec()) + " + " + std::to_string(t) + " s is out of range";
    try {
      if (!newest.isZero() && *at > newest) {
        const double ahead = (*at - newest).toSec();
        if (ahead > kMaxExtrapolationS) {
          throw std::runtime_error("the newest pose is " + std::to_string(ahead) + " s older (more than " +
                                   std::to_string(kMaxExtrapolationS) + " s to extrapolate)");
        }
        if (!newest_pose) {
          newest_pose = tf2::transformToEigen(tf.lookupTransform(fixed_frame, frame_id, newest));
          before_newest = tf2::transformToEigen(
              tf.lookupTransform(fixed_frame, frame_id, newest - ros::Duration(kVelocityWindowS)));
        }
        // Constant velocity: the motion of the last window, scaled.
        const double f = ahead / kVelocityWindowS;
        const Eigen::Isometry3d step = before_newest->inverse() * *newest_pose;
        const Eigen::AngleAxisd turn(step.rotation());
        Eigen::Isometry3d pose = *newest_pose;
        pose.translation() += f * (newest_pose->translation() - before_newest->translation());
        pose.linear() = newest_pose->rotation() * Eigen::AngleAxisd(f * turn.angle(), turn.axis()).toRotationMatrix();
        knots.push_back({t, pose});
        extrapolated = std::max(extrapolated, ahead);
        continue;
      }
      knots.push_back({t, tf2::transformToEigen(tf.lookupTransform(fixed_frame, frame_id, *at))});
    } catch (const std::exception& e) {  // tf2's, and ros::Time's on an out-of-range stamp
      return "no transform " + frame_id + " -> " + fixed_frame + " at stamp " + (t >= 0.0 ? "+ " : "- ") +
             std::to_string(std::abs(t)) + " s (sensor motion over the sweep): " + e.what();
    }
  }
  if (extrapolated_s != nullptr) *extrapolated_s = extrapolated;
  return std::nullopt;
}

DeskewOutcome deskewCloud(const sensor_msgs::PointCloud2& in, const tf2::BufferCore& tf, const std::string& fixed_frame,
                          double pose_step_s, core::Deskewer& deskewer, sensor_msgs::PointCloud2& out,
                          const std::function<void(const ros::Time&)>& wait_for) {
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
  const std::vector<double> times = core::poseKnotTimes(r.span, pose_step_s);
  if (wait_for) {
    if (const auto latest = offsetStamp(in.header.stamp, times.back())) wait_for(*latest);
  }
  std::vector<core::PoseKnot> knots;
  if (auto why =
          lookupSweepPoses(tf, fixed_frame, in.header.frame_id, in.header.stamp, times, knots, &r.extrapolated_s)) {
    r.status = Status::kNoTransform;
    r.message = std::move(*why);
    return r;
  }
  out = in;  // same header, layout and time field; the deskewer rewrites x, y, z in place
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
