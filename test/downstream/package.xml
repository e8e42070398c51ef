<?xml version="1.0"?>
<package format="2">
  <name>ilg_downstream_check</name>
  <version>0.0.0</version>
  <description>A package that uses interaction_lane_grid as another team would (downstream_package_ros_test).</description>
  <maintainer email="dev@example.com">interaction_lane_grid developers</maintainer>
  <license>BSD</license>
  <buildtool_depend>catkin</buildtool_depend>
  <depend>interaction_lane_grid</depend>
</package>
