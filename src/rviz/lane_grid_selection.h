#pragma once

// Cell details in RViz's selection panel. One handler for the whole grid (no Ogre object per cell): RViz's first
// pick pass finds that the grid was hit; the second pass (needsAdditionalRenderPass) draws the shown cells in the
// colours of their pick ids, and RViz hands back every id under the selected pixels as Picked::extra_handles, the
// way it picks single points of a cloud. The ids resolve against the message on screen (ros_glue::cellForPickId);
// the panel shows that message's values of the cell, "lane L cell I" with state, fractions, s-range, distance and
// object ids.

#include <map>
#include <string>
#include <vector>

#ifndef Q_MOC_RUN
#include <rviz/selection/selection_handler.h>

#include "interaction_lane_grid/ros/lane_grid_cells.hpp"
#endif

namespace interaction_lane_grid {
namespace rviz_plugin {

class LaneGridVisual;

class LaneGridSelectionHandler : public rviz::SelectionHandler {
 public:
  LaneGridSelectionHandler(LaneGridVisual* visual, rviz::DisplayContext* context);
  ~LaneGridSelectionHandler() override;

  /// Registers the visual's objects again: they get new renderables with every message, and the pick handle
  /// lives on the renderables.
  void trackVisual();

  bool needsAdditionalRenderPass(uint32_t pass) override { return pass < 2; }
  void preRenderPass(uint32_t pass) override;
  void postRenderPass(uint32_t pass) override;
  void onSelect(const rviz::Picked& obj) override;
  void onDeselect(const rviz::Picked& obj) override;
  void createProperties(const rviz::Picked& obj, rviz::Property* parent_property) override;
  void destroyProperties(const rviz::Picked& obj, rviz::Property* parent_property) override;
  void getAABBs(const rviz::Picked& obj, rviz::V_AABB& aabbs) override;

 private:
  // What the panel shows of a selected cell: its values when it was picked (ids are only valid for the message
  // that was on screen then).
  struct SelectedCell {
    std::string title;
    std::string state;
    std::string stamp;
    std::vector<ros_glue::CellDetail> details;
    Ogre::AxisAlignedBox box;
  };

  LaneGridVisual* visual_;
  std::map<uint64_t, SelectedCell> selected_;   // by pick id
  std::map<uint64_t, rviz::Property*> groups_;  // by pick id; owned by the selection panel's tree
};

}  // namespace rviz_plugin
}  // namespace interaction_lane_grid
