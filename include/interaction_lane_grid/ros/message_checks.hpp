#pragma once

// Checks every nodelet runs on a received message before any core code or time arithmetic sees it. Each returns
// what is wrong, naming the field (e.g. "info.origin.position.x = nan"), or nothing when the message is usable.
// The limits are the core's (core/input_checks.hpp). Stamps are compared in double seconds: ros::Time and
// ros::Duration arithmetic throws std::runtime_error when a difference leaves the 32-bit range (year 2096 - now).

#include <chrono>
#include <map>
#include <mutex>
#include <optional>
#include <string>

#include <geometry_msgs/Polygon.h>
#include <geometry_msgs/Pose.h>
#include <nav_msgs/OccupancyGrid.h>
#include <ros/node_handle.h>
#include <ros/time.h>

#include "interaction_lane_grid/AreaOfInterest.h"
#include "interaction_lane_grid/LaneMap.h"
#include "interaction_lane_grid/TrackedObjectArray.h"
#include "interaction_lane_grid/ros/params.hpp"

namespace interaction_lane_grid {
namespace ros_glue {

/// Default of ~max_stamp_skew [s]: stamps further than this from the node's clock are rejected.
constexpr double kDefaultMaxStampSkewS = 60.0;

/// Loads and range-checks ~max_stamp_skew [s] (0 disables the check).
/// @throws ParamError naming the parameter when it is not in [0, 1e7].
double loadMaxStampSkew(const ParamSource& pnh);

/// a - b [s] without ros::Duration (which throws beyond its 32-bit range).
inline double secondsBetween(const ros::Time& a, const ros::Time& b) { return a.toSec() - b.toSec(); }

/// A stamp further than `max_skew_s` from `now` (either way). Not checked while `now` is zero (simulated time
/// before the first /clock) or when `max_skew_s` is 0.
std::optional<std::string> checkStamp(const ros::Time& stamp, const ros::Time& now, double max_skew_s);

/// Finite, within the core's coordinate limit, unit quaternion. `field` prefixes the message.
std::optional<std::string> checkPose(const geometry_msgs::Pose& pose, const std::string& field);
/// Every vertex finite and within the coordinate limit, at most core::kMaxPolygonVertices vertices.
std::optional<std::string> checkPolygon(const geometry_msgs::Polygon& polygon, const std::string& field);
/// Sizes (data size = width * height, limits), resolution range, finite unrotated origin.
std::optional<std::string> checkOccupancyGrid(const nav_msgs::OccupancyGrid& grid);
/// Every object's pose, dimensions, velocity and scalars finite and in range.
std::optional<std::string> checkObjects(const TrackedObjectArray& objects);
/// Ego pose, path arrays of equal length, finite stations, and every cell's centre and polygon.
std::optional<std::string> checkAreaOfInterest(const AreaOfInterest& aoi);
/// Every lane's bounds, centerline, widths and scalars finite and in range.
std::optional<std::string> checkLaneMap(const LaneMap& map);

/// Throttles error logs per topic and kind of problem (the problem's text without its numbers), so that each
/// different problem on a topic is reported, and each at most once per period. Thread-safe.
class LogThrottle {
 public:
  explicit LogThrottle(double period_s = 2.0) : period_(period_s) {}
  /// True when a log about `problem` on `topic` may be written now.
  bool allow(const std::string& topic, const std::string& problem);

 private:
  std::chrono::duration<double> period_;
  std::mutex mutex_;
  std::map<std::string, std::chrono::steady_clock::time_point> last_;
};

}  // namespace ros_glue
}  // namespace interaction_lane_grid
