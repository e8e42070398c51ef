#include "aoi_display.h"

#include <rviz/properties/bool_property.h>
#include <rviz/properties/color_property.h>
#include <pluginlib/class_list_macros.hpp>

#include "display_util.h"

namespace interaction_lane_grid {
namespace rviz_plugin {

AoiDisplay::AoiDisplay() {
  alpha_ = makeAlphaProperty(this, 0.75f, "Opacity of the lanes.", SLOT(updateStyle()));
  borders_ = new rviz::BoolProperty("Cell borders", false, "Draw the 1 m cells' borders.", this, SLOT(updateStyle()));
  vru_outline_ = new rviz::ColorProperty("VRU outline colour", QColor(230, 0, 230),
                                         "Outline of the lanes of vulnerable road users (crosswalks, walkways, cycle "
                                         "lanes).",
                                         this, SLOT(updateStyle()));
  transitions_ = new rviz::BoolProperty("Path transitions", true,
                                        "Where the intended path changes lanes (AreaOfInterest.path_via): an arrow "
                                        "from the cell left to the cell entered; a piece driven along an oncoming "
                                        "lane outlined.",
                                        this, SLOT(updateStyle()));
  transitions_colour_ = new rviz::ColorProperty("Path transitions colour", QColor(255, 217, 0),
                                                "Colour of the path's lane changes.", this, SLOT(updateStyle()));
}

AoiDisplay::~AoiDisplay() = default;

void AoiDisplay::reset() {
  MFDClass::reset();
  visual_.reset();
  last_.reset();
}

void AoiDisplay::updateStyle() {
  if (last_) processMessage(last_);
}

void AoiDisplay::processMessage(const interaction_lane_grid::AreaOfInterest::ConstPtr& msg) {
  Ogre::Quaternion orientation;
  Ogre::Vector3 position;
  if (!fixedFrameTransform(this, context_, msg->header.frame_id, msg->header.stamp, &position, &orientation)) return;
  setStatus(msg->status == AreaOfInterest::OK ? rviz::StatusProperty::Ok : rviz::StatusProperty::Warn,
            "Area of interest",
            QString::fromStdString(msg->status_message) + QString(" (%1 lanes)").arg(msg->lanes.size()));
  if (!visual_) visual_ = std::make_unique<AoiVisual>(context_->getSceneManager(), scene_node_);
  Ogre::ColourValue transitions = transitions_colour_->getOgreColor();
  transitions.a = transitions_->getBool() ? 1.0f : 0.0f;
  visual_->setMessage(*msg, alpha_->getFloat(), borders_->getBool(), vru_outline_->getOgreColor(), transitions);
  visual_->setFramePosition(position);
  visual_->setFrameOrientation(orientation);
  last_ = msg;
}

}  // namespace rviz_plugin
}  // namespace interaction_lane_grid

PLUGINLIB_EXPORT_CLASS(interaction_lane_grid::rviz_plugin::AoiDisplay, rviz::Display)
