<!-- The paper's figure 6 as four RViz windows tiled 2 x 2 (700 x 450 each): 1 operational (cloud, free space),
     2 tactical (AOI), 3 strategic (intended path and interacting lanes), 4 the characterized lane grid. The ego is
     the blue box in every panel; the cameras follow it top-down. -->
<launch>
  <node pkg="rviz" type="rviz" name="rviz_operational" args="-d $(find interaction_lane_grid)/rviz/four_panel_1_operational.rviz"/>
  <node pkg="rviz" type="rviz" name="rviz_tactical" args="-d $(find interaction_lane_grid)/rviz/four_panel_2_tactical.rviz"/>
  <node pkg="rviz" type="rviz" name="rviz_strategic" args="-d $(find interaction_lane_grid)/rviz/four_panel_3_strategic.rviz"/>
  <node pkg="rviz" type="rviz" name="rviz_lane_grid" args="-d $(find interaction_lane_grid)/rviz/four_panel_4_lane_grid.rviz"/>
</launch>
