<!-- End-to-end latency and CPU at 10 Hz: the whole stack (live time) and latency_bench replaying a scenario bag. -->
<launch>
  <arg name="bag" doc="a simulate_scenario bag"/>
  <arg name="map" default="builtin:t_intersection"/>
  <arg name="goal_lanelet" default="1013"/>
  <param name="use_sim_time" value="false"/>
  <include file="$(find interaction_lane_grid)/launch/stack.launch">
    <arg name="map" value="$(arg map)"/>
    <arg name="goal_lanelet" value="$(arg goal_lanelet)"/>
  </include>
  <node pkg="interaction_lane_grid" type="latency_bench" name="latency_bench" output="screen" required="true">
    <param name="bag" value="$(arg bag)"/>
  </node>
</launch>
