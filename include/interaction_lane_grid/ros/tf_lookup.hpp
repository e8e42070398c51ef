#pragma once

// tf lookups as the nodelets need them: an Eigen isometry, or std::nullopt with a message naming both frames. No
// exception leaves: tf2's own and the std::runtime_error of ros::Time arithmetic on an out-of-range stamp.

#include <exception>
#include <optional>
#include <string>

#include <tf2_eigen/tf2_eigen.h>
#include <tf2_ros/buffer.h>
#include <Eigen/Geometry>

namespace interaction_lane_grid {
namespace ros_glue {

/// Transform taking points from `source` into `target` at `stamp` (waiting up to `timeout_s` [s]).
inline std::optional<Eigen::Isometry3d> lookupIsometry(const tf2_ros::Buffer& tf, const std::string& target,
                                                       const std::string& source, const ros::Time& stamp,
                                                       double timeout_s, std::string* error) {
  if (source == target) return Eigen::Isometry3d::Identity();
  try {
    return tf2::transformToEigen(tf.lookupTransform(target, source, stamp, ros::Duration(timeout_s)));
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
