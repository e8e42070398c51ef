<library path="lib/libinteraction_lane_grid_nodelets">
  <class name="interaction_lane_grid/LaneMapServer" type="interaction_lane_grid::LaneMapServerNodelet"
         base_class_type="nodelet::Nodelet">
    <description>Loads a Lanelet2 map, publishes it (LaneMap, markers) latched, and the ego's intended path from tf.</description>
  </class>
  <class name="interaction_lane_grid/GridCharacterizer" type="interaction_lane_grid::GridCharacterizerNodelet"
         base_class_type="nodelet::Nodelet">
    <description>Characterizes the AOI's cells from the occupancy grid, field of view and objects; publishes LaneGrid.</description>
  </class>
  <class name="interaction_lane_grid/GroundSegmentation" type="interaction_lane_grid::GroundSegmentationNodelet"
         base_class_type="nodelet::Nodelet">
    <description>Splits Velodyne clouds into ground and non-ground clouds (polar-grid plane fits, gravity from tf).</description>
  </class>
  <class name="interaction_lane_grid/FreeSpace" type="interaction_lane_grid::FreeSpaceNodelet"
         base_class_type="nodelet::Nodelet">
    <description>Occupancy grid, free-space polygon and field of view from the ground / non-ground clouds.</description>
  </class>
  <class name="interaction_lane_grid/Objects" type="interaction_lane_grid::ObjectsNodelet"
         base_class_type="nodelet::Nodelet">
    <description>Clusters the non-ground cloud and tracks road users; publishes TrackedObjectArray.</description>
  </class>
  <class name="interaction_lane_grid/LatencyPlayer" type="interaction_lane_grid::LatencyPlayerNodelet"
         base_class_type="nodelet::Nodelet">
    <description>Benchmark only: replays a scenario bag from inside the manager and reports the end-to-end latency.</description>
  </class>
</library>
