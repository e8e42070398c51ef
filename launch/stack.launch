<!-- The whole stack in one nodelet manager: lane-map server (map, intended path, AOI), ground segmentation,
     free space, objects, grid characterizer. Topics are relative to the launch namespace. -->
<launch>
  <arg name="map" default="builtin:t_intersection" doc="Lanelet2 OSM file or builtin:NAME"/>
  <arg name="origin_lat" default=""/>
  <arg name="origin_lon" default=""/>
  <arg name="goal_lanelet" default="0" doc="0: wait for a goal on /move_base_simple/goal"/>
  <arg name="cloud_topic" default="/velodyne_points"/>
  <arg name="map_frame" default="map"/>
  <arg name="base_frame" default="base_link"/>
  <arg name="objects_topic" default="objects" doc="TrackedObjectArray the characterizer uses (any detector)"/>
  <arg name="tracker" default="true" doc="run the LiDAR objects nodelet (publishes 'objects')"/>
  <arg name="manager" default="ilg_manager"/>
  <arg name="local_map_radius" default="1000.0"
       doc="the characterizer takes lane_map_local, the map within this of the ego [m]; 0: the whole lane_map"/>
  <arg name="local_map_recentre_margin" default="200.0" doc="lane_map_local is re-cut when the AOI comes this close to its edge [m]"/>
  <arg name="manager_threads" default="4"/>
  <arg name="grid_timeout" default="0.3"
       doc="wall time without a grid before the characterizer publishes NO_OUTPUT [s]; a bag played at rate r wants 0.3 / r"/>

  <node pkg="nodelet" type="nodelet" name="$(arg manager)" args="manager" output="screen">
    <param name="num_worker_threads" value="$(arg manager_threads)"/>
  </node>
  <include file="$(find interaction_lane_grid)/launch/lane_map_server.launch">
    <arg name="map" value="$(arg map)"/>
    <arg name="origin_lat" value="$(arg origin_lat)"/>
    <arg name="origin_lon" value="$(arg origin_lon)"/>
    <arg name="goal_lanelet" value="$(arg goal_lanelet)"/>
    <arg name="map_frame" value="$(arg map_frame)"/>
    <arg name="base_frame" value="$(arg base_frame)"/>
    <arg name="manager" value="$(arg manager)"/>
    <arg name="start_manager" value="false"/>
    <arg name="sync_topic" value="$(arg cloud_topic)"/>
    <arg name="local_map_radius" value="$(arg local_map_radius)"/>
    <arg name="local_map_recentre_margin" value="$(arg local_map_recentre_margin)"/>
  </include>
  <include file="$(find interaction_lane_grid)/launch/perception.launch">
    <arg name="manager" value="$(arg manager)"/>
    <arg name="start_manager" value="false"/>
    <arg name="cloud_topic" value="$(arg cloud_topic)"/>
    <arg name="fixed_frame" value="$(arg map_frame)"/>
    <arg name="base_frame" value="$(arg base_frame)"/>
    <arg name="obstacles_topic"
         value="$(eval 'points_nonground_compensated' if arg('tracker') else 'points_nonground')"/>
  </include>
  <node if="$(arg tracker)" pkg="nodelet" type="nodelet" name="objects"
        args="load interaction_lane_grid/Objects $(arg manager)" output="screen">
    <rosparam command="load" file="$(find interaction_lane_grid)/config/objects.yaml"/>
    <param name="fixed_frame" value="$(arg map_frame)"/>
    <param name="base_frame" value="$(arg base_frame)"/>
  </node>
  <node pkg="nodelet" type="nodelet" name="grid_characterizer"
        args="load interaction_lane_grid/GridCharacterizer $(arg manager)" output="screen">
    <rosparam command="load" file="$(find interaction_lane_grid)/config/grid_characterizer.yaml"/>
    <param name="grid_timeout" value="$(arg grid_timeout)"/>
    <remap from="objects" to="$(arg objects_topic)"/>
    <remap if="$(eval float(local_map_radius) > 0)" from="lane_map" to="lane_map_local"/>
  </node>
</launch>
