#include "aoi_visual.h"

#include <OgreManualObject.h>
#include <OgreSceneManager.h>
#include <OgreSceneNode.h>

#include <cmath>
#include <map>
#include <utility>

#include "lane_grid_visual.h"
#include "path_transitions.h"

namespace interaction_lane_grid {
namespace rviz_plugin {

AoiVisual::AoiVisual(Ogre::SceneManager* scene_manager, Ogre::SceneNode* parent)
    : scene_manager_(scene_manager), node_(parent->createChildSceneNode()) {
  fill_ = scene_manager_->createManualObject();
  fill_->setDynamic(true);
  borders_ = scene_manager_->createManualObject();
  borders_->setDynamic(true);
  outlines_ = scene_manager_->createManualObject();
  outlines_->setDynamic(true);
  transitions_ = scene_manager_->createManualObject();
  transitions_->setDynamic(true);
  node_->attachObject(fill_);
  node_->attachObject(borders_);
  node_->attachObject(outlines_);
  node_->attachObject(transitions_);
}

AoiVisual::~AoiVisual() {
  scene_manager_->destroyManualObject(fill_);
  scene_manager_->destroyManualObject(borders_);
  scene_manager_->destroyManualObject(outlines_);
  scene_manager_->destroyManualObject(transitions_);
  scene_manager_->destroySceneNode(node_);
}

void AoiVisual::setMessage(const AreaOfInterest& msg, float alpha, bool cell_borders,
                           const Ogre::ColourValue& vru_outline, const Ogre::ColourValue& transitions) {
  fill_->clear();
  borders_->clear();
  outlines_->clear();
  transitions_->clear();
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
  // VRU lanes: the outline of each lane's cells (edges that no other cell of the lane shares), above everything.
  outlines_->begin(LaneGridVisual::materialName(), Ogre::RenderOperation::OT_LINE_LIST);
  using Key = std::pair<long, long>;
  auto key = [](const geometry_msgs::Point32& p) { return Key(std::lround(p.x * 100.0), std::lround(p.y * 100.0)); };
  for (const auto& lane : msg.lanes) {
    if (lane.participants == 0 || (lane.participants & AoiLane::PARTICIPANT_VEHICLE) != 0) continue;
    std::map<std::pair<Key, Key>, int> uses;
    for (const auto& c : lane.cells) {
      for (std::size_t k = 0, n = c.polygon.size(); k < n; ++k) {
        Key a = key(c.polygon[k]), b = key(c.polygon[(k + 1) % n]);
        if (b < a) std::swap(a, b);
        ++uses[{a, b}];
      }
    }
    for (const auto& c : lane.cells) {
      for (std::size_t k = 0, n = c.polygon.size(); k < n; ++k) {
        const auto& p = c.polygon[k];
        const auto& q = c.polygon[(k + 1) % n];
        Key a = key(p), b = key(q);
        if (b < a) std::swap(a, b);
        if (uses[{a, b}] != 1) continue;
        outlines_->position(p.x, p.y, 0.07f);
        outlines_->colour(vru_outline);
        outlines_->position(q.x, q.y, 0.07f);
        outlines_->colour(vru_outline);
      }
    }
  }
  outlines_->end();
  // The path's lane changes, above everything: an arrow from the cell left to the cell entered (its head 1.5 m long),
  // the cells entered outlined twice as thick as a line allows (a second ring 0.1 m inside); behind the ego paler.
  if (transitions.a <= 0.0f) return;
  transitions_->begin(LaneGridVisual::materialName(), Ogre::RenderOperation::OT_LINE_LIST);
  auto line = [&](double x0, double y0, double x1, double y1, const Ogre::ColourValue& c) {
    transitions_->position(x0, y0, 0.09f);
    transitions_->colour(c);
    transitions_->position(x1, y1, 0.09f);
    transitions_->colour(c);
  };
  for (const PathTransition& t : pathTransitions(msg)) {
    Ogre::ColourValue c = transitions;
    if (t.behind) c.a *= 0.4f;
    for (const AoiCell* cell : t.cells) {
      const std::size_t n = cell->polygon.size();
      for (double inset : {0.0, 0.1}) {
        for (std::size_t k = 0; k < n; ++k) {
          const auto& p = cell->polygon[k];
          const auto& q = cell->polygon[(k + 1) % n];
          auto in = [&](const geometry_msgs::Point32& v, double& x, double& y) {
            const double dx = cell->center.x - v.x, dy = cell->center.y - v.y, d = std::hypot(dx, dy);
            x = v.x + (d > inset ? inset * dx / d : 0.0);
            y = v.y + (d > inset ? inset * dy / d : 0.0);
          };
          double px, py, qx, qy;
          in(p, px, py);
          in(q, qx, qy);
          line(px, py, qx, qy, c);
        }
      }
    }
    if (t.via == 5) continue;
    const double dx = t.to.x - t.from.x, dy = t.to.y - t.from.y, d = std::hypot(dx, dy);
    if (!(d > 1e-3)) continue;
    line(t.from.x, t.from.y, t.to.x, t.to.y, c);
    const double ux = dx / d, uy = dy / d, head = std::min(1.5, 0.5 * d);
    for (double side : {-1.0, 1.0}) {
      // The head's sides at 30 degrees to the shaft.
      const double hx = -ux * std::cos(M_PI / 6) - side * uy * std::sin(M_PI / 6);
      const double hy = -uy * std::cos(M_PI / 6) + side * ux * std::sin(M_PI / 6);
      line(t.to.x, t.to.y, t.to.x + head * hx, t.to.y + head * hy, c);
    }
  }
  transitions_->end();
}

void AoiVisual::setFramePosition(const Ogre::Vector3& position) { node_->setPosition(position); }
void AoiVisual::setFrameOrientation(const Ogre::Quaternion& orientation) { node_->setOrientation(orientation); }

}  // namespace rviz_plugin
}  // namespace interaction_lane_grid
