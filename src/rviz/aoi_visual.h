#pragma once

// The Ogre objects of one AreaOfInterest message: lanes filled by interaction type and order, optional cell borders.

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

  void setMessage(const AreaOfInterest& msg, float alpha, bool cell_borders);
  void setFramePosition(const Ogre::Vector3& position);
  void setFrameOrientation(const Ogre::Quaternion& orientation);

 private:
  Ogre::SceneManager* scene_manager_;
  Ogre::SceneNode* node_;
  Ogre::ManualObject* fill_;
  Ogre::ManualObject* borders_;
};

}  // namespace rviz_plugin
}  // namespace interaction_lane_grid
