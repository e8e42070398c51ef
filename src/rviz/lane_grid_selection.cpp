#include "lane_grid_selection.h"

#include <cstdio>

#include <OgreMovableObject.h>
#include <rviz/properties/property.h>
#include <rviz/properties/string_property.h>

#include "lane_grid_visual.h"

namespace interaction_lane_grid {
namespace rviz_plugin {

LaneGridSelectionHandler::LaneGridSelectionHandler(LaneGridVisual* visual, rviz::DisplayContext* context)
    : rviz::SelectionHandler(context), visual_(visual) {
  trackVisual();
}

LaneGridSelectionHandler::~LaneGridSelectionHandler() {
  // The base destructor drops the selection without calling back into this class: take the groups out now.
  for (auto& g : groups_) delete g.second;
}

void LaneGridSelectionHandler::trackVisual() {
  for (Ogre::MovableObject* o : visual_->pickableObjects()) addTrackedObject(o);
}

void LaneGridSelectionHandler::preRenderPass(uint32_t pass) {
  rviz::SelectionHandler::preRenderPass(pass);
  if (pass == 1) visual_->setPickPass(true);
}

void LaneGridSelectionHandler::postRenderPass(uint32_t pass) {
  if (pass == 1) visual_->setPickPass(false);
  rviz::SelectionHandler::postRenderPass(pass);
}

void LaneGridSelectionHandler::onSelect(const rviz::Picked& obj) {
  // Called right after the pick, before RViz processes another message: the ids belong to this message.
  const LaneGrid::ConstPtr& msg = visual_->message();
  if (!msg) return;
  char stamp[48];
  std::snprintf(stamp, sizeof(stamp), "%u.%09u", msg->header.stamp.sec, msg->header.stamp.nsec);
  for (uint64_t id : obj.extra_handles) {
    const std::optional<ros_glue::CellRef> ref = ros_glue::cellForPickId(*msg, id);
    if (!ref) continue;
    const LaneGridLane& lane = msg->lanes[ref->lane];
    const LaneGridCell& cell = lane.cells[ref->cell];
    SelectedCell s{ros_glue::cellTitle(lane, cell), ros_glue::cellStateName(cell.state), stamp,
                   ros_glue::cellDetails(lane, cell), visual_->cellBox(cell)};
    createBox(std::make_pair(obj.handle, id), s.box, "RVIZ/Cyan");
    selected_[id] = std::move(s);
  }
}

void LaneGridSelectionHandler::onDeselect(const rviz::Picked& obj) {
  for (uint64_t id : obj.extra_handles) {
    destroyBox(std::make_pair(obj.handle, id));
    selected_.erase(id);
  }
}

void LaneGridSelectionHandler::createProperties(const rviz::Picked& obj, rviz::Property* parent_property) {
  for (uint64_t id : obj.extra_handles) {
    const auto it = selected_.find(id);
    if (it == selected_.end() || groups_.count(id) != 0) continue;
    const SelectedCell& s = it->second;
    auto* group = new rviz::Property(QString::fromStdString(s.title), QString::fromStdString(s.state),
                                     QString::fromStdString("Lane grid cell as in the message stamped " + s.stamp +
                                                            " (select again for newer values)."),
                                     parent_property);
    group->setReadOnly(true);
    for (const ros_glue::CellDetail& d : s.details) {
      auto* p = new rviz::StringProperty(QString::fromStdString(d.name), QString::fromStdString(d.value),
                                         QString::fromStdString(d.description), group);
      p->setReadOnly(true);
    }
    group->expand();
    groups_[id] = group;
  }
}

void LaneGridSelectionHandler::destroyProperties(const rviz::Picked& obj, rviz::Property* /*parent_property*/) {
  for (uint64_t id : obj.extra_handles) {
    const auto it = groups_.find(id);
    if (it == groups_.end()) continue;
    delete it->second;
    groups_.erase(it);
  }
}

void LaneGridSelectionHandler::getAABBs(const rviz::Picked& obj, rviz::V_AABB& aabbs) {
  for (uint64_t id : obj.extra_handles) {
    const auto it = selected_.find(id);
    if (it != selected_.end()) aabbs.push_back(it->second.box);
  }
}

}  // namespace rviz_plugin
}  // namespace interaction_lane_grid
