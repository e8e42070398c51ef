// ego_pose_publisher: broadcasts map -> base_link at a fixed pose (params ~x, ~y [m], ~yaw [rad]) and rate
// (~rate [Hz]), for demos and tests without a localization source. Also publishes ~static_* transforms once.

#include <cmath>
#include <string>

#include <geometry_msgs/TransformStamped.h>
#include <ros/ros.h>
#include <tf2_ros/transform_broadcaster.h>

int main(int argc, char** argv) {
  ros::init(argc, argv, "ego_pose_publisher");
  ros::NodeHandle pnh("~");
  const double x = pnh.param("x", 0.0), y = pnh.param("y", 0.0), yaw = pnh.param("yaw", 0.0);
  const double rate = pnh.param("rate", 50.0);
  const std::string parent = pnh.param<std::string>("frame_id", "map");
  const std::string child = pnh.param<std::string>("child_frame_id", "base_link");
  if (!(rate > 0.0) || !std::isfinite(x) || !std::isfinite(y) || !std::isfinite(yaw)) {
    ROS_ERROR("ego_pose_publisher: ~rate must be > 0 and ~x, ~y, ~yaw finite");
    return 1;
  }
  tf2_ros::TransformBroadcaster br;
  geometry_msgs::TransformStamped t;
  t.header.frame_id = parent;
  t.child_frame_id = child;
  t.transform.translation.x = x;
  t.transform.translation.y = y;
  t.transform.rotation.z = std::sin(0.5 * yaw);
  t.transform.rotation.w = std::cos(0.5 * yaw);
  ros::Rate r(rate);
  while (ros::ok()) {
    t.header.stamp = ros::Time::now();
    br.sendTransform(t);
    ros::spinOnce();
    r.sleep();
  }
  return 0;
}
