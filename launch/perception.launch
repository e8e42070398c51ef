<!-- LiDAR front end: ground segmentation and free space in one nodelet manager, with the ZOE defaults. -->
<launch>
  <arg name="manager" default="ilg_manager"/>
  <arg name="start_manager" default="true"/>
  <arg name="cloud_topic" default="/velodyne_points" doc="sensor_msgs/PointCloud2 from the Velodyne driver"/>
  <arg name="fixed_frame" default="map"/>
  <arg name="base_frame" default="base_link"/>
  <arg name="obstacles_topic" default="points_nonground"
       doc="non-ground cloud of the free space: the Objects nodelet's points_nonground_compensated (moving road users' points at the stamp) when it runs"/>

  <node if="$(arg start_manager)" pkg="nodelet" type="nodelet" name="$(arg manager)" args="manager" output="screen"/>
  <node pkg="nodelet" type="nodelet" name="ground_segmentation"
        args="load interaction_lane_grid/GroundSegmentation $(arg manager)" output="screen">
    <rosparam command="load" file="$(find interaction_lane_grid)/config/ground_segmentation.yaml"/>
    <param name="base_frame" value="$(arg base_frame)"/>
    <param name="fixed_frame" value="$(arg fixed_frame)"/>
    <remap from="velodyne_points" to="$(arg cloud_topic)"/>
  </node>
  <node pkg="nodelet" type="nodelet" name="free_space"
        args="load interaction_lane_grid/FreeSpace $(arg manager)" output="screen">
    <rosparam command="load" file="$(find interaction_lane_grid)/config/free_space.yaml"/>
    <param name="fixed_frame" value="$(arg fixed_frame)"/>
    <remap from="points_nonground" to="$(arg obstacles_topic)"/>
  </node>
</launch>
