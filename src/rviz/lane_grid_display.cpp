#include "lane_grid_display.h"

#include <algorithm>
#include <chrono>

#include <OgreSceneManager.h>
#include <OgreSceneNode.h>
#include <rviz/properties/bool_property.h>
#include <rviz/properties/enum_property.h>
#include <rviz/properties/float_property.h>
#include <pluginlib/class_list_macros.hpp>

#include "display_util.h"
#include "lane_grid_selection.h"

namespace interaction_lane_grid {
namespace rviz_plugin {

LaneGridDisplay::LaneGridDisplay() {
  alpha_ = makeAlphaProperty(this, 0.8f, "Opacity of the cells.", SLOT(updateStyle()));
  static const char* names[6] = {"Free", "Occupied", "Protected", "Safety", "Hidden", "Unknown"};
  // The legend: what each state means (the paper's palette).
  static const char* meanings[6] = {
      "free (green): seen free of road users; near the car, free of road users taller than the free-space stage's "
      "min_road_user_height",
      "occupied (brown): a road user or obstacle is there",
      "protected (purple): behind a road user that blocks the lane, nothing can come from there",
      "safety (orange): the area a moving road user needs to stop",
      "hidden (red): inside the sensor's field of view but not observed because something occludes it",
      "unknown (black): outside the sensor's field of view (beyond where its beams reach the road, under the car, "
      "blind sectors)"};
  for (int s = 0; s < 6; ++s) {
    show_[s] = new rviz::BoolProperty(QString("Show ") + names[s], true,
                                      QString("Draw cells in state ") + names[s] + ": " + meanings[s] + ".", this,
                                      SLOT(updateStyle()));
  }
  outlines_ = new rviz::BoolProperty("Lane outlines", true,
                                     "Cell borders coloured by interaction type (keeping blue, changing cyan, "
                                     "merging red, crossing orange; secondary order paler).",
                                     this, SLOT(updateStyle()));
  summaries_ = new rviz::BoolProperty("Lane summaries", true,
                                      "Visible distance and worst-case arrival at the interaction point.", this,
                                      SLOT(updateStyle()));
  summary_size_ = new rviz::FloatProperty("Summary size (m)", 1.0f,
                                          "Height of the summary texts' letters [m] (in a top-down view: pixels are "
                                          "this times the view's scale).",
                                          this, SLOT(updateStyle()));
  summary_size_->setMin(0.1f);
  colour_by_ =
      new rviz::EnumProperty("Colour by", "State",
                             "State: the paper's palette. Earliest arrival (issue 16): the earliest time a road "
                             "user (tracked or unseen) could be in the cell, red at 0 s (may be there now) "
                             "through yellow to green at the scale, blue when none can ever reach it.",
                             this, SLOT(updateStyle()));
  colour_by_->addOption("State", 0);
  colour_by_->addOption("Earliest arrival", 1);
  arrival_scale_ = new rviz::FloatProperty("Arrival scale (s)", 10.0f,
                                           "Earliest arrival drawn green from this many seconds on [s]; shorter "
                                           "arrivals run from red (0 s) through yellow.",
                                           this, SLOT(updateStyle()));
  arrival_scale_->setMin(0.1f);
  provably_empty_ = new rviz::BoolProperty("Mark provably empty", true,
                                           "A white cross over every cell that is Hidden or Unknown now but that no "
                                           "road user can have reached since it was last seen free (issue 16).",
                                           this, SLOT(updateStyle()));
}

LaneGridDisplay::~LaneGridDisplay() = default;

void LaneGridDisplay::onInitialize() {
  MFDClass::onInitialize();
  visual_ = std::make_unique<LaneGridVisual>(context_->getSceneManager(), scene_node_);
  selection_ = std::make_unique<LaneGridSelectionHandler>(visual_.get(), context_);
}

void LaneGridDisplay::reset() {
  MFDClass::reset();
  if (visual_) visual_->clear();
  last_.reset();
  update_ms_.clear();
}

void LaneGridDisplay::updateStyle() {
  if (last_) processMessage(last_);
}

void LaneGridDisplay::processMessage(const interaction_lane_grid::LaneGrid::ConstPtr& msg) {
  Ogre::Quaternion orientation;
  Ogre::Vector3 position;
  if (!fixedFrameTransform(this, context_, msg->header.frame_id, msg->header.stamp, &position, &orientation)) return;
  std::size_t cells = 0;
  for (const auto& l : msg->lanes) cells += l.cells.size();
  setStatus(
      msg->status == LaneGrid::OK ? rviz::StatusProperty::Ok : rviz::StatusProperty::Warn, "Lane grid",
      QString::fromStdString(msg->status_message) + QString(" (%1 lanes, %2 cells)").arg(msg->lanes.size()).arg(cells));
  LaneGridStyle style;
  style.alpha = alpha_->getFloat();
  for (int s = 0; s < 6; ++s) style.show[static_cast<std::size_t>(s)] = show_[s]->getBool();
  style.outlines = outlines_->getBool();
  style.summaries = summaries_->getBool();
  style.summary_size_m = summary_size_->getFloat();
  style.by_arrival = colour_by_->getOptionInt() == 1;
  style.arrival_scale_s = arrival_scale_->getFloat();
  style.mark_provably_empty = provably_empty_->getBool();
  const auto start = std::chrono::steady_clock::now();
  visual_->setMessage(msg, style);
  visual_->setFramePosition(position);
  visual_->setFrameOrientation(orientation);
  selection_->trackVisual();
  // The GUI thread's share of each message: what decides whether the display keeps up at the grid's rate.
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  update_ms_.push_back(ms);
  if (update_ms_.size() > 100) update_ms_.pop_front();
  double sum = 0.0, max = 0.0;
  for (double v : update_ms_) {
    sum += v;
    max = std::max(max, v);
  }
  setStatus(rviz::StatusProperty::Ok, "Update",
            QString("%1 ms; mean %2, max %3 of %4")
                .arg(ms, 0, 'f', 2)
                .arg(sum / static_cast<double>(update_ms_.size()), 0, 'f', 2)
                .arg(max, 0, 'f', 2)
                .arg(update_ms_.size()));
  last_ = msg;
}

}  // namespace rviz_plugin
}  // namespace interaction_lane_grid

PLUGINLIB_EXPORT_CLASS(interaction_lane_grid::rviz_plugin::LaneGridDisplay, rviz::Display)
