<!-- Demo on the embedded T-intersection map: lane-map server, a fixed ego pose, and a printed summary of the
     map and the intended path. The launch ends when the summary has been printed. -->
<launch>
  <arg name="map" default="builtin:t_intersection"/>
  <arg name="ego_x" default="3.5" doc="ego position in the map frame [m]"/>
  <arg name="ego_y" default="-22.0"/>
  <arg name="ego_yaw" default="1.5708" doc="ego heading [rad]"/>
  <arg name="goal_lanelet" default="1013"/>

  <include file="$(find interaction_lane_grid)/launch/lane_map_server.launch">
    <arg name="map" value="$(arg map)"/>
    <arg name="goal_lanelet" value="$(arg goal_lanelet)"/>
  </include>
  <node pkg="interaction_lane_grid" type="ego_pose_publisher" name="ego_pose">
    <param name="x" value="$(arg ego_x)"/>
    <param name="y" value="$(arg ego_y)"/>
    <param name="yaw" value="$(arg ego_yaw)"/>
  </node>
  <node pkg="interaction_lane_grid" type="lane_map_summary" name="summary" output="screen" required="true"/>
</launch>
