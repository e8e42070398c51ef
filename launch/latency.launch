<!-- End-to-end latency and CPU at 10 Hz: the whole stack (live time) fed with a scenario bag.
     mode:=transport (default): latency_bench replays the bag from its own process (clouds serialized and sent over
     a socket into the manager). mode:=in_manager: the LatencyPlayer nodelet replays it from inside the manager (zero
     copy, transport out of the figure), looped until `scans` clouds are out, and latency_bench prints its report. -->
<launch>
  <arg name="bag" doc="a simulate_scenario bag"/>
  <arg name="map" default="builtin:t_intersection"/>
  <arg name="goal_lanelet" default="1013"/>
  <arg name="mode" default="transport" doc="transport | in_manager"/>
  <arg name="scans" default="300" doc="in_manager: clouds to publish (the bag is looped)"/>
  <arg name="timeline" default="false" doc="in_manager: also report where each scan's time goes, stage by stage"/>
  <arg name="timeline_csv" default="" doc="in_manager: every stage timeline entry into this CSV file"/>
  <arg name="manager_threads" default="4"/>
  <param name="use_sim_time" value="false"/>
  <include file="$(find interaction_lane_grid)/launch/stack.launch">
    <arg name="map" value="$(arg map)"/>
    <arg name="goal_lanelet" value="$(arg goal_lanelet)"/>
    <arg name="manager_threads" value="$(arg manager_threads)"/>
  </include>
  <group if="$(eval mode == 'transport')">
    <node pkg="interaction_lane_grid" type="latency_bench" name="latency_bench" output="screen" required="true">
      <param name="bag" value="$(arg bag)"/>
    </node>
  </group>
  <group if="$(eval mode == 'in_manager')">
    <node pkg="nodelet" type="nodelet" name="latency_player"
          args="load interaction_lane_grid/LatencyPlayer ilg_manager" output="screen">
      <param name="bag" value="$(arg bag)"/>
      <param name="scans" value="$(arg scans)"/>
      <param name="timeline" value="$(arg timeline)"/>
      <param name="timeline_csv" value="$(arg timeline_csv)"/>
    </node>
    <node pkg="interaction_lane_grid" type="latency_bench" name="latency_bench" output="screen" required="true">
      <param name="in_manager" value="true"/>
    </node>
  </group>
</launch>
