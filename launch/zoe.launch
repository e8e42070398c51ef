<!-- The stack on the Renault ZOE: live /velodyne_points from the roof VLP-32C driver, map -> base_link from the
     RTK-INS driver's tf, the sensor mounting as a static transform (publish_mount:=false when the car's own tf
     has it), and the paper's parameters (100 m horizon, 1 m cells, a = -6 m/s^2: the defaults in config/; the ego
     body filter's footprint in config/objects.yaml). -->
<launch>
  <arg name="map" doc="the HD map (Lanelet2 OSM)"/>
  <arg name="origin_lat" default=""/>
  <arg name="origin_lon" default=""/>
  <arg name="goal_lanelet" default="0" doc="0: wait for a goal on /move_base_simple/goal"/>
  <arg name="cloud_topic" default="/velodyne_points"/>
  <arg name="base_frame" default="base_link"/>
  <arg name="sensor_frame" default="velodyne"/>
  <arg name="publish_mount" default="true"
       doc="publish base_frame -> sensor_frame from the mount_* arguments; false when the car publishes its own"/>
  <!-- VLP-32C roof mounting on the ZOE, relative to base_link [m, rad] (with publish_mount only). -->
  <arg name="mount_x" default="1.0"/>
  <arg name="mount_y" default="0.0"/>
  <arg name="mount_z" default="1.85"/>
  <arg name="mount_roll" default="0.0"/>
  <arg name="mount_pitch" default="0.0"/>
  <arg name="mount_yaw" default="0.0"/>

  <node if="$(arg publish_mount)" pkg="interaction_lane_grid" type="ego_pose_publisher" name="velodyne_mount">
    <param name="static" value="true"/>
    <param name="frame_id" value="$(arg base_frame)"/>
    <param name="child_frame_id" value="$(arg sensor_frame)"/>
    <param name="x" value="$(arg mount_x)"/>
    <param name="y" value="$(arg mount_y)"/>
    <param name="z" value="$(arg mount_z)"/>
    <param name="roll" value="$(arg mount_roll)"/>
    <param name="pitch" value="$(arg mount_pitch)"/>
    <param name="yaw" value="$(arg mount_yaw)"/>
  </node>
  <include file="$(find interaction_lane_grid)/launch/stack.launch">
    <arg name="map" value="$(arg map)"/>
    <arg name="origin_lat" value="$(arg origin_lat)"/>
    <arg name="origin_lon" value="$(arg origin_lon)"/>
    <arg name="goal_lanelet" value="$(arg goal_lanelet)"/>
    <arg name="cloud_topic" value="$(arg cloud_topic)"/>
    <arg name="base_frame" value="$(arg base_frame)"/>
  </include>
</launch>
