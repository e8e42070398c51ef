<?xml version="1.0"?>
<package format="2">
  <name>interaction_lane_grid</name>
  <version>0.1.0</version>
  <description>
    Interacting lane grid (Sanchez et al.): lane-level areas of interest from a Lanelet2 HD map, characterized
    from LiDAR free space and tracked objects into Free / Occupied / Protected / Safety / Hidden / Unknown cells.
    A ROS-free core library plus zero-copy nodelets.
  </description>
  <maintainer email="ilg-dev@example.com">interaction_lane_grid developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>

  <depend>roscpp</depend>
  <depend>nodelet</depend>
  <depend>pluginlib</depend>
  <depend>std_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>nav_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>visualization_msgs</depend>
  <depend>diagnostic_msgs</depend>
  <depend>diagnostic_updater</depend>
  <depend>dynamic_reconfigure</depend>
  <depend>tf2</depend>
  <depend>tf2_ros</depend>
  <depend>tf2_geometry_msgs</depend>
  <depend>tf2_eigen</depend>
  <depend>tf2_msgs</depend>
  <depend>rosbag</depend>
  <depend>eigen</depend>
  <depend>geos</depend>
  <depend>geographiclib</depend>
  <depend>pugixml</depend>
  <depend>yaml-cpp</depend>
  <build_depend>nlohmann-json-dev</build_depend>
  <depend>rviz</depend>

  <build_depend>message_generation</build_depend>
  <exec_depend>message_runtime</exec_depend>
  <exec_depend>roslaunch</exec_depend>

  <test_depend>rostest</test_depend>
  <test_depend>gtest</test_depend>
  <test_depend>benchmark</test_depend>

  <export>
    <nodelet plugin="${prefix}/nodelet_plugins.xml"/>
    <rviz plugin="${prefix}/rviz_plugins.xml"/>
  </export>
</package>
