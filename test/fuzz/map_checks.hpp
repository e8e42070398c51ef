#pragma once

// The OSM target's checks of a loaded map, shared with the local-map target (whose cut is a LaneMap like any
// other): what LaneMap documents about every lane and relation it holds (InvariantViolation when broken), and the
// queries of one update on the graph (core::Error passes through to the caller).

#include <cmath>
#include <string>

#include "fuzz_input.hpp"
#include "interaction_lane_grid/core/aoi/area_of_interest.hpp"
#include "interaction_lane_grid/core/map/lane_map.hpp"
#include "interaction_lane_grid/core/map/routing.hpp"
#include "targets.hpp"

namespace ilg_fuzz {
namespace map_checks {

namespace core = interaction_lane_grid::core;

inline bool finite(const core::Point2& p) { return std::isfinite(p.x()) && std::isfinite(p.y()); }

// What LaneMap documents about every lane and relation it holds.
inline void checkLaneMapInvariants(const core::LaneMap& map) {
  const core::LoadReport& r = map.report();
  ILG_FUZZ_CHECK(r.lanelets_loaded <= r.lanelets_total, "more lanelets loaded than the map has");
  for (const core::Lane& lane : map.lanes()) {
    ILG_FUZZ_CHECK(map.find(lane.id) == &lane, "lane id does not find its lane");
    ILG_FUZZ_CHECK(lane.centerline.size() >= 2, "centerline with fewer than 2 points");
    ILG_FUZZ_CHECK(lane.width.size() == lane.centerline.size(), "width not given at every centerline vertex");
    for (const core::Point2& p : lane.centerline.points()) ILG_FUZZ_CHECK(finite(p), "non-finite centerline point");
    for (double w : lane.width) ILG_FUZZ_CHECK(std::isfinite(w), "non-finite lane width");
    ILG_FUZZ_CHECK(std::isfinite(lane.length()), "non-finite lane length");
    const core::LaneRelations& rel = map.relations(lane.id);
    for (core::LaneId s : rel.successors) ILG_FUZZ_CHECK(map.find(s) != nullptr, "successor is not in the map");
    for (core::LaneId p : rel.predecessors) ILG_FUZZ_CHECK(map.find(p) != nullptr, "predecessor is not in the map");
    if (rel.left) ILG_FUZZ_CHECK(map.find(rel.left->id) != nullptr, "left neighbour is not in the map");
    if (rel.right) ILG_FUZZ_CHECK(map.find(rel.right->id) != nullptr, "right neighbour is not in the map");
    const double tol = 1e-6 * (1.0 + lane.length());
    for (const core::Conflict& c : rel.conflicts) {
      const core::Lane* other = map.find(c.other);
      ILG_FUZZ_CHECK(other != nullptr, "conflict lane is not in the map");
      ILG_FUZZ_CHECK(std::isfinite(c.area) && c.area >= 0.0, "conflict area negative or not finite");
      ILG_FUZZ_CHECK(c.s_begin >= -tol && c.s_begin <= c.s_end + tol && c.s_end <= lane.length() + tol,
                     "conflict station range outside the lane");
      const double otol = 1e-6 * (1.0 + other->length());
      ILG_FUZZ_CHECK(c.other_s_begin >= -otol && c.other_s_begin <= c.other_s_end + otol &&
                         c.other_s_end <= other->length() + otol,
                     "conflict station range outside the other lane");
    }
  }
}

// The queries of one update on the loaded graph: the ego halfway along the first vehicle lane, its route into the
// lane's first successor (or along the lane alone), the AOI around it.
inline void exerciseLaneGraph(const core::LaneMap& map) {
  const core::Lane* first = nullptr;
  for (const core::Lane& lane : map.lanes()) {
    if (lane.vehicle) {
      first = &lane;
      break;
    }
  }
  if (first == nullptr) return;
  const std::vector<core::LaneId>& next = map.relations(first->id).successors;
  const core::LaneId goal = next.empty() ? first->id : next.front();
  const double s = 0.5 * first->length();
  const core::Point2 p = first->centerline.pointAt(s);
  const double yaw = first->centerline.headingAt(s);
  (void)map.lanesContaining(p);
  const auto match = map.matchPose(p, yaw);
  const auto route = core::planRoute(map, first->id, goal, {}, s);
  if (!route) return;
  const core::AreaOfInterest aoi = core::computeAreaOfInterest(map, *route, p, yaw, 5.0);
  ++reach().routes_planned;
  (void)match;
  for (const core::AoiLane& l : aoi.lanes) {
    ILG_FUZZ_CHECK(map.find(l.lane) != nullptr, "AOI lane is not in the map");
    for (const core::AoiCell& c : l.cells) {
      ILG_FUZZ_CHECK(c.s_begin <= c.s_end, "AOI cell with s_begin > s_end");
      for (const core::Point2& q : c.polygon) ILG_FUZZ_CHECK(finite(q), "non-finite AOI cell vertex");
    }
  }
}

}  // namespace map_checks

using map_checks::checkLaneMapInvariants;
using map_checks::exerciseLaneGraph;

}  // namespace ilg_fuzz
