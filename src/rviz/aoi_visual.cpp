#include "aoi_visual.h"

#include <OgreManualObject.h>
#include <OgreSceneManager.h>
#include <OgreSceneNode.h>

#include "lane_grid_visual.h"

namespace interaction_lane_grid {
namespace rviz_plugin {

AoiVisual::AoiVisual(Ogre::SceneManager* scene_manager, Ogre::SceneNode* parent)
    : scene_manager_(scene_manager), node_(parent->createChildSceneNode()) {
  fill_ = scene_manager_->createManualObject();
  fill_->setDynamic(true);
  borders_ = scene_manager_->createManualObject();
  borders_->setDynamic(true);
  node_->attachObject(fill_);
  node_->attachObject(borders_);
}

AoiVisual::~AoiVisual() {
  scene_manager_->destroyManualObject(fill_);
  scene_manager_->destroyManualObject(borders_);
  scene_manager_->destroySceneNode(node_);
}

void AoiVisual::setMessage(const AreaOfInterest& msg, float alpha, bool cell_borders) {
  fill_->clear();
  borders_->clear();
  fill_->begin(LaneGridVisual::materialName(), Ogre::RenderOperation::OT_TRIANGLE_LIST);
  // Secondary order first, so primary lanes are drawn over them where they overlap.
  for (int order : {2, 1}) {
    for (const auto& lane : msg.lanes) {
      if (lane.order != order) continue;
      Ogre::ColourValue col = LaneGridVisual::interactionColour(lane.type);
      if (order >= 2) col = Ogre::ColourValue(0.5f * (col.r + 1), 0.5f * (col.g + 1), 0.5f * (col.b + 1));
      col.a = alpha;
      const float z = order == 1 ? 0.04f : 0.03f;
      for (const auto& c : lane.cells) addPolygonFan(fill_, c.polygon, z, col);
    }
  }
  fill_->end();
  if (cell_borders) {
    borders_->begin(LaneGridVisual::materialName(), Ogre::RenderOperation::OT_LINE_LIST);
    const Ogre::ColourValue dark(0.1f, 0.1f, 0.1f, 0.9f);
    for (const auto& lane : msg.lanes) {
      for (const auto& c : lane.cells) {
        const std::size_t n = c.polygon.size();
        for (std::size_t k = 0; k < n; ++k) {
          borders_->position(c.polygon[k].x, c.polygon[k].y, 0.06f);
          borders_->colour(dark);
          borders_->position(c.polygon[(k + 1) % n].x, c.polygon[(k + 1) % n].y, 0.06f);
          borders_->colour(dark);
        }
      }
    }
    borders_->end();
  }
}

void AoiVisual::setFramePosition(const Ogre::Vector3& position) { node_->setPosition(position); }
void AoiVisual::setFrameOrientation(const Ogre::Quaternion& orientation) { node_->setOrientation(orientation); }

}  // namespace rviz_plugin
}  // namespace interaction_lane_grid
