<!-- The paper's figure 6 in one window (four_panel_view, src/rviz/four_panel_view/): four views 2 x 2 on a
     1400 x 900 screen, each about 700 x 428 with its own displays and camera from rviz/four_panel_*.rviz: 1 operational
     (cloud, free space), 2 tactical (AOI), 3 strategic (intended path and interacting lanes), 4 the characterized lane
     grid. The ego is the blue box in every view; the cameras follow it top-down. Each .rviz also opens in plain rviz
     (rviz -d FILE) to edit one view with its Displays panel. -->
<launch>
  <arg name="width" default="1400" doc="the window [px]"/>
  <arg name="height" default="900" doc="the window [px]"/>
  <arg name="final_panel" default="lane_grid"
       doc="the fourth view: lane_grid (cells by state) or arrival (cells by earliest arrival, provably empty crossed)"/>
  <node pkg="interaction_lane_grid" type="four_panel_view" name="four_panel_view" launch-prefix="$(optenv ILG_VIEW_PREFIX)"
        args="$(find interaction_lane_grid)/rviz/four_panel_1_operational.rviz
              $(find interaction_lane_grid)/rviz/four_panel_2_tactical.rviz
              $(find interaction_lane_grid)/rviz/four_panel_3_strategic.rviz
              $(find interaction_lane_grid)/rviz/four_panel_4_$(arg final_panel).rviz">
    <param name="width" value="$(arg width)"/>
    <param name="height" value="$(arg height)"/>
  </node>
</launch>
