// The local map window (issue 20: a city-scale map is not sent whole to every consumer): which lanes a window keeps,
// that the relations a consumer reads from the lanes of an AOI inside it are the full map's, and when a new window
// is cut. Maps built in code, with their relations given explicitly.

#include "interaction_lane_grid/core/map/local_map.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <set>
#include <vector>

#include "interaction_lane_grid/core/aoi/area_of_interest.hpp"
#include "interaction_lane_grid/core/common/errors.hpp"

namespace core = interaction_lane_grid::core;
using core::LaneId;
using core::Point2;

namespace {

core::LaneBound bound(double x0, double x1, double y) {
  core::LaneBound b;
  b.line = core::Polyline({Point2(x0, y), Point2(x1, y)});
  return b;
}

/// Two eastbound lanes side by side in 100 m segments from x = 0 to 100 * n: right lanes 1000 + i (y 0..3.5), left
/// lanes 2000 + i (y 3.5..7); a northbound crossing lane 3000 at x = 500..503 (y -50..50) conflicting with the two
/// lanes of segment 5; and a lane 4000 far away (x = 1e4) with no relation.
core::LaneMap road(int n) {
  std::vector<core::Lane> lanes;
  std::vector<core::LaneRelations> rel;
  for (int i = 0; i < n; ++i) {
    for (int side = 0; side < 2; ++side) {
      const double y = 3.5 * side;
      const LaneId id = (side == 0 ? 1000 : 2000) + i;
      lanes.push_back(
          core::makeLane(id, bound(100.0 * i, 100.0 * (i + 1), y + 3.5), bound(100.0 * i, 100.0 * (i + 1), y)));
      core::LaneRelations r;
      if (i > 0) r.predecessors.push_back(id - 1);
      if (i + 1 < n) r.successors.push_back(id + 1);
      if (side == 0) r.left = core::Neighbour{2000 + i, true};
      if (side == 1) r.right = core::Neighbour{1000 + i, true};
      if (i == 5) r.conflicts.push_back(core::Conflict{3000, core::ConflictType::Crossing, 10.5, 0.0, 3.0, 0.0, 7.0});
      rel.push_back(r);
    }
  }
  {
    core::LaneBound l, r;
    l.line = core::Polyline({Point2(500.0, -50.0), Point2(500.0, 50.0)});
    r.line = core::Polyline({Point2(503.0, -50.0), Point2(503.0, 50.0)});
    lanes.push_back(core::makeLane(3000, l, r));
  }
  core::LaneRelations rc;
  rc.conflicts.push_back(core::Conflict{1005, core::ConflictType::Crossing, 10.5, 50.0, 53.5, 500.0, 503.0});
  rc.conflicts.push_back(core::Conflict{2005, core::ConflictType::Crossing, 10.5, 53.5, 57.0, 500.0, 503.0});
  rel.push_back(rc);
  lanes.push_back(core::makeLane(4000, bound(1e4, 1e4 + 50.0, 3.5), bound(1e4, 1e4 + 50.0, 0.0)));
  rel.emplace_back();
  return core::LaneMap(std::move(lanes), std::move(rel), core::LoadReport{});
}

std::set<LaneId> ids(const core::LaneMap& m) {
  std::set<LaneId> s;
  for (const core::Lane& l : m.lanes()) s.insert(l.id);
  return s;
}

bool sameRelations(const core::LaneRelations& a, const core::LaneRelations& b) {
  auto nb = [](const std::optional<core::Neighbour>& n) { return n ? n->id : LaneId{0}; };
  if (a.successors != b.successors || a.predecessors != b.predecessors || nb(a.left) != nb(b.left) ||
      nb(a.right) != nb(b.right) || nb(a.oncoming_left) != nb(b.oncoming_left) || a.reverse != b.reverse ||
      a.conflicts.size() != b.conflicts.size()) {
    return false;
  }
  for (std::size_t k = 0; k < a.conflicts.size(); ++k) {
    if (a.conflicts[k].other != b.conflicts[k].other) return false;
  }
  return true;
}

TEST(LocalMap, KeepsTheDiscAndTwoRingsOfRelations) {
  const core::LaneMap full = road(20);
  core::LocalMapStats st;
  // Centre at x = 1000, radius 150 m: the boxes of segments 8..11 (x 800..1200) are within 100 m; 7 and 12 are 200 m
  // away.
  const core::LaneMap local = core::extractLocalMap(full, Point2(1000.0, 0.0), 150.0, &st);
  std::set<LaneId> want;
  for (int i = 8; i <= 11; ++i) want.insert({1000 + i, 2000 + i});
  EXPECT_EQ(st.core_lanes, want.size());
  // Ring 1: segments 7 and 12; ring 2: segments 6 and 13.
  for (int i : {6, 7, 12, 13}) want.insert({1000 + i, 2000 + i});
  EXPECT_EQ(ids(local), want);
  EXPECT_EQ(st.ring_lanes, 8u);
  // Core and ring-1 lanes keep every relation of the full map; ring-2 lanes lose only references to lanes left
  // out (6's predecessor 5, 13's successor 14; their neighbours are kept).
  for (const core::Lane& l : local.lanes()) {
    const int seg = static_cast<int>(l.id % 1000);
    const bool ring2 = seg == 6 || seg == 13;
    EXPECT_EQ(sameRelations(local.relations(l.id), full.relations(l.id)), !ring2) << "lane " << l.id;
    for (LaneId p : local.relations(l.id).predecessors) EXPECT_NE(local.find(p), nullptr);
    for (LaneId s : local.relations(l.id).successors) EXPECT_NE(local.find(s), nullptr);
  }
  EXPECT_TRUE(local.relations(1006).predecessors.empty());
  EXPECT_TRUE(local.relations(2013).successors.empty());
  EXPECT_EQ(st.dropped_refs, 4u);
  // The geometry is the full map's.
  EXPECT_DOUBLE_EQ(local.lane(1010).length(), full.lane(1010).length());
  EXPECT_EQ(local.lane(1010).centerline.points(), full.lane(1010).centerline.points());
}

TEST(LocalMap, ConflictsAndLanesOutsideTheRelations) {
  const core::LaneMap full = road(20);
  // Centre on the crossing lane, far from the road's other segments: the crossing lane is core, the two lanes it
  // conflicts with are core (they meet the disc), the unrelated far lane is out.
  const core::LaneMap local = core::extractLocalMap(full, Point2(501.5, 40.0), 60.0);
  EXPECT_NE(local.find(3000), nullptr);
  EXPECT_NE(local.find(1005), nullptr);
  EXPECT_NE(local.find(2005), nullptr);
  EXPECT_EQ(local.find(4000), nullptr);
  EXPECT_TRUE(sameRelations(local.relations(3000), full.relations(3000)));
  EXPECT_TRUE(sameRelations(local.relations(1005), full.relations(1005)));
  // A disc around nothing keeps nothing.
  EXPECT_TRUE(core::extractLocalMap(full, Point2(5e4, 5e4), 100.0).empty());
  // A disc over everything is the whole map.
  EXPECT_EQ(ids(core::extractLocalMap(full, Point2(0.0, 0.0), 1e5)), ids(full));
}

TEST(LocalMap, BadArgumentsThrow) {
  const core::LaneMap full = road(3);
  EXPECT_THROW(core::extractLocalMap(full, Point2(NAN, 0.0), 100.0), core::InvalidArgument);
  EXPECT_THROW(core::extractLocalMap(full, Point2(0.0, 0.0), 0.0), core::InvalidArgument);
  EXPECT_THROW(core::extractLocalMap(full, Point2(0.0, 0.0), INFINITY), core::InvalidArgument);
  core::LocalMapParams p;
  p.radius_m = 10.0;
  EXPECT_THROW(core::LocalMapWindow{p}, core::InvalidArgument);
  p = {};
  p.recentre_margin_m = 0.0;
  EXPECT_THROW(core::LocalMapWindow{p}, core::InvalidArgument);
  p.recentre_margin_m = p.radius_m * 0.75;
  EXPECT_THROW(core::LocalMapWindow{p}, core::InvalidArgument);
  p.recentre_margin_m = NAN;
  EXPECT_THROW(core::LocalMapWindow{p}, core::InvalidArgument);
}

core::AreaOfInterest aoiOf(std::vector<LaneId> lanes) {
  core::AreaOfInterest a;
  for (LaneId id : lanes) {
    core::AoiLane l;
    l.lane = id;
    a.lanes.push_back(l);
  }
  return a;
}

TEST(LocalMapWindow, RecentresWhenTheAoiNearsTheEdge) {
  const core::LaneMap full = road(40);
  core::LocalMapParams p;
  p.radius_m = 500.0;
  p.recentre_margin_m = 150.0;
  core::LocalMapWindow w(p);
  const core::AreaOfInterest aoi = aoiOf({1010, 1011, 1012, 2011});
  EXPECT_TRUE(w.needsRecentre(full, aoi));  // no window yet
  auto local = w.recentre(full, Point2(1050.0, 1.75));
  EXPECT_EQ(w.recentres(), 1u);
  EXPECT_FALSE(w.needsRecentre(full, aoi));
  for (LaneId id : {1010, 1011, 1012, 2011}) EXPECT_NE(local->find(id), nullptr);
  // An AOI lane whose box is 350 m + from the centre (the inner disc's edge): 1014 starts at x = 1400, 350 m away:
  // still in; 1015 (x >= 1500, 450 m away) is out of the inner disc but still a core lane of the current window.
  EXPECT_FALSE(w.needsRecentre(full, aoiOf({1014})));
  EXPECT_TRUE(w.needsRecentre(full, aoiOf({1015})));
  EXPECT_NE(local->find(1015), nullptr);
  EXPECT_TRUE(sameRelations(local->relations(1015), full.relations(1015)));
  // Lanes the map does not have do not force a window (the AOI is refused downstream).
  EXPECT_FALSE(w.needsRecentre(full, aoiOf({77})));
  w.reset();
  EXPECT_TRUE(w.needsRecentre(full, aoi));
}

}  // namespace
