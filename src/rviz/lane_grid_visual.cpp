#include "lane_grid_visual.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include <OgreManualObject.h>
#include <OgreMaterialManager.h>
#include <OgreSceneManager.h>
#include <OgreSceneNode.h>
#include <OgreTechnique.h>
#include <OgreVector2.h>
#include <rviz/ogre_helpers/movable_text.h>
#include <rviz/selection/selection_manager.h>

#include "interaction_lane_grid/ros/aoi_conversions.hpp"
#include "interaction_lane_grid/ros/lane_grid_cells.hpp"
#include "interaction_lane_grid/ros/lane_grid_conversions.hpp"

namespace interaction_lane_grid {
namespace rviz_plugin {

namespace {
// Cells lie a little off the ground (over the lane map), outlines over the cells.
constexpr float kCellZ = 0.05f;
constexpr float kOutlineZ = 0.08f;
}  // namespace

void addPolygonFan(Ogre::ManualObject* object, const std::vector<geometry_msgs::Point32>& polygon, float z,
                   const Ogre::ColourValue& colour) {
  for (std::size_t k = 1; k + 1 < polygon.size(); ++k) {
    for (const auto* p : {&polygon[0], &polygon[k], &polygon[k + 1]}) {
      object->position(p->x, p->y, z);
      object->colour(colour);
    }
  }
}

const std::string& LaneGridVisual::pickMaterialName() {
  static const std::string name = "interaction_lane_grid/LaneGridPickIds";
  if (!Ogre::MaterialManager::getSingleton().resourceExists(name)) {
    Ogre::MaterialPtr m =
        Ogre::MaterialManager::getSingleton().create(name, Ogre::ResourceGroupManager::DEFAULT_RESOURCE_GROUP_NAME);
    // The colours are ids: no lighting, no blending, so every pixel reads back exactly as drawn.
    Ogre::Technique* t = m->getTechnique(0);
    t->setSchemeName("Pick1");
    t->setLightingEnabled(false);
    t->setCullingMode(Ogre::CULL_NONE);
    t->setSceneBlending(Ogre::SBT_REPLACE);
    t->getPass(0)->setVertexColourTracking(Ogre::TVC_DIFFUSE);
  }
  return name;
}

const std::string& LaneGridVisual::materialName() {
  static const std::string name = "interaction_lane_grid/LaneGridCells";
  if (!Ogre::MaterialManager::getSingleton().resourceExists(name)) {
    Ogre::MaterialPtr m =
        Ogre::MaterialManager::getSingleton().create(name, Ogre::ResourceGroupManager::DEFAULT_RESOURCE_GROUP_NAME);
    m->setReceiveShadows(false);
    m->getTechnique(0)->setLightingEnabled(false);
    m->getTechnique(0)->setCullingMode(Ogre::CULL_NONE);
    m->getTechnique(0)->setSceneBlending(Ogre::SBT_TRANSPARENT_ALPHA);
    m->getTechnique(0)->setDepthWriteEnabled(false);
    m->getTechnique(0)->getPass(0)->setVertexColourTracking(Ogre::TVC_DIFFUSE);
  }
  return name;
}

// One palette for the markers, the displays and the snapshot test: the ros_glue colours.
Ogre::ColourValue LaneGridVisual::interactionColour(uint8_t type) {
  if (type > AoiLane::CHANGING_ONCOMING) return Ogre::ColourValue(1.0f, 1.0f, 1.0f, 1.0f);
  const std_msgs::ColorRGBA c = ros_glue::interactionColour(static_cast<core::InteractionType>(type), 1, 1.0f);
  return Ogre::ColourValue(c.r, c.g, c.b, c.a);
}

Ogre::ColourValue LaneGridVisual::arrivalColour(float arrival_s, float scale_s, float alpha) {
  if (arrival_s < 0.0f) return Ogre::ColourValue(0.15f, 0.35f, 1.0f, alpha);  // never
  const float u = scale_s > 0.0f ? std::min(1.0f, arrival_s / scale_s) : 1.0f;
  // Red -> yellow over the first half, yellow -> green over the second.
  return u < 0.5f ? Ogre::ColourValue(1.0f, 2.0f * u, 0.0f, alpha)
                  : Ogre::ColourValue(2.0f - 2.0f * u, 1.0f, 0.0f, alpha);
}

Ogre::ColourValue LaneGridVisual::stateColour(uint8_t state, float alpha) {
  const std_msgs::ColorRGBA c = ros_glue::stateColour(state, alpha);
  return Ogre::ColourValue(c.r, c.g, c.b, c.a);
}

LaneGridVisual::LaneGridVisual(Ogre::SceneManager* scene_manager, Ogre::SceneNode* parent)
    : scene_manager_(scene_manager), node_(parent->createChildSceneNode()) {
  cells_ = scene_manager_->createManualObject();
  cells_->setDynamic(true);
  outlines_ = scene_manager_->createManualObject();
  outlines_->setDynamic(true);
  pick_cells_ = scene_manager_->createManualObject();
  pick_cells_->setDynamic(true);
  pick_cells_->setVisible(false);
  node_->attachObject(cells_);
  node_->attachObject(outlines_);
  node_->attachObject(pick_cells_);
}

LaneGridVisual::~LaneGridVisual() {
  for (Ogre::SceneNode* n : text_nodes_) scene_manager_->destroySceneNode(n);
  texts_.clear();
  scene_manager_->destroyManualObject(cells_);
  scene_manager_->destroyManualObject(outlines_);
  scene_manager_->destroyManualObject(pick_cells_);
  scene_manager_->destroySceneNode(node_);
}

void LaneGridVisual::clear() {
  cells_->clear();
  outlines_->clear();
  pick_cells_->clear();
  for (Ogre::SceneNode* n : text_nodes_) scene_manager_->destroySceneNode(n);
  text_nodes_.clear();
  texts_.clear();
  msg_.reset();
}

std::vector<Ogre::MovableObject*> LaneGridVisual::pickableObjects() const { return {cells_, outlines_}; }

void LaneGridVisual::setMessage(const LaneGrid::ConstPtr& msg_ptr, const LaneGridStyle& style) {
  clear();
  if (!msg_ptr) return;
  msg_ = msg_ptr;
  style_ = style;
  const LaneGrid& msg = *msg_ptr;
  cells_->begin(materialName(), Ogre::RenderOperation::OT_TRIANGLE_LIST);
  for (const auto& lane : msg.lanes) {
    for (const auto& c : lane.cells) {
      if (c.state > 5 || !style.show[c.state]) continue;
      addPolygonFan(cells_, c.polygon, kCellZ,
                    style.by_arrival ? arrivalColour(c.earliest_arrival, style.arrival_scale_s, style.alpha)
                                     : stateColour(c.state, style.alpha));
    }
  }
  cells_->end();
  // Lane outlines coloured by interaction type (the cells' outer borders), paler for secondary order; provably empty
  // cells (issue 16) crossed in white, corner to corner, in the same line list.
  bool crosses = false;
  if (style.mark_provably_empty) {
    for (const auto& lane : msg.lanes) {
      for (const auto& c : lane.cells) crosses = crosses || (c.provably_empty && c.polygon.size() >= 4);
    }
  }
  if (style.outlines || crosses) {
    outlines_->begin(materialName(), Ogre::RenderOperation::OT_LINE_LIST);
    auto segment = [&](const geometry_msgs::Point32& a, const geometry_msgs::Point32& b, const Ogre::ColourValue& col) {
      outlines_->position(a.x, a.y, kOutlineZ);
      outlines_->colour(col);
      outlines_->position(b.x, b.y, kOutlineZ);
      outlines_->colour(col);
    };
    for (const auto& lane : msg.lanes) {
      Ogre::ColourValue col = interactionColour(lane.type);
      if (lane.order >= 2) col = Ogre::ColourValue(0.5f * (col.r + 1), 0.5f * (col.g + 1), 0.5f * (col.b + 1), 1.0f);
      for (const auto& c : lane.cells) {
        const std::size_t n = c.polygon.size();
        if (style.outlines) {
          for (std::size_t k = 0; k < n; ++k) segment(c.polygon[k], c.polygon[(k + 1) % n], col);
        }
        if (crosses && c.provably_empty && n >= 4 && c.state <= 5 && style.show[c.state]) {
          const Ogre::ColourValue white(1.0f, 1.0f, 1.0f, 1.0f);
          segment(c.polygon[0], c.polygon[n / 2], white);
          segment(c.polygon[n / 4], c.polygon[(3 * n) / 4], white);
        }
      }
    }
    outlines_->end();
  }
  // The planner's per-lane summary at the interaction point (the lane's first cell in walk order). Lanes that meet
  // the path at the same point (two merging into one) would write over each other: a text whose place is taken
  // moves down a line (the -y of the fixed frame: down in a top-down view) until it is free.
  if (style.summaries) {
    bool two_lines = false;  // a go / no-go line under a summary: texts then take two lines' room
    for (const auto& lane : msg.lanes) two_lines = two_lines || lane.conflict_evaluated;
    const float line = 1.4f * style.summary_size_m * (two_lines ? 2.0f : 1.0f);
    std::vector<Ogre::Vector2> placed;
    for (const auto& lane : msg.lanes) {
      if (lane.order != 1 || (lane.type != AoiLane::MERGING && lane.type != AoiLane::CROSSING) || lane.cells.empty() ||
          lane.cells.front().polygon.empty()) {
        continue;
      }
      char buf[160];
      if (lane.worst_case_arrival >= 0.0) {
        std::snprintf(buf, sizeof(buf), "%lld: visible %.0f m, hidden car in %.1f s", static_cast<long long>(lane.lane),
                      lane.visible_distance, lane.worst_case_arrival);
      } else {
        std::snprintf(buf, sizeof(buf), "%lld: visible %.0f m, all seen", static_cast<long long>(lane.lane),
                      lane.visible_distance);
      }
      std::string label = buf;
      if (lane.conflict_evaluated) label += "\n" + ros_glue::conflictSummary(lane);  // go / no-go (issue 16)
      const auto& p = lane.cells.front().polygon.front();
      Ogre::Vector2 at(p.x, p.y);
      for (bool moved = true; moved;) {
        moved = false;
        for (const Ogre::Vector2& q : placed) {
          if (std::abs(q.y - at.y) < line && std::abs(q.x - at.x) < 20.0f * style.summary_size_m) {
            at.y = q.y - line;
            moved = true;
          }
        }
      }
      placed.push_back(at);
      auto text = std::make_unique<rviz::MovableText>(label, "Liberation Sans", style.summary_size_m);
      text->setTextAlignment(rviz::MovableText::H_CENTER, rviz::MovableText::V_CENTER);
      Ogre::SceneNode* tn = node_->createChildSceneNode();
      tn->setPosition(at.x, at.y, 2.0f);
      tn->attachObject(text.get());
      text_nodes_.push_back(tn);
      texts_.push_back(std::move(text));
    }
  }
}

void LaneGridVisual::buildPickCells() {
  pick_cells_->clear();
  if (!msg_) return;
  pick_cells_->begin(pickMaterialName(), Ogre::RenderOperation::OT_TRIANGLE_LIST);
  for (std::size_t l = 0; l < msg_->lanes.size(); ++l) {
    const auto& cells = msg_->lanes[l].cells;
    const uint32_t first_id = ros_glue::cellPickId(*msg_, {l, 0});
    for (std::size_t ci = 0; ci < cells.size(); ++ci) {
      const auto& c = cells[ci];
      if (c.state > 5 || !style_.show[c.state]) continue;
      const auto id = static_cast<rviz::CollObjectHandle>(first_id + ci);
      addPolygonFan(pick_cells_, c.polygon, kCellZ, rviz::SelectionManager::handleToColor(id));
    }
  }
  pick_cells_->end();
}

void LaneGridVisual::setPickPass(bool on) {
  // Built for the pass and emptied after it: RViz shows every object of a display it enables, this one included.
  if (on) {
    buildPickCells();
  } else {
    pick_cells_->clear();
  }
  // The id cells take the place of the coloured ones (same height: both drawn would fight over the depth).
  pick_cells_->setVisible(on);
  cells_->setVisible(!on);
  outlines_->setVisible(!on);
}

Ogre::AxisAlignedBox LaneGridVisual::cellBox(const LaneGridCell& cell) const {
  Ogre::AxisAlignedBox box;
  for (const auto& p : cell.polygon) {
    for (float z : {0.0f, 2.0f * kOutlineZ}) box.merge(node_->convertLocalToWorldPosition(Ogre::Vector3(p.x, p.y, z)));
  }
  return box;
}

void LaneGridVisual::setFramePosition(const Ogre::Vector3& position) { node_->setPosition(position); }
void LaneGridVisual::setFrameOrientation(const Ogre::Quaternion& orientation) { node_->setOrientation(orientation); }

}  // namespace rviz_plugin
}  // namespace interaction_lane_grid
