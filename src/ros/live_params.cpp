#include "interaction_lane_grid/ros/live_params.hpp"

#include <cmath>
#include <limits>
#include <utility>

#include <dynamic_reconfigure/ConfigDescription.h>

namespace interaction_lane_grid {
namespace ros_glue {

namespace {

const char* typeName(LiveParam::Type t) {
  switch (t) {
    case LiveParam::Type::kInt:
      return "int";
    case LiveParam::Type::kBool:
      return "bool";
    case LiveParam::Type::kDouble:
      break;
  }
  return "double";
}

// Sets tree[a][b][c] for name "a/b/c", creating the structs on the way.
void setNested(XmlRpc::XmlRpcValue& tree, const std::string& name, const XmlRpc::XmlRpcValue& v) {
  const std::size_t slash = name.find('/');
  if (tree.getType() != XmlRpc::XmlRpcValue::TypeStruct) tree = XmlRpc::XmlRpcValue();
  if (slash == std::string::npos) {
    tree[name] = v;
    return;
  }
  setNested(tree[name.substr(0, slash)], name.substr(slash + 1), v);
}

template <typename P, typename V>
void add(std::vector<P>& into, const std::string& name, V value) {
  P p;
  p.name = name;
  p.value = value;
  into.push_back(p);
}

// Config with one value per parameter of @p params (the open range's ends for min / max: the loader checks).
dynamic_reconfigure::Config fill(const std::vector<LiveParam>& params, double d, bool b, int i) {
  dynamic_reconfigure::Config c;
  for (const auto& p : params) {
    switch (p.type) {
      case LiveParam::Type::kDouble:
        add(c.doubles, p.name, d);
        break;
      case LiveParam::Type::kInt:
        add(c.ints, p.name, i);
        break;
      case LiveParam::Type::kBool:
        add(c.bools, p.name, b);
        break;
    }
  }
  dynamic_reconfigure::GroupState g;
  g.name = "Default";
  g.state = true;
  g.id = 0;
  g.parent = 0;
  c.groups.push_back(g);
  return c;
}

}  // namespace

LiveParams::LiveParams(const ros::NodeHandle& pnh, std::vector<LiveParam> params, Apply apply)
    : pnh_(pnh), params_(std::move(params)), apply_(std::move(apply)) {
  descriptions_pub_ = pnh_.advertise<dynamic_reconfigure::ConfigDescription>("parameter_descriptions", 1, true);
  updates_pub_ = pnh_.advertise<dynamic_reconfigure::Config>("parameter_updates", 1, true);
  dynamic_reconfigure::ConfigDescription d;
  dynamic_reconfigure::Group g;
  g.name = "Default";
  g.type = "";
  g.id = 0;
  g.parent = 0;
  for (const auto& p : params_) {
    dynamic_reconfigure::ParamDescription pd;
    pd.name = p.name;
    pd.type = typeName(p.type);
    pd.level = 0;
    pd.description = p.description + " (range: the start-up check; an out-of-range value is rejected)";
    pd.edit_method = "";
    g.parameters.push_back(pd);
  }
  d.groups.push_back(g);
  // The ranges are the loader's (checked on every request), not repeated here: the widest the types hold.
  const double big = 1e9;
  d.max = fill(params_, big, true, std::numeric_limits<int>::max());
  d.min = fill(params_, -big, false, std::numeric_limits<int>::min());
  d.dflt = current();
  descriptions_pub_.publish(d);
  updates_pub_.publish(current());
  service_ = pnh_.advertiseService("set_parameters", &LiveParams::onSet, this);
}

std::string LiveParams::lastError() const {
  std::lock_guard<std::mutex> l(mutex_);
  return last_error_;
}

dynamic_reconfigure::Config LiveParams::current() const {
  dynamic_reconfigure::Config c = fill(params_, 0.0, false, 0);
  std::size_t di = 0, ii = 0, bi = 0;
  for (const auto& p : params_) {
    const double v = p.value();
    switch (p.type) {
      case LiveParam::Type::kDouble:
        c.doubles[di++].value = v;
        break;
      case LiveParam::Type::kInt:
        c.ints[ii++].value = static_cast<int>(std::lround(v));
        break;
      case LiveParam::Type::kBool:
        c.bools[bi++].value = v != 0.0;
        break;
    }
  }
  return c;
}

bool LiveParams::onSet(dynamic_reconfigure::Reconfigure::Request& req,
                       dynamic_reconfigure::Reconfigure::Response& res) {
  std::lock_guard<std::mutex> l(mutex_);
  // The node's private parameters as they are, with the request's values over them: what the loader would read at
  // start-up with these values set.
  XmlRpc::XmlRpcValue tree;
  if (!pnh_.getParam(pnh_.getNamespace(), tree) || tree.getType() != XmlRpc::XmlRpcValue::TypeStruct) {
    tree = XmlRpc::XmlRpcValue();
    tree["_"] = 0;  // an empty struct
  }
  std::vector<std::pair<std::string, XmlRpc::XmlRpcValue>> changes;
  std::string unknown;
  auto known = [this](const std::string& name) {
    for (const auto& p : params_)
      if (p.name == name) return true;
    return false;
  };
  for (const auto& d : req.config.doubles) {
    if (!known(d.name)) unknown += " " + d.name;
    changes.emplace_back(d.name, XmlRpc::XmlRpcValue(d.value));
  }
  for (const auto& i : req.config.ints) {
    if (!known(i.name)) unknown += " " + i.name;
    changes.emplace_back(i.name, XmlRpc::XmlRpcValue(i.value));
  }
  for (const auto& b : req.config.bools) {
    if (!known(b.name)) unknown += " " + b.name;
    changes.emplace_back(b.name, XmlRpc::XmlRpcValue(static_cast<bool>(b.value)));
  }
  for (const auto& s : req.config.strs) unknown += " " + s.name;
  std::string error;
  if (!unknown.empty()) {
    error = "not live parameters of " + pnh_.getNamespace() + ":" + unknown;
  } else {
    for (const auto& [name, v] : changes) setNested(tree, name, v);
    try {
      apply_(ParamSource(tree, pnh_.getNamespace()));
    } catch (const std::exception& e) {  // ParamError from the loader, core::Error from a stage
      error = e.what();
    }
  }
  if (error.empty()) {
    for (auto& [name, v] : changes) pnh_.setParam(name, v);
    ROS_INFO("%s: %zu parameter(s) reconfigured", pnh_.getNamespace().c_str(), changes.size());
  } else {
    ROS_ERROR("%s: reconfigure rejected, nothing changed: %s", pnh_.getNamespace().c_str(), error.c_str());
  }
  last_error_ = error;
  res.config = current();
  updates_pub_.publish(res.config);
  if (!error.empty()) {
    dynamic_reconfigure::StrParameter s;
    s.name = "rejected";
    s.value = error;
    res.config.strs.push_back(s);
  }
  return true;
}

}  // namespace ros_glue
}  // namespace interaction_lane_grid
