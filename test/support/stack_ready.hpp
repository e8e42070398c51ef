#pragma once

// Waits until the stack's nodelet manager is wired up: every topic the stack passes between its own nodelets has a
// live incoming connection in the manager (asked through the node's getBusInfo, the call rosnode info uses). On a
// loaded machine the master can take seconds to tell publishers about subscribers; a bag played before that is
// partly lost (a whole run's first seconds without output), and a fixed sleep cannot know how long to wait.

#include <map>
#include <set>
#include <string>
#include <vector>

#include <ros/master.h>
#include <ros/network.h>
#include <ros/ros.h>
#include <xmlrpcpp/XmlRpc.h>

namespace ilg_test {

/// Topics with an incoming connection of `node` ("/ilg_manager"); empty when the node cannot be asked.
inline std::set<std::string> connectedInputs(const std::string& node) {
  std::set<std::string> topics;
  XmlRpc::XmlRpcValue req, res, payload;
  req[0] = ros::this_node::getName();
  req[1] = node;
  if (!ros::master::execute("lookupNode", req, res, payload, false)) return topics;
  std::string host;
  uint32_t port = 0;
  if (!ros::network::splitURI(static_cast<std::string>(payload), host, port)) return topics;
  XmlRpc::XmlRpcClient client(host.c_str(), static_cast<int>(port), "/");
  XmlRpc::XmlRpcValue args, result;
  args[0] = ros::this_node::getName();
  if (!client.execute("getBusInfo", args, result) || result.getType() != XmlRpc::XmlRpcValue::TypeArray ||
      result.size() < 3 || result[2].getType() != XmlRpc::XmlRpcValue::TypeArray) {
    return topics;
  }
  // Each entry: [connection id, destination, direction, transport, topic, connected, ...].
  for (int i = 0; i < result[2].size(); ++i) {
    XmlRpc::XmlRpcValue& c = result[2][i];
    if (c.getType() != XmlRpc::XmlRpcValue::TypeArray || c.size() < 6) continue;
    if (c[2].getType() != XmlRpc::XmlRpcValue::TypeString || static_cast<std::string>(c[2]) != "i") continue;
    if (c[5].getType() == XmlRpc::XmlRpcValue::TypeBoolean && !static_cast<bool>(c[5])) continue;
    topics.insert(static_cast<std::string>(c[4]));
  }
  return topics;
}

/// The topics the nodelets of stack.launch pass to each other (launch/stack.launch's default names; the characterizer
/// takes the map around the ego, lane_map_local).
inline std::vector<std::string> stackInternalTopics() {
  return {"/points_ground",    "/points_nonground", "/points_nonground_compensated",
          "/occupancy_grid",   "/field_of_view",    "/objects",
          "/area_of_interest", "/lane_map_local"};
}

/// Waits (wall time) until `node` has incoming connections on every topic; false and the missing ones on timeout.
inline bool waitForStackConnections(const std::string& node, const std::vector<std::string>& topics, double timeout_s,
                                    std::string* missing) {
  const ros::WallTime end = ros::WallTime::now() + ros::WallDuration(timeout_s);
  while (true) {
    const std::set<std::string> have = connectedInputs(node);
    std::string miss;
    for (const auto& t : topics)
      if (!have.count(t)) miss += (miss.empty() ? "" : ", ") + t;
    if (miss.empty()) return true;
    if (ros::WallTime::now() > end) {
      if (missing) *missing = miss;
      return false;
    }
    ros::WallDuration(0.1).sleep();
  }
}

}  // namespace ilg_test
