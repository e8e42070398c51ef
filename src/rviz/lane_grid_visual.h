#pragma once

// The Ogre objects of one LaneGrid message: every cell a filled polygon in its state's colour, lane outlines,
// per-lane summary texts, and (built only when RViz picks) the cells in their pick-id colours. Built and updated on
// the GUI thread by LaneGridDisplay.

#include <array>
#include <memory>
#include <string>
#include <vector>

#include <OgreColourValue.h>
#include <OgreVector3.h>

#include <OgreAxisAlignedBox.h>
#include <geometry_msgs/Point32.h>

#include "interaction_lane_grid/AoiLane.h"
#include "interaction_lane_grid/LaneGrid.h"
#include "interaction_lane_grid/LaneGridCell.h"

namespace Ogre {
class ManualObject;
class MovableObject;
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
  float summary_size_m = 1.0f;    // letter height of the summary texts [m]
  bool by_arrival = false;        // colour the cells by earliest arrival instead of state (issue 16)
  float arrival_scale_s = 10.0f;  // arrivals from this on are green [s]
  bool mark_provably_empty = true;
};

/// Appends a polygon as a triangle fan (cells are slices of a lane: convex or nearly so) at height z.
void addPolygonFan(Ogre::ManualObject* object, const std::vector<geometry_msgs::Point32>& polygon, float z,
                   const Ogre::ColourValue& colour);

class LaneGridVisual {
 public:
  LaneGridVisual(Ogre::SceneManager* scene_manager, Ogre::SceneNode* parent);
  ~LaneGridVisual();
  LaneGridVisual(const LaneGridVisual&) = delete;
  LaneGridVisual& operator=(const LaneGridVisual&) = delete;

  void setMessage(const LaneGrid::ConstPtr& msg, const LaneGridStyle& style);
  /// Draws nothing until the next message.
  void clear();
  void setFramePosition(const Ogre::Vector3& position);
  void setFrameOrientation(const Ogre::Quaternion& orientation);

  /// The message drawn (null before the first one or after clear()).
  const LaneGrid::ConstPtr& message() const { return msg_; }
  /// The objects a click can hit (their renderables are new after every setMessage).
  std::vector<Ogre::MovableObject*> pickableObjects() const;
  /// During RViz's second pick pass: draw only the shown cells, each in the colour of its cellPickId, so the pass
  /// reads back which cell is under every selected pixel. Built for the pass only: drawing at 10 Hz costs nothing.
  void setPickPass(bool on);
  /// A cell's bounding box in the fixed frame (the selection highlight).
  Ogre::AxisAlignedBox cellBox(const LaneGridCell& cell) const;

  /// The paper's palette (Free green, Occupied brown, Protected purple, Safety orange, Hidden red, Unknown black).
  static Ogre::ColourValue stateColour(uint8_t state, float alpha);
  /// Earliest arrival [s] on a scale: red at 0 (may be there now), yellow at half the scale, green from the scale
  /// on; blue for "never" (a negative arrival, -1 in the message).
  static Ogre::ColourValue arrivalColour(float arrival_s, float scale_s, float alpha);
  /// Keeping blue, changing cyan, merging red, crossing orange.
  static Ogre::ColourValue interactionColour(uint8_t type);
  /// The unlit, vertex-coloured, alpha-blended material the plugin's visuals share.
  static const std::string& materialName();
  /// Unlit, opaque, vertex-coloured, for RViz's "Pick1" material scheme only.
  static const std::string& pickMaterialName();

 private:
  void buildPickCells();

  Ogre::SceneManager* scene_manager_;
  Ogre::SceneNode* node_;
  Ogre::ManualObject* cells_;
  Ogre::ManualObject* outlines_;
  Ogre::ManualObject* pick_cells_;
  LaneGrid::ConstPtr msg_;
  LaneGridStyle style_;
  std::vector<std::unique_ptr<rviz::MovableText>> texts_;
  std::vector<Ogre::SceneNode*> text_nodes_;
};

}  // namespace rviz_plugin
}  // namespace interaction_lane_grid
