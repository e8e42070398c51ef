#pragma once

// Opt-in (~log_addresses) evidence for zero-copy tests: a nodelet reports the address of every message it
// receives or publishes on ~addresses ("received|published TOPIC STAMP_NS ADDRESS"), so a test can check that a
// subscriber in the same manager got the very object its publisher made.

#include <cstdio>
#include <string>

#include <ros/node_handle.h>
#include <ros/publisher.h>
#include <std_msgs/String.h>

namespace interaction_lane_grid {
namespace ros_glue {

class AddressLog {
 public:
  void init(ros::NodeHandle& private_nh) {
    enabled_ = private_nh.param("log_addresses", false);
    if (enabled_) pub_ = private_nh.advertise<std_msgs::String>("addresses", 100);
  }
  void log(const char* what, const std::string& topic, const ros::Time& stamp, const void* address) {
    if (!enabled_) return;
    char buf[64];
    std::snprintf(buf, sizeof(buf), " %llu %p", static_cast<unsigned long long>(stamp.toNSec()), address);
    std_msgs::String m;
    m.data = std::string(what) + " " + topic + buf;
    pub_.publish(m);
  }

 private:
  bool enabled_ = false;
  ros::Publisher pub_;
};

}  // namespace ros_glue
}  // namespace interaction_lane_grid
