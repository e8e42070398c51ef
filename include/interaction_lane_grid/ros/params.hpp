#pragma once

// Parameter loading with range checks that name the offending parameter.

#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <ros/node_handle.h>
#include <xmlrpcpp/XmlRpcValue.h>

namespace interaction_lane_grid {
namespace ros_glue {

/// A parameter is out of range; what() names it, its value and the allowed range.
class ParamError : public std::invalid_argument {
 public:
  explicit ParamError(const std::string& what) : std::invalid_argument(what) {}
};

/// Where a stage's parameters come from: a node's private namespace (every nodelet), or a tree of them read from a
/// parameter file without a ROS master (offline_lane_grid: the nodelets' config/*.yaml). One loader per stage reads
/// either (stage_params.hpp), so the nodelets and the offline tool run with the same settings.
class ParamSource {
 public:
  /// The node's parameters, read as ros::NodeHandle::getParam reads them (implicit: a NodeHandle is a source).
  ParamSource(const ros::NodeHandle& nh) : nh_(&nh) {}  // NOLINT(google-explicit-constructor)
  /// A tree of parameters (an XmlRpc struct, nested for names with '/'), named @p ns in messages (e.g. "/objects").
  ParamSource(XmlRpc::XmlRpcValue tree, std::string ns) : tree_(std::move(tree)), ns_(std::move(ns)) {}

  /// False when @p name is absent or of another type (@p v then unspecified).
  template <typename T>
  bool get(const std::string& name, T& v) const {
    if (nh_ != nullptr) return nh_->getParam(name, v);
    XmlRpc::XmlRpcValue x;
    return find(name, x) && fromXmlRpc(x, v);
  }
  /// The parameter's full name, for messages.
  std::string resolveName(const std::string& name) const {
    return nh_ != nullptr ? nh_->resolveName(name) : ns_ + "/" + name;
  }
  std::string getNamespace() const { return nh_ != nullptr ? nh_->getNamespace() : ns_; }

  // roscpp's conversions of a parameter's value (ros::param::get): doubles from ints, ints from doubles rounded.
  static bool fromXmlRpc(XmlRpc::XmlRpcValue& x, XmlRpc::XmlRpcValue& v);
  static bool fromXmlRpc(XmlRpc::XmlRpcValue& x, double& v);
  static bool fromXmlRpc(XmlRpc::XmlRpcValue& x, float& v);
  static bool fromXmlRpc(XmlRpc::XmlRpcValue& x, int& v);
  static bool fromXmlRpc(XmlRpc::XmlRpcValue& x, bool& v);
  static bool fromXmlRpc(XmlRpc::XmlRpcValue& x, std::string& v);
  template <typename T>
  static bool fromXmlRpc(XmlRpc::XmlRpcValue& x, std::vector<T>& v) {
    if (x.getType() != XmlRpc::XmlRpcValue::TypeArray) return false;
    v.resize(static_cast<std::size_t>(x.size()));
    for (int i = 0; i < x.size(); ++i)
      if (!fromXmlRpc(x[i], v[static_cast<std::size_t>(i)])) return false;
    return true;
  }

 private:
  bool find(const std::string& name, XmlRpc::XmlRpcValue& out) const;

  const ros::NodeHandle* nh_ = nullptr;
  XmlRpc::XmlRpcValue tree_;
  std::string ns_;
};

template <typename T>
T param(const ParamSource& src, const std::string& name, const T& fallback) {
  T v = fallback;
  if (!src.get(name, v)) v = fallback;
  return v;
}

inline void requirePositive(const ParamSource& nh, const std::string& name, double v) {
  if (!(v > 0.0) || !std::isfinite(v)) {
    throw ParamError("parameter " + nh.resolveName(name) + " = " + std::to_string(v) + " must be > 0");
  }
}

inline void requireNonNegative(const ParamSource& nh, const std::string& name, double v) {
  if (!(v >= 0.0) || !std::isfinite(v)) {
    throw ParamError("parameter " + nh.resolveName(name) + " = " + std::to_string(v) + " must be >= 0");
  }
}

inline void requireInRange(const ParamSource& nh, const std::string& name, double v, double lo, double hi) {
  if (!(v >= lo && v <= hi)) {
    throw ParamError("parameter " + nh.resolveName(name) + " = " + std::to_string(v) + " must be in [" +
                     std::to_string(lo) + ", " + std::to_string(hi) + "]");
  }
}

inline void requireNonEmpty(const ParamSource& nh, const std::string& name, const std::string& v) {
  if (v.empty()) throw ParamError("parameter " + nh.resolveName(name) + " must not be empty");
}

/// Runs a core parameter struct's validate() and reports its InvalidArgument as a ParamError naming the node's
/// namespace (the core message names the field).
template <typename CoreParams>
void validateCore(const ParamSource& pnh, const CoreParams& params) {
  try {
    params.validate();
  } catch (const std::exception& e) {
    throw ParamError(std::string("in ") + pnh.getNamespace() + ": " + e.what());
  }
}

}  // namespace ros_glue
}  // namespace interaction_lane_grid
