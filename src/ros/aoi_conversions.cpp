#include "interaction_lane_grid/ros/aoi_conversions.hpp"

#include <cmath>

#include "interaction_lane_grid/ros/lane_map_conversions.hpp"

namespace interaction_lane_grid {
namespace ros_glue {

std_msgs::ColorRGBA interactionColour(core::InteractionType type, int order, float alpha) {
  std_msgs::ColorRGBA c;
  switch (type) {
    case core::InteractionType::Keeping:
      c.r = 0.1f, c.g = 0.35f, c.b = 1.0f;
      break;
    case core::InteractionType::Changing:
      c.r = 0.0f, c.g = 0.85f, c.b = 0.9f;
      break;
    case core::InteractionType::Merging:
      c.r = 0.95f, c.g = 0.1f, c.b = 0.1f;
      break;
    case core::InteractionType::Crossing:
      c.r = 1.0f, c.g = 0.55f, c.b = 0.0f;
      break;
    case core::InteractionType::ChangingOncoming:
      c.r = 0.75f, c.g = 0.0f, c.b = 0.85f;
      break;
  }
  if (order >= 2) {  // secondary order: paler
    c.r = 0.5f * (c.r + 1.0f);
    c.g = 0.5f * (c.g + 1.0f);
    c.b = 0.5f * (c.b + 1.0f);
  }
  c.a = alpha;
  return c;
}

std::vector<geometry_msgs::Point32> toPoint32(const core::Ring2& ring) {
  std::vector<geometry_msgs::Point32> out;
  out.reserve(ring.size());
  for (const auto& p : ring) {
    geometry_msgs::Point32 q;
    q.x = static_cast<float>(p.x());
    q.y = static_cast<float>(p.y());
    out.push_back(q);
  }
  return out;
}

void toMsg(const core::AreaOfInterest& aoi, AreaOfInterest& msg) {
  msg.status = static_cast<uint8_t>(aoi.status);
  msg.status_message = aoi.message;
  msg.ego_pose.position.x = aoi.ego_xy.x();
  msg.ego_pose.position.y = aoi.ego_xy.y();
  msg.ego_pose.orientation.z = std::sin(0.5 * aoi.ego_yaw);
  msg.ego_pose.orientation.w = std::cos(0.5 * aoi.ego_yaw);
  msg.ego_lane = aoi.ego_lane;
  msg.ego_s = aoi.ego_s;
  msg.horizon = aoi.horizon;
  msg.path_length_ahead = aoi.path_length_ahead;
  msg.path_lanes.clear();
  msg.path_s_begin.clear();
  msg.path_s_end.clear();
  msg.path_via.clear();
  msg.path_behind.clear();
  for (const auto& p : aoi.path) {
    msg.path_lanes.push_back(p.lane);
    msg.path_s_begin.push_back(p.s_begin);
    msg.path_s_end.push_back(p.s_end);
    msg.path_via.push_back(static_cast<uint8_t>(p.via));
    msg.path_behind.push_back(p.behind ? 1 : 0);
  }
  msg.lanes.clear();
  msg.lanes.reserve(aoi.lanes.size());
  for (const auto& l : aoi.lanes) {
    AoiLane m;
    m.lane = l.lane;
    m.order = static_cast<uint8_t>(l.order);
    m.type = static_cast<uint8_t>(l.type);
    m.interacts_with = l.interacts_with;
    m.leads_into = l.leads_into;
    m.interaction_other = l.interaction.other;
    m.interaction_s = l.interaction.s;
    m.interaction_other_s = l.interaction.other_s;
    m.interaction_distance = l.interaction.distance;
    m.priority = static_cast<uint8_t>(l.priority);
    m.signalized = l.signalized;
    m.participants = l.participants;
    m.s_begin = l.s_begin;
    m.s_end = l.s_end;
    m.cells.reserve(l.cells.size());
    for (const auto& c : l.cells) {
      AoiCell cm;
      cm.index = static_cast<uint32_t>(c.index);
      cm.s_begin = c.s_begin;
      cm.s_end = c.s_end;
      cm.distance = c.distance;
      cm.center.x = c.center.x();
      cm.center.y = c.center.y();
      cm.polygon = toPoint32(c.polygon);
      m.cells.push_back(std::move(cm));
    }
    msg.lanes.push_back(std::move(m));
  }
}

core::AreaOfInterest fromMsg(const AreaOfInterest& msg) {
  core::AreaOfInterest a;
  a.status = static_cast<core::AoiStatus>(msg.status <= 6 ? msg.status : 0);
  a.message = msg.status_message;
  a.ego_xy = core::Point2(msg.ego_pose.position.x, msg.ego_pose.position.y);
  const auto& q = msg.ego_pose.orientation;
  a.ego_yaw = std::atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z));
  a.ego_lane = msg.ego_lane;
  a.ego_s = msg.ego_s;
  a.horizon = msg.horizon;
  a.path_length_ahead = msg.path_length_ahead;
  for (std::size_t i = 0; i < msg.path_lanes.size(); ++i) {
    core::PathPiece p;
    p.lane = msg.path_lanes[i];
    p.s_begin = i < msg.path_s_begin.size() ? msg.path_s_begin[i] : 0.0;
    p.s_end = i < msg.path_s_end.size() ? msg.path_s_end[i] : 0.0;
    // A sender without the transitions (older): every piece followed, none behind, as before they were sent.
    if (i < msg.path_via.size() && msg.path_via[i] <= static_cast<uint8_t>(core::Transition::ReturnFromOncoming)) {
      p.via = static_cast<core::Transition>(msg.path_via[i]);
    }
    p.behind = i < msg.path_behind.size() && msg.path_behind[i] != 0;
    a.path.push_back(p);
  }
  a.lanes.reserve(msg.lanes.size());
  for (const auto& m : msg.lanes) {
    core::AoiLane l;
    l.lane = m.lane;
    l.order = m.order;
    l.type = static_cast<core::InteractionType>(m.type <= 4 ? m.type : 0);
    l.interacts_with = m.interacts_with;
    l.leads_into = m.leads_into;
    l.interaction.lane = m.lane;
    l.interaction.s = m.interaction_s;
    l.interaction.other = m.interaction_other;
    l.interaction.other_s = m.interaction_other_s;
    l.interaction.distance = m.interaction_distance;
    l.priority = m.priority <= 4 ? static_cast<core::ConflictPriority>(m.priority) : core::ConflictPriority::Unknown;
    l.signalized = m.signalized;
    // 0 (a sender that does not set it): a vehicle lane, what every AOI lane was before VRU lanes.
    l.participants = m.participants != 0 ? m.participants : core::kParticipantVehicle;
    l.s_begin = m.s_begin;
    l.s_end = m.s_end;
    l.cells.reserve(m.cells.size());
    for (const auto& c : m.cells) {
      core::AoiCell cell;
      cell.lane = m.lane;
      cell.index = c.index;
      cell.s_begin = c.s_begin;
      cell.s_end = c.s_end;
      cell.distance = c.distance;
      cell.center = core::Point2(c.center.x, c.center.y);
      cell.polygon.reserve(c.polygon.size());
      for (const auto& p : c.polygon) cell.polygon.emplace_back(p.x, p.y);
      l.cells.push_back(std::move(cell));
    }
    a.lanes.push_back(std::move(l));
  }
  return a;
}

