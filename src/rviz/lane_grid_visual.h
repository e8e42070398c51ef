#pragma once

// The Ogre objects of one LaneGrid message: every cell a filled polygon in its state's colour, lane outlines,
// per-lane summary texts. Built and updated on the GUI thread by LaneGridDisplay.

#include <array>
#include <memory>
#include <string>
#include <vector>

#include <OgreColourValue.h>
#include <OgreVector3.h>

#include "interaction_lane_grid/AoiLane.h"
#include "interaction_lane_grid/LaneGrid.h"
#include "interaction_lane_grid/LaneGridCell.h"

namespace Ogre {
class ManualObject;
class SceneManager;
class SceneNode;
}  // namespace Ogre
namespace rviz {
class MovableText;
}

namespace interaction_lane_grid {
namespace rviz_plugin {

struct LaneGridStyle {
  float alpha = 0.8f;
  std::array<bool, 6> show{{true, true, true, true, true, true}};  // indexed by LaneGridCell state
  bool outlines = true;
  bool summaries = true;
};

class LaneGridVisual {
 public:
  LaneGridVisual(Ogre::SceneManager* scene_manager, Ogre::SceneNode* parent);
  ~LaneGridVisual();
  LaneGridVisual(const LaneGridVisual&) = delete;
  LaneGridVisual& operator=(const LaneGridVisual&) = delete;

  void setMessage(const LaneGrid& msg, const LaneGridStyle& style);
  void setFramePosition(const Ogre::Vector3& position);
  void setFrameOrientation(const Ogre::Quaternion& orientation);

  /// The paper's palette (Free green, Occupied brown, Protected purple, Safety orange, Hidden red, Unknown black).
  static Ogre::ColourValue stateColour(uint8_t state, float alpha);
  /// Keeping blue, changing cyan, merging red, crossing orange.
  static Ogre::ColourValue interactionColour(uint8_t type);
  /// The unlit, vertex-coloured, alpha-blended material the plugin's visuals share.
  static const std::string& materialName();

 private:
  Ogre::SceneManager* scene_manager_;
  Ogre::SceneNode* node_;
  Ogre::ManualObject* cells_;
  Ogre::ManualObject* outlines_;
  std::vector<std::unique_ptr<rviz::MovableText>> texts_;
  std::vector<Ogre::SceneNode*> text_nodes_;
};

}  // namespace rviz_plugin
}  // namespace interaction_lane_grid
