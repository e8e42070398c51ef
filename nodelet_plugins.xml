<library path="lib/libinteraction_lane_grid_nodelets">
  <class name="interaction_lane_grid/LaneMapServer" type="interaction_lane_grid::LaneMapServerNodelet"
         base_class_type="nodelet::Nodelet">
    <description>Loads a Lanelet2 map, publishes it (LaneMap, markers) latched, and the ego's intended path from tf.</description>
  </class>
</library>
