#pragma once

// RViz display of LaneGrid messages (the grid_map way: this class holds the properties and the subscription, a
// LaneGridVisual the Ogre objects of the latest message; RViz calls processMessage on the GUI thread). Cells can be
// selected (RViz's Select tool): LaneGridSelectionHandler shows their details in the Selection panel.

#include <deque>
#include <memory>

#ifndef Q_MOC_RUN
#include <rviz/message_filter_display.h>

#include "interaction_lane_grid/LaneGrid.h"
#include "lane_grid_visual.h"
#endif

namespace rviz {
class BoolProperty;
class EnumProperty;
class FloatProperty;
}  // namespace rviz

namespace interaction_lane_grid {
namespace rviz_plugin {

class LaneGridSelectionHandler;

class LaneGridDisplay : public rviz::MessageFilterDisplay<interaction_lane_grid::LaneGrid> {
  Q_OBJECT
 public:
  LaneGridDisplay();
  ~LaneGridDisplay() override;

 protected:
  void onInitialize() override;
  void reset() override;

 private Q_SLOTS:
  void updateStyle();

 private:
  void processMessage(const interaction_lane_grid::LaneGrid::ConstPtr& msg) override;

  std::unique_ptr<LaneGridVisual> visual_;
  // Declared after visual_ so it goes first: it holds the visual's objects.
  std::unique_ptr<LaneGridSelectionHandler> selection_;
  interaction_lane_grid::LaneGrid::ConstPtr last_;
  std::deque<double> update_ms_;  // GUI-thread time of the last messages [ms], for the "Update" status
  rviz::FloatProperty* alpha_;
  rviz::BoolProperty* show_[6];
  rviz::BoolProperty* outlines_;
  rviz::BoolProperty* summaries_;
  rviz::FloatProperty* summary_size_;
  rviz::EnumProperty* colour_by_;       // the cells' state, or their earliest arrival (issue 16)
  rviz::FloatProperty* arrival_scale_;  // [s]: arrivals from 0 (red) to this (green)
  rviz::BoolProperty* provably_empty_;  // a cross over every provably empty cell
};

}  // namespace rviz_plugin
}  // namespace interaction_lane_grid
