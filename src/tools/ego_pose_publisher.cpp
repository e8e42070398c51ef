// ego_pose_publisher: broadcasts a fixed transform frame_id -> child_frame_id (params ~x, ~y, ~z [m], ~roll,
// ~pitch, ~yaw [rad]). Default map -> base_link at ~rate [Hz] on /tf, for demos and tests without a localization
// source; with ~static true it is published once, latched, on /tf_static (e.g. base_link -> velodyne, the sensor
// mounting), as tf2's static_transform_publisher does.

#include <cmath>
#include <string>

#include <geometry_msgs/TransformStamped.h>
#include <ros/ros.h>
#include <tf2/LinearMath/Quaternion.h>
#include <tf2_ros/static_transform_broadcaster.h>
#include <tf2_ros/transform_broadcaster.h>

int main(int argc, char** argv) {
  ros::init(argc, argv, "ego_pose_publisher");
  ros::NodeHandle pnh("~");
  const double x = pnh.param("x", 0.0), y = pnh.param("y", 0.0), z = pnh.param("z", 0.0);
  const double roll = pnh.param("roll", 0.0), pitch = pnh.param("pitch", 0.0), yaw = pnh.param("yaw", 0.0);
  const double rate = pnh.param("rate", 50.0);
  const bool is_static = pnh.param("static", false);
  const std::string parent = pnh.param<std::string>("frame_id", "map");
  const std::string child = pnh.param<std::string>("child_frame_id", "base_link");
  for (double v : {x, y, z, roll, pitch, yaw}) {
    if (!std::isfinite(v)) {
      ROS_ERROR("ego_pose_publisher: ~x, ~y, ~z, ~roll, ~pitch, ~yaw must be finite");
      return 1;
    }
  }
  if (!is_static && !(rate > 0.0)) {
    ROS_ERROR("ego_pose_publisher: ~rate must be > 0, got %f", rate);
    return 1;
  }
  geometry_msgs::TransformStamped t;
  t.header.frame_id = parent;
  t.child_frame_id = child;
  t.transform.translation.x = x;
  t.transform.translation.y = y;
  t.transform.translation.z = z;
  tf2::Quaternion q;
  q.setRPY(roll, pitch, yaw);
  t.transform.rotation.x = q.x();
  t.transform.rotation.y = q.y();
  t.transform.rotation.z = q.z();
  t.transform.rotation.w = q.w();
  if (is_static) {
    tf2_ros::StaticTransformBroadcaster sb;
    t.header.stamp = ros::Time::now();
    sb.sendTransform(t);
    ros::spin();
    return 0;
  }
  tf2_ros::TransformBroadcaster br;
  ros::Rate r(rate);
  while (ros::ok()) {
    t.header.stamp = ros::Time::now();
    br.sendTransform(t);
    ros::spinOnce();
    r.sleep();
  }
  return 0;
}
