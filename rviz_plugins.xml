<library path="lib/libinteraction_lane_grid_rviz">
  <class name="interaction_lane_grid/LaneGrid" type="interaction_lane_grid::rviz_plugin::LaneGridDisplay"
         base_class_type="rviz::Display">
    <description>Cells of the interacting lane grid in the paper's palette, lane outlines by interaction type, and
      the per-lane summaries.</description>
    <message_type>interaction_lane_grid/LaneGrid</message_type>
  </class>
  <class name="interaction_lane_grid/AreaOfInterest" type="interaction_lane_grid::rviz_plugin::AoiDisplay"
         base_class_type="rviz::Display">
    <description>Lanes of the area of interest by interaction type and order, optional cell borders.</description>
    <message_type>interaction_lane_grid/AreaOfInterest</message_type>
  </class>
</library>