visualization_msgs::MarkerArray aoiMarkers(const core::LaneMap& map, const core::AreaOfInterest& aoi,
                                           const std_msgs::Header& header, bool cell_borders) {
  visualization_msgs::MarkerArray arr;
  visualization_msgs::Marker fill;
  fill.header = header;
  fill.ns = "aoi_lanes";
  fill.id = 0;
  fill.type = visualization_msgs::Marker::TRIANGLE_LIST;
  fill.action = visualization_msgs::Marker::ADD;
  fill.pose.orientation.w = 1.0;
  fill.scale.x = fill.scale.y = fill.scale.z = 1.0;
  fill.color.a = 1.0f;
  visualization_msgs::Marker borders = fill;
  borders.ns = "aoi_cells";
  borders.type = visualization_msgs::Marker::LINE_LIST;
  borders.scale.x = 0.05;
  borders.color.r = borders.color.g = borders.color.b = 0.1f;
  borders.color.a = 0.8f;
  visualization_msgs::Marker points = fill;
  points.ns = "interaction_points";
  points.type = visualization_msgs::Marker::SPHERE_LIST;
  points.scale.x = points.scale.y = points.scale.z = 1.0;
  points.color.r = points.color.g = points.color.b = 1.0f;
  // Secondary lanes first, so primary ones are drawn over them where they overlap.
  for (int order : {2, 1}) {
    for (const auto& l : aoi.lanes) {
      if (l.order != order) continue;
      const core::Lane* lane = map.find(l.lane);
      if (lane == nullptr || !(l.s_end > l.s_begin)) continue;
      const std::size_t before = fill.points.size();
      appendLaneTriangles(*lane, l.s_begin, l.s_end, fill);
      const std_msgs::ColorRGBA c = interactionColour(l.type, l.order, 0.75f);
      fill.colors.insert(fill.colors.end(), fill.points.size() - before, c);
      if (cell_borders) {
        for (const auto& cell : l.cells) {
          const auto a = lane->boundsAt(cell.s_begin);
          for (const core::Point2& p : {a.first, a.second}) {
            geometry_msgs::Point q;
            q.x = p.x();
            q.y = p.y();
            q.z = 0.02;
            borders.points.push_back(q);
          }
        }
      }
      if (l.type == core::InteractionType::Merging || l.type == core::InteractionType::Crossing) {
        geometry_msgs::Point q;
        const core::Point2 p = lane->centerline.pointAt(l.interaction.s);
        q.x = p.x();
        q.y = p.y();
        q.z = 0.3;
        points.points.push_back(q);
      }
    }
  }
  // RViz rejects list markers without points: an empty one deletes what an earlier message drew instead.
  for (visualization_msgs::Marker* m : {&fill, &borders, &points}) {
    if (m->points.empty()) m->action = visualization_msgs::Marker::DELETE;
    arr.markers.push_back(*m);
  }
  return arr;
}

}  // namespace ros_glue
}  // namespace interaction_lane_grid
