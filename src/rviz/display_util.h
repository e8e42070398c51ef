#pragma once

// What the plugin's displays do alike: an "Alpha" property, and the fixed-frame transform of a message's header
// with the display's "Transform" status set either way.

#include <string>

#ifndef Q_MOC_RUN
#include <OgreQuaternion.h>
#include <OgreVector3.h>
#include <ros/time.h>
#include <rviz/display.h>
#include <rviz/display_context.h>
#include <rviz/frame_manager.h>
#include <rviz/properties/float_property.h>
#endif

namespace interaction_lane_grid {
namespace rviz_plugin {

/// An opacity property in [0, 1] of `display`, calling `slot` (a SLOT(...) of the display) when changed.
inline rviz::FloatProperty* makeAlphaProperty(rviz::Display* display, float value, const char* description,
                                              const char* slot) {
  auto* p = new rviz::FloatProperty("Alpha", value, description, display, slot);
  p->setMin(0.0f);
  p->setMax(1.0f);
  return p;
}

/// The pose of `frame_id` at `stamp` in the fixed frame; false (and an error status naming the frame) without one.
inline bool fixedFrameTransform(rviz::Display* display, rviz::DisplayContext* context, const std::string& frame_id,
                                const ros::Time& stamp, Ogre::Vector3* position, Ogre::Quaternion* orientation) {
  if (!context->getFrameManager()->getTransform(frame_id, stamp, *position, *orientation)) {
    display->setStatus(rviz::StatusProperty::Error, "Transform",
                       QString("no transform from '") + frame_id.c_str() + "' to the fixed frame");
    return false;
  }
  display->setStatus(rviz::StatusProperty::Ok, "Transform", "ok");
  return true;
}

}  // namespace rviz_plugin
}  // namespace interaction_lane_grid
