#pragma once

// The Ogre objects of one AreaOfInterest message: lanes filled by interaction type and order, optional cell borders,
// VRU lanes outlined in a colour of their own, the path's lane changes (path_via) as arrows.

#include <OgreColourValue.h>
#include <OgreVector3.h>

#include "interaction_lane_grid/AreaOfInterest.h"

namespace Ogre {
class ManualObject;
class SceneManager;
class SceneNode;
}  // namespace Ogre

namespace interaction_lane_grid {
namespace rviz_plugin {

class AoiVisual {
 public:
  AoiVisual(Ogre::SceneManager* scene_manager, Ogre::SceneNode* parent);
  ~AoiVisual();
  AoiVisual(const AoiVisual&) = delete;
  AoiVisual& operator=(const AoiVisual&) = delete;

  /// vru_outline: colour of the outline drawn around every VRU lane's cells (AoiLane.participants without VEHICLE).
  /// transitions: colour of the path's lane changes (AreaOfInterest.path_via: an arrow from the cell left to the
  /// cell entered, which is outlined; a piece driven along an oncoming lane outlined whole); alpha 0: not drawn.
  void setMessage(const AreaOfInterest& msg, float alpha, bool cell_borders, const Ogre::ColourValue& vru_outline,
                  const Ogre::ColourValue& transitions = Ogre::ColourValue(1.0f, 0.85f, 0.0f, 0.0f));
  void setFramePosition(const Ogre::Vector3& position);
  void setFrameOrientation(const Ogre::Quaternion& orientation);

 private:
  Ogre::SceneManager* scene_manager_;
  Ogre::SceneNode* node_;
  Ogre::ManualObject* fill_;
  Ogre::ManualObject* borders_;
  Ogre::ManualObject* outlines_;
  Ogre::ManualObject* transitions_;
};

}  // namespace rviz_plugin
}  // namespace interaction_lane_grid
