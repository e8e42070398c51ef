#pragma once

// Small lane maps built in code for the unit tests of the hidden space and the earliest arrival: straight lanes
// 3.5 m wide at 10 m/s, joined by successor links.

#include <cmath>
#include <utility>
#include <vector>

#include "interaction_lane_grid/core/map/lane_map.hpp"

namespace interaction_lane_grid {
namespace test_support {

inline core::LaneBound line(core::Point2 a, core::Point2 b) {
  core::LaneBound bound;
  bound.line = core::Polyline({a, b});
  return bound;
}

/// A straight lane from a to b, 3.5 m wide, speed limit 10 m/s.
inline core::Lane straight(core::LaneId id, core::Point2 a, core::Point2 b) {
  const core::Point2 n = core::Point2(-(b - a).y(), (b - a).x()).normalized() * 1.75;
  core::Lane l = core::makeLane(id, line(a + n, b + n), line(a - n, b - n));
  l.speed_limit_mps = 10.0;
  return l;
}

/// Lanes and their relations, then the map.
struct MapBuilder {
  std::vector<core::Lane> lanes;
  std::vector<core::LaneRelations> rel;
  std::size_t add(core::Lane l) {
    lanes.push_back(std::move(l));
    rel.emplace_back();
    return lanes.size() - 1;
  }
  /// `to` is a successor of `from` (indices returned by add()).
  void link(std::size_t from, std::size_t to) {
    rel[from].successors.push_back(lanes[to].id);
    rel[to].predecessors.push_back(lanes[from].id);
  }
  core::LaneMap build() { return core::LaneMap(lanes, rel, core::LoadReport{}); }
};

/// Lanes 1 (0..100 m along x) and 2 (from (0, -20)) merge over their last 10 m into lane 3 (100..200 m); lane 5
/// branches off lane 1 at its end. The merge conflict is recorded on both lanes.
inline core::LaneMap mergeWithBranchMap() {
  MapBuilder m;
  const auto a = m.add(straight(1, {0, 0}, {100, 0}));
  const auto b = m.add(straight(2, {0, -20}, {100, 0}));
  const auto c = m.add(straight(3, {100, 0}, {200, 0}));
  const auto e = m.add(straight(5, {100, 0}, {150, 30}));
  m.link(a, c);
  m.link(b, c);
  m.link(a, e);
  const double len_b = std::hypot(100.0, 20.0);
  core::Conflict k;
  k.type = core::ConflictType::Merging;
  k.s_begin = 90.0, k.s_end = 100.0, k.other_s_begin = len_b - 10.0, k.other_s_end = len_b;
  k.other = 2;
  m.rel[a].conflicts.push_back(k);
  std::swap(k.s_begin, k.other_s_begin);
  std::swap(k.s_end, k.other_s_end);
  k.other = 1;
  m.rel[b].conflicts.push_back(k);
  return m.build();
}

}  // namespace test_support
}  // namespace interaction_lane_grid
