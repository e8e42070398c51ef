<!-- The demo: plays a simulated scenario bag (generated if needed) through the whole stack with simulated time,
     writes a text report of the lane grid over time, and opens RViz (rviz:=false for headless). -->
<launch>
  <arg name="scenario" default="t_intersection" doc="a file name in scenarios/ without .yaml"/>
  <arg name="bag" default="$(env HOME)/.ros/interaction_lane_grid/$(arg scenario).bag"
       doc="generated from the scenario when missing or older than it"/>
  <arg name="map" default="builtin:t_intersection"/>
  <arg name="goal_lanelet" default="1013"/>
  <arg name="rviz" default="true"/>
  <arg name="four_panel" default="true" doc="the paper's four-panel view (else one RViz window)"/>
  <arg name="final_panel" default="lane_grid" doc="four-panel view's fourth view: lane_grid or arrival (issue 16)"/>
  <arg name="report" default="" doc="file for the text report (also printed)"/>
  <arg name="rate" default="1.0" doc="playback rate"/>

  <param name="use_sim_time" value="true"/>
  <include file="$(find interaction_lane_grid)/launch/stack.launch">
    <arg name="map" value="$(arg map)"/>
    <arg name="goal_lanelet" value="$(arg goal_lanelet)"/>
    <!-- The watchdog runs on wall time: a slowed bag's scans come 1 / rate times further apart. -->
    <arg name="grid_timeout" value="$(eval 0.3 / float(arg('rate')))"/>
  </include>
  <node pkg="interaction_lane_grid" type="play_scenario.sh" name="player" required="true" output="screen"
        args="$(find interaction_lane_grid)/scenarios/$(arg scenario).yaml $(arg bag) --clock -d 2 -r $(arg rate)"/>
  <node pkg="interaction_lane_grid" type="lane_grid_report" name="report" output="screen">
    <param name="output" value="$(arg report)"/>
  </node>
  <group if="$(arg rviz)">
    <include if="$(arg four_panel)" file="$(find interaction_lane_grid)/launch/four_panel.launch">
      <arg name="final_panel" value="$(arg final_panel)"/>
    </include>
    <node unless="$(arg four_panel)" pkg="rviz" type="rviz" name="rviz" args="-d $(find interaction_lane_grid)/rviz/demo.rviz"/>
  </group>
</launch>
