#pragma once

// The Ogre objects of one AreaOfInterest message: lanes filled by interaction type and order, optional cell borders,
// VRU lanes outlined in a colour of their own.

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
  void setMessage(const AreaOfInterest& msg, float alpha, bool cell_borders, const Ogre::ColourValue& vru_outline);
  void setFramePosition(const Ogre::Vector3& position);
  void setFrameOrientation(const Ogre::Quaternion& orientation);

 private:
  Ogre::SceneManager* scene_manager_;
  Ogre::SceneNode* node_;
  Ogre::ManualObject* fill_;
  Ogre::ManualObject* borders_;
  Ogre::ManualObject* outlines_;
};

}  // namespace rviz_plugin
}  // namespace interaction_lane_grid
