#include "interaction_lane_grid/ros/lane_grid_conversions.hpp"

#include <cmath>
#include <cstdio>

#include "interaction_lane_grid/ros/aoi_conversions.hpp"

namespace interaction_lane_grid {
namespace ros_glue {

void toMsg(const core::LaneGridResult& grid, const core::AreaOfInterest& aoi, LaneGrid& msg) {
  msg.lanes.clear();
  msg.lanes.reserve(grid.lanes.size());
  for (std::size_t li = 0; li < grid.lanes.size(); ++li) {
    const core::GridLane& gl = grid.lanes[li];
    const core::AoiLane* al =
        li < aoi.lanes.size() && aoi.lanes[li].lane == gl.lane ? &aoi.lanes[li] : aoi.find(gl.lane);
    LaneGridLane m;
    m.lane = gl.lane;
    m.order = static_cast<uint8_t>(gl.order);
    m.type = static_cast<uint8_t>(gl.type);
    m.interaction_distance = gl.interaction_distance;
    m.speed_limit = gl.speed_limit;
    m.visible_distance = gl.visible_distance;
    m.first_occupied_index = gl.first_occupied_index;
    m.first_occupied_object = gl.first_occupied_object;
    m.first_occupied_speed = static_cast<float>(gl.first_occupied_speed);
    m.first_occupied_distance = gl.first_occupied_distance;
    m.worst_case_arrival = gl.worst_case_arrival;
    m.free_length = gl.length_by_state[0];
    m.occupied_length = gl.length_by_state[1];
    m.protected_length = gl.length_by_state[2];
    m.safety_length = gl.length_by_state[3];
    m.hidden_length = gl.length_by_state[4];
    m.unknown_length = gl.length_by_state[5];
    m.conflict_evaluated = gl.conflict_evaluated;
    if (gl.conflict_evaluated) {  // no infinity in the message: "never" is -1, its margin 0 (go says the rest)
      const bool never = !std::isfinite(gl.conflict_arrival);
      m.conflict_arrival = never ? -1.0 : gl.conflict_arrival;
      m.ego_clear_time = gl.ego_clear_time;
      m.decision_margin = never ? 0.0 : gl.decision_margin;
      m.go = gl.go;
      m.conflict_arrival_all = std::isfinite(gl.conflict_arrival_all) ? gl.conflict_arrival_all : -1.0;
      m.conflict_s_begin = gl.conflict_s_begin;
      m.conflict_s_end = gl.conflict_s_end;
    }
    m.cells.reserve(gl.cells.size());
    for (std::size_t ci = 0; ci < gl.cells.size(); ++ci) {
      const core::GridCell& c = gl.cells[ci];
      LaneGridCell cm;
      cm.index = static_cast<uint32_t>(c.index);
      cm.state = static_cast<uint8_t>(c.state);
      cm.base_state = static_cast<uint8_t>(c.base_state);
      cm.free_fraction = static_cast<float>(c.free);
      cm.occupied_fraction = static_cast<float>(c.occupied);
      cm.hidden_fraction = static_cast<float>(c.hidden);
      cm.unknown_fraction = static_cast<float>(c.unknown);
      cm.s_begin = c.s_begin;
      cm.s_end = c.s_end;
      cm.distance = c.distance;
      cm.occupying_object = c.occupying_object;
      cm.cause_object = c.cause_object;
      // -1 for "never" (+infinity in the core): no infinity in the message, and a reader comparing a time with it
      // errs on the safe side.
      cm.earliest_arrival = std::isfinite(c.earliest_arrival) ? static_cast<float>(c.earliest_arrival) : -1.0f;
      cm.provably_empty = c.provably_empty;
      if (al != nullptr && ci < al->cells.size()) {
        cm.polygon = toPoint32(al->cells[ci].polygon);
      }
      m.cells.push_back(std::move(cm));
    }
    msg.lanes.push_back(std::move(m));
  }
}

std::string conflictSummary(const LaneGridLane& l) {
  if (!l.conflict_evaluated) return "";
  const char* what = l.type == AoiLane::MERGING    ? "the merge"
                     : l.type == AoiLane::CROSSING ? "the crossing"
                                                   : "the conflict";
  char buf[200];
  if (l.conflict_arrival < 0.0) {
    std::snprintf(buf, sizeof(buf), "lane %lld: nothing can reach %s, ego clears it in %.1f s: %s",
                  static_cast<long long>(l.lane), what, l.ego_clear_time, l.go ? "go" : "no-go");
  } else {
    std::snprintf(buf, sizeof(buf),
                  "lane %lld: earliest arrival at %s %.1f s, ego clears it in %.1f s: %s, margin %.1f s",
                  static_cast<long long>(l.lane), what, l.conflict_arrival, l.ego_clear_time, l.go ? "go" : "no-go",
                  l.decision_margin);
  }
  return buf;
}

std_msgs::ColorRGBA stateColour(uint8_t state, float alpha) {
  std_msgs::ColorRGBA c;
  c.a = alpha;
  switch (state) {
    case LaneGridCell::FREE:
      c.r = 0.30f, c.g = 0.80f, c.b = 0.35f;
      break;
    case LaneGridCell::OCCUPIED:
      c.r = 0.55f, c.g = 0.35f, c.b = 0.15f;
      break;
    case LaneGridCell::PROTECTED:
      c.r = 0.60f, c.g = 0.30f, c.b = 0.85f;
      break;
    case LaneGridCell::SAFETY:
      c.r = 1.00f, c.g = 0.65f, c.b = 0.10f;
      break;
    case LaneGridCell::HIDDEN:
      c.r = 0.90f, c.g = 0.15f, c.b = 0.15f;
      break;
    default:
      c.r = c.g = c.b = 0.05f;
  }
  return c;
}

visualization_msgs::MarkerArray laneGridMarkers(const LaneGrid& grid, float alpha) {
  visualization_msgs::MarkerArray arr;
  visualization_msgs::Marker cells;
  cells.header = grid.header;
  cells.ns = "lane_grid_cells";
  cells.id = 0;
  cells.type = visualization_msgs::Marker::TRIANGLE_LIST;
  cells.action = visualization_msgs::Marker::ADD;
  cells.pose.orientation.w = 1.0;
  cells.scale.x = cells.scale.y = cells.scale.z = 1.0;
  cells.color.a = 1.0f;
  visualization_msgs::Marker text;
  text.header = grid.header;
  text.ns = "lane_grid_summary";
  text.type = visualization_msgs::Marker::TEXT_VIEW_FACING;
  text.action = visualization_msgs::Marker::ADD;
  text.pose.orientation.w = 1.0;
  text.scale.z = 1.2;
  text.color.r = text.color.g = text.color.b = text.color.a = 1.0f;
  visualization_msgs::Marker clear;
  clear.header = grid.header;
  clear.ns = "lane_grid_summary";
  clear.action = visualization_msgs::Marker::DELETEALL;
  arr.markers.push_back(clear);
  int tid = 0;
  for (const auto& l : grid.lanes) {
    for (const auto& c : l.cells) {
      if (c.polygon.size() < 3) continue;
      const std_msgs::ColorRGBA col = stateColour(c.state, alpha);
      // Fan triangulation: cells are convex or nearly so (slices of a lane).
      for (std::size_t k = 1; k + 1 < c.polygon.size(); ++k) {
        for (const auto* p : {&c.polygon[0], &c.polygon[k], &c.polygon[k + 1]}) {
          geometry_msgs::Point q;
          q.x = p->x;
          q.y = p->y;
          q.z = 0.05;
          cells.points.push_back(q);
          cells.colors.push_back(col);
        }
      }
    }
    if (l.order == 1 && (l.type == AoiLane::MERGING || l.type == AoiLane::CROSSING) && !l.cells.empty() &&
        !l.cells.front().polygon.empty()) {
      text.id = tid++;
      text.pose.position.x = l.cells.front().polygon.front().x;
      text.pose.position.y = l.cells.front().polygon.front().y;
      text.pose.position.z = 2.0;
      char buf[160];
      std::snprintf(buf, sizeof(buf), "lane %lld: visible %.0f m%s", static_cast<long long>(l.lane), l.visible_distance,
                    l.worst_case_arrival >= 0.0 ? "" : " (all seen)");
      text.text = buf;
      if (l.worst_case_arrival >= 0.0) {
        std::snprintf(buf, sizeof(buf), ", hidden car in %.1f s", l.worst_case_arrival);
        text.text += buf;
      }
      if (l.conflict_evaluated) {
        text.text += "\n" + conflictSummary(l);
      }
      arr.markers.push_back(text);
    }
  }
  arr.markers.push_back(cells);
  return arr;
}

}  // namespace ros_glue
}  // namespace interaction_lane_grid
