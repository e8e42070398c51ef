#pragma once

// Parameter loading with range checks that name the offending parameter.

#include <cmath>
#include <stdexcept>
#include <string>

#include <ros/node_handle.h>

namespace interaction_lane_grid {
namespace ros_glue {

/// A parameter is out of range; what() names it, its value and the allowed range.
class ParamError : public std::invalid_argument {
 public:
  explicit ParamError(const std::string& what) : std::invalid_argument(what) {}
};

template <typename T>
T param(const ros::NodeHandle& nh, const std::string& name, const T& fallback) {
  T v = fallback;
  nh.param<T>(name, v, fallback);
  return v;
}

inline void requirePositive(const ros::NodeHandle& nh, const std::string& name, double v) {
  if (!(v > 0.0) || !std::isfinite(v)) {
    throw ParamError("parameter " + nh.resolveName(name) + " = " + std::to_string(v) + " must be > 0");
  }
}

inline void requireNonNegative(const ros::NodeHandle& nh, const std::string& name, double v) {
  if (!(v >= 0.0) || !std::isfinite(v)) {
    throw ParamError("parameter " + nh.resolveName(name) + " = " + std::to_string(v) + " must be >= 0");
  }
}

inline void requireInRange(const ros::NodeHandle& nh, const std::string& name, double v, double lo, double hi) {
  if (!(v >= lo && v <= hi)) {
    throw ParamError("parameter " + nh.resolveName(name) + " = " + std::to_string(v) + " must be in [" +
                     std::to_string(lo) + ", " + std::to_string(hi) + "]");
  }
}

inline void requireNonEmpty(const ros::NodeHandle& nh, const std::string& name, const std::string& v) {
  if (v.empty()) throw ParamError("parameter " + nh.resolveName(name) + " must not be empty");
}

/// Runs a core parameter struct's validate() and reports its InvalidArgument as a ParamError naming the node's
/// namespace (the core message names the field).
template <typename CoreParams>
void validateCore(const ros::NodeHandle& pnh, const CoreParams& params) {
  try {
    params.validate();
  } catch (const std::exception& e) {
    throw ParamError(std::string("in ") + pnh.getNamespace() + ": " + e.what());
  }
}

}  // namespace ros_glue
}  // namespace interaction_lane_grid
