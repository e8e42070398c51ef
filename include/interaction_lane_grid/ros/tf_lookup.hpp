#pragma once

// A tf lookup as the nodelets need it: the transform, or std::nullopt with a message naming both frames. No exception
// leaves: tf2's own and the std::runtime_error of ros::Time arithmetic on an out-of-range stamp. Waiting for a
// transform (in wall time, across a jump back in time) is NodeletCommon::lookupStamped's.

#include <exception>
#include <optional>
#include <string>

#include <geometry_msgs/TransformStamped.h>
#include <tf2_ros/buffer.h>

namespace interaction_lane_grid {
namespace ros_glue {

/// The transform taking points from `source` into `target` at `stamp`, as tf2 stamps it (no waiting).
inline std::optional<geometry_msgs::TransformStamped> lookupTransformStamped(const tf2_ros::Buffer& tf,
                                                                             const std::string& target,
                                                                             const std::string& source,
                                                                             const ros::Time& stamp,
                                                                             std::string* error) {
  try {
    return tf.lookupTransform(target, source, stamp);
  } catch (const tf2::TransformException& e) {
    if (error != nullptr) *error = "no transform " + source + " -> " + target + ": " + e.what();
    return std::nullopt;
  } catch (const std::exception& e) {
    // ros::Time / ros::Duration arithmetic inside tf2 throws std::runtime_error on a stamp whose distance to the
    // buffer's times leaves the 32-bit range (e.g. year 2096).
    if (error != nullptr) {
      *error =
          "no transform " + source + " -> " + target + " at stamp " + std::to_string(stamp.toSec()) + ": " + e.what();
    }
    return std::nullopt;
  }
}

}  // namespace ros_glue
}  // namespace interaction_lane_grid
