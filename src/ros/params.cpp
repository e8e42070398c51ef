#include "interaction_lane_grid/ros/params.hpp"

#include <cmath>

namespace interaction_lane_grid {
namespace ros_glue {

using XmlRpc::XmlRpcValue;

bool ParamSource::find(const std::string& name, XmlRpcValue& out) const {
  // "aoi/horizon": member horizon of struct aoi. tree_ is only read (XmlRpcValue has no const member access).
  XmlRpcValue node = tree_;
  std::size_t a = 0;
  while (a <= name.size()) {
    const std::size_t b = std::min(name.find('/', a), name.size());
    const std::string key = name.substr(a, b - a);
    if (!key.empty()) {
      if (node.getType() != XmlRpcValue::TypeStruct || !node.hasMember(key)) return false;
      XmlRpcValue next = node[key];
      node = next;
    }
    a = b + 1;
  }
  out = node;
  return true;
}

bool ParamSource::fromXmlRpc(XmlRpcValue& x, XmlRpcValue& v) {
  v = x;
  return true;
}

bool ParamSource::fromXmlRpc(XmlRpcValue& x, double& v) {
  if (x.getType() == XmlRpcValue::TypeDouble) {
    v = static_cast<double>(x);
  } else if (x.getType() == XmlRpcValue::TypeInt) {
    v = static_cast<int>(x);
  } else {
    return false;
  }
  return true;
}

bool ParamSource::fromXmlRpc(XmlRpcValue& x, float& v) {
  double d = 0.0;
  if (!fromXmlRpc(x, d)) return false;
  v = static_cast<float>(d);
  return true;
}

bool ParamSource::fromXmlRpc(XmlRpcValue& x, int& v) {
  if (x.getType() == XmlRpcValue::TypeInt) {
    v = static_cast<int>(x);
  } else if (x.getType() == XmlRpcValue::TypeDouble) {
    const double d = static_cast<double>(x);
    v = static_cast<int>(std::fmod(d, 1.0) < 0.5 ? std::floor(d) : std::ceil(d));
  } else {
    return false;
  }
  return true;
}

bool ParamSource::fromXmlRpc(XmlRpcValue& x, bool& v) {
  if (x.getType() != XmlRpcValue::TypeBoolean) return false;
  v = static_cast<bool>(x);
  return true;
}

bool ParamSource::fromXmlRpc(XmlRpcValue& x, std::string& v) {
  if (x.getType() != XmlRpcValue::TypeString) return false;
  v = static_cast<std::string>(x);
  return true;
}

}  // namespace ros_glue
}  // namespace interaction_lane_grid
