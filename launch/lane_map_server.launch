<!-- The lane-map server in a nodelet manager (its own, or an existing one via manager:=NAME, start_manager:=false). -->
<launch>
  <arg name="map" default="builtin:t_intersection" doc="Lanelet2 OSM file, or builtin:t_intersection|overtaking|roundabout|urban_crossing"/>
  <arg name="origin_lat" default="" doc="origin of the local frame [deg]; empty: the map's geoReference, else its first node"/>
  <arg name="origin_lon" default=""/>
  <arg name="projection" default="auto" doc="auto | latlon | local_xy"/>
  <arg name="goal_lanelet" default="0" doc="goal lanelet id; 0: wait for a goal on /goal (RViz 2D Nav Goal)"/>
  <arg name="map_frame" default="map"/>
  <arg name="base_frame" default="base_link"/>
  <arg name="manager" default="ilg_manager"/>
  <arg name="start_manager" default="true"/>
  <arg name="local_map_radius" default="1000.0"
       doc="lane_map_local: the lanes within this of the ego (+ two rings of relations), re-cut as it drives [m]; 0: not published"/>
  <arg name="local_map_recentre_margin" default="200.0" doc="re-cut when an AOI lane comes this close to its edge [m]"/>
  <arg name="sync_topic" default="" doc="also compute the AOI at the stamp of every message on this topic (the cloud)"/>

  <node if="$(arg start_manager)" pkg="nodelet" type="nodelet" name="$(arg manager)" args="manager" output="screen"/>
  <node pkg="nodelet" type="nodelet" name="lane_map_server"
        args="load interaction_lane_grid/LaneMapServer $(arg manager)" output="screen">
    <rosparam command="load" file="$(find interaction_lane_grid)/config/lane_map_server.yaml"/>
    <param name="map_path" value="$(arg map)"/>
    <param if="$(eval origin_lat != '')" name="origin_lat" value="$(arg origin_lat)" type="double"/>
    <param if="$(eval origin_lon != '')" name="origin_lon" value="$(arg origin_lon)" type="double"/>
    <param name="projection" value="$(arg projection)"/>
    <param name="goal_lanelet" value="$(arg goal_lanelet)" type="int"/>
    <param name="map_frame" value="$(arg map_frame)"/>
    <param name="base_frame" value="$(arg base_frame)"/>
    <param name="sync_topic" value="$(arg sync_topic)"/>
    <param name="local_map_radius" value="$(arg local_map_radius)" type="double"/>
    <param name="local_map_recentre_margin" value="$(arg local_map_recentre_margin)" type="double"/>
    <remap from="goal" to="/move_base_simple/goal"/>
  </node>
</launch>
