#include "interaction_lane_grid/ros/lane_grid_cells.hpp"

#include <cstdio>

#include "interaction_lane_grid/AoiLane.h"

namespace interaction_lane_grid {
namespace ros_glue {

namespace {
std::string format(const char* fmt, double a) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), fmt, a);
  return buf;
}

std::string objectId(int32_t id) { return id < 0 ? "none" : std::to_string(id); }

const char* typeName(uint8_t type) {
  static_assert(AoiLane::KEEPING == 0 && AoiLane::CHANGING == 1 && AoiLane::MERGING == 2 && AoiLane::CROSSING == 3 &&
                AoiLane::CHANGING_ONCOMING == 4);
  static const char* names[5] = {"keeping", "changing", "merging", "crossing", "changing_oncoming"};
  return type < 5 ? names[type] : "unknown type";
}
}  // namespace

uint32_t cellPickId(const LaneGrid& msg, CellRef ref) {
  std::size_t id = 1;
  for (std::size_t l = 0; l < ref.lane && l < msg.lanes.size(); ++l) id += msg.lanes[l].cells.size();
  return static_cast<uint32_t>(id + ref.cell);
}

std::optional<CellRef> cellForPickId(const LaneGrid& msg, uint64_t id) {
  if (id == 0) return std::nullopt;
  uint64_t rest = id - 1;
  for (std::size_t l = 0; l < msg.lanes.size(); ++l) {
    const std::size_t n = msg.lanes[l].cells.size();
    if (rest < n) return CellRef{l, static_cast<std::size_t>(rest)};
    rest -= n;
  }
  return std::nullopt;
}

std::string cellStateName(uint8_t state) {
  static const char* names[6] = {"Free", "Occupied", "Protected", "Safety", "Hidden", "Unknown"};
  return state < 6 ? names[state] : "state " + std::to_string(state);
}

std::string cellTitle(const LaneGridLane& lane, const LaneGridCell& cell) {
  return "lane " + std::to_string(lane.lane) + " cell " + std::to_string(cell.index);
}

std::vector<CellDetail> cellDetails(const LaneGridLane& lane, const LaneGridCell& cell) {
  char s_range[64];
  std::snprintf(s_range, sizeof(s_range), "%.1f .. %.1f", cell.s_begin, cell.s_end);
  return {
      {"State", cellStateName(cell.state),
       "Final state (precedence Free > Occupied > Protected > Safety > Hidden > Unknown)."},
      {"Base state", cellStateName(cell.base_state),
       "State from the occupancy grid alone, before the object reasoning (safety and protected areas)."},
      {"Free fraction", format("%.2f", cell.free_fraction), "Share of the cell's area seen free."},
      {"Occupied fraction", format("%.2f", cell.occupied_fraction), "Share of the cell's area seen occupied."},
      {"Hidden fraction", format("%.2f", cell.hidden_fraction), "Share unknown inside the field of view (occluded)."},
      {"Unknown fraction", format("%.2f", cell.unknown_fraction), "Share outside the field of view."},
      {"s range [m]", s_range, "Station range of the cell along its lane."},
      {"Distance [m]", format("%.1f", cell.distance), "Distance from the ego along the lanes."},
      {"Occupying object", objectId(cell.occupying_object), "Id of the tracked object on the cell."},
      {"Cause object", objectId(cell.cause_object), "Id of the object whose safety or protected area set the state."},
      {"Lane", std::string(typeName(lane.type)) + ", AOI(" + std::to_string(lane.order) + ")",
       "Interaction type and order of the cell's lane."},
  };
}

}  // namespace ros_glue
}  // namespace interaction_lane_grid
