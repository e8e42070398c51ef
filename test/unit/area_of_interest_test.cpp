// Area of interest: membership, orders, types, ranges and cells on maps built in code, on the generated case-study
// maps and on the real maps of the shared data folder; status handling and parameter validation.

#include "interaction_lane_grid/core/aoi/area_of_interest.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <optional>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "interaction_lane_grid/core/case_study/case_study_maps.hpp"
#include "interaction_lane_grid/core/common/errors.hpp"
#include "interaction_lane_grid/core/common/geometry.hpp"
#include "interaction_lane_grid/core/map/lane_map.hpp"
#include "interaction_lane_grid/core/map/routing.hpp"

namespace core = interaction_lane_grid::core;
using core::AoiLane;
using core::AoiParams;
using core::AoiStatus;
using core::AreaOfInterest;
using core::InteractionType;
using core::LaneId;
using core::Point2;

namespace {

// ------------------------------------------------------------------------------------------------ helpers

core::LaneBound bound(std::vector<Point2> pts, int64_t way, const std::string& type = "line_thin",
                      const std::string& subtype = "solid") {
  core::LaneBound b;
  b.way_id = way;
  b.type = type;
  b.subtype = subtype;
  b.line = core::Polyline(std::move(pts));
  return b;
}

/// A straight line from a to b sampled every 10 m (bounds of real maps have intermediate vertices too).
std::vector<Point2> line(Point2 a, Point2 b) {
  const int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / 10.0)));
  std::vector<Point2> pts;
  for (int i = 0; i <= n; ++i) pts.push_back(a + (b - a) * (static_cast<double>(i) / n));
  return pts;
}

core::Route routeOf(const std::vector<LaneId>& lanes) {
  core::Route r;
  for (std::size_t i = 0; i < lanes.size(); ++i) {
    r.steps.push_back({lanes[i], i == 0 ? core::Transition::Start : core::Transition::Follow});
  }
  return r;
}

core::Route plan(const core::LaneMap& map, LaneId from, LaneId to) {
  core::RouteFailure why;
  auto r = core::planRoute(map, from, to, {}, 0.0, &why);
  if (!r) throw std::runtime_error("test route: " + why.reason);
  return *r;
}

double rangeLength(const AoiLane& a) { return a.s_end - a.s_begin; }

std::set<LaneId> laneSet(const AreaOfInterest& aoi, int order = 0) {
  std::set<LaneId> s;
  for (const AoiLane& l : aoi.lanes) {
    if (order == 0 || l.order == order) s.insert(l.lane);
  }
  return s;
}

std::string describe(const AreaOfInterest& aoi) {
  std::string s = std::string(core::toString(aoi.status)) + " (" + aoi.message + "):";
  for (const AoiLane& l : aoi.lanes) {
    s += " " + std::to_string(l.lane) + "/" + std::to_string(l.order) + core::toString(l.type)[0] + "[" +
         std::to_string(l.s_begin) + "," + std::to_string(l.s_end) + "]";
  }
  return s;
}

/// Invariants every AOI must satisfy, whatever the map. Reports failures through gtest.
void checkInvariants(const core::LaneMap& map, const AreaOfInterest& aoi, const std::string& ctx) {
  SCOPED_TRACE(ctx + " " + describe(aoi));
  std::set<LaneId> seen;
  std::map<LaneId, const AoiLane*> by_id;
  for (const AoiLane& l : aoi.lanes) {
    EXPECT_TRUE(seen.insert(l.lane).second) << "lane " << l.lane << " twice";
    by_id[l.lane] = &l;
  }
  std::set<LaneId> path;
  for (const core::PathPiece& p : aoi.path) {
    EXPECT_TRUE(path.insert(p.lane).second) << "path lane " << p.lane << " twice";
    EXPECT_LE(p.s_begin, p.s_end + 1e-9);
  }
  // The path is continuous in distance.
  for (std::size_t i = 1; i < aoi.path.size(); ++i) {
    const core::PathPiece& a = aoi.path[i - 1];
    const core::PathPiece& b = aoi.path[i];
    EXPECT_NEAR(a.distance_begin + (a.s_end - a.s_begin), b.distance_begin, 1e-6) << "path gap before " << b.lane;
  }
  for (const AoiLane& l : aoi.lanes) {
    SCOPED_TRACE("lane " + std::to_string(l.lane));
    const core::Lane& lane = map.lane(l.lane);
    EXPECT_TRUE(l.order == 1 || l.order == 2);
    EXPECT_GE(l.s_begin, -1e-9);
    EXPECT_LE(l.s_end, lane.length() + 1e-9);
    EXPECT_LE(l.s_begin, l.s_end);
    if (l.type == InteractionType::Keeping) {
      EXPECT_EQ(l.order, 1);
      EXPECT_TRUE(path.count(l.lane)) << "keeping lane not on the path";
    } else {
      EXPECT_FALSE(path.count(l.lane)) << "path lane with a non-keeping type";
      ASSERT_FALSE(l.interacts_with.empty());
      for (LaneId w : l.interacts_with) {
        auto it = by_id.find(w);
        ASSERT_NE(it, by_id.end()) << "interacts with " << w << " which is not in the AOI";
        if (l.order == 1) {
          EXPECT_TRUE(path.count(w)) << "AOI(1) lane interacts with " << w << ", not a path lane";
        } else {
          EXPECT_EQ(it->second->order, 1) << "AOI(2) lane interacts with " << w << ", not an AOI(1) lane";
          // It may be a path lane: lane-change neighbours of the path are secondary (paper III-A).
        }
      }
      if (l.leads_into != 0) {
        // An upstream continuation: it leads into an AOI lane of the same order (or, for the rear span of a
        // secondary lane-change neighbour, into a lane that is also primary by another interaction).
        auto it = by_id.find(l.leads_into);
        ASSERT_NE(it, by_id.end());
        EXPECT_LE(it->second->order, l.order);
        const auto& succ = map.relations(l.lane).successors;
        EXPECT_NE(std::find(succ.begin(), succ.end(), l.leads_into), succ.end());
      } else {
        // A direct interaction: a map relation with the lane it interacts with.
        const LaneId w = l.interaction.other;
        EXPECT_EQ(l.interaction.lane, l.lane);
        const core::LaneRelations& r = map.relations(l.lane);
        bool related = false;
        for (const core::Conflict& c : r.conflicts) {
          related |= c.other == w && c.type != core::ConflictType::Diverging;
        }
        related |= (r.left && r.left->id == w) || (r.right && r.right->id == w);
        related |= l.type == InteractionType::ChangingOncoming && r.oncoming_left && r.oncoming_left->id == w;
        related |= std::find(r.successors.begin(), r.successors.end(), w) != r.successors.end();
        EXPECT_TRUE(related) << "no merging/crossing/neighbour/successor relation with " << w;
      }
    }
    // Cells tile the pruned range: contiguous stations, areas adding up to the piece's area.
    if (l.cells.empty()) {
      EXPECT_LT(rangeLength(l), 1e-3) << "a non-empty range without cells";
      continue;
    }
    std::vector<const core::AoiCell*> by_s;
    double area = 0.0;
    for (std::size_t k = 0; k < l.cells.size(); ++k) {
      const core::AoiCell& c = l.cells[k];
      EXPECT_EQ(c.index, k);
      EXPECT_EQ(c.lane, l.lane);
      EXPECT_LT(c.s_begin, c.s_end);
      area += core::signedArea(c.polygon);
      by_s.push_back(&c);
      // Distances are monotonic from the interaction point / the rear end: a planner walks them in order.
      if (k > 0) {
        EXPECT_GE(c.distance, l.cells[k - 1].distance - 1e-9) << "cell " << k;
      }
    }
    std::sort(by_s.begin(), by_s.end(), [](auto* a, auto* b) { return a->s_begin < b->s_begin; });
    EXPECT_NEAR(by_s.front()->s_begin, l.s_begin, 1e-9);
    EXPECT_NEAR(by_s.back()->s_end, l.s_end, 1e-9);
    for (std::size_t k = 1; k < by_s.size(); ++k) EXPECT_NEAR(by_s[k]->s_begin, by_s[k - 1]->s_end, 1e-9);
    const double whole = core::signedArea(lane.slicePolygon(l.s_begin, l.s_end));
    EXPECT_NEAR(area, whole, std::max(0.01 * std::abs(whole), 1e-6)) << "cells do not tile the piece";
  }
}

// ------------------------------------------------------------------------------------------------ 3-lane road

/// Three eastbound lanes in three segments (x -100..0, 0..200, 200..400): right R (ids 100+k), middle M (200+k),
/// left L (300+k), 3.5 m wide. The R|M line and the M|L line have the given subtypes (dashed allows changes).
core::LaneMap threeLaneRoad(const std::string& rm = "dashed", const std::string& ml = "solid") {
  std::vector<core::Lane> lanes;
  const double xs[] = {-100.0, 0.0, 200.0, 400.0};
  for (int k = 0; k < 3; ++k) {
    const double x0 = xs[k], x1 = xs[k + 1];
    const int64_t w = 1000 + 10 * k;
    auto at = [&](double y, int64_t id, const std::string& type, const std::string& sub) {
      return bound(line({x0, y}, {x1, y}), id, type, sub);
    };
    lanes.push_back(core::makeLane(100 + k, at(-1.75, w + 1, "line_thin", rm), at(-5.25, w, "curbstone", "high")));
    lanes.push_back(core::makeLane(200 + k, at(1.75, w + 2, "line_thin", ml), at(-1.75, w + 1, "line_thin", rm)));
    lanes.push_back(core::makeLane(300 + k, at(5.25, w + 3, "curbstone", "high"), at(1.75, w + 2, "line_thin", ml)));
  }
  return core::LaneMap(std::move(lanes), {});
}

TEST(AoiThreeLaneRoad, MiddleLaneEgoKeepsItsLaneAndChangesOnlyAcrossTheDashedLine) {
  const core::LaneMap map = threeLaneRoad("dashed", "solid");
  ASSERT_TRUE(map.laneChangeAllowed(201, 101));
  ASSERT_FALSE(map.laneChangeAllowed(201, 301));
  // Neighbours as AOI(1) changing lanes (lane_change_neighbours_primary, the choice before issue 16; the paper's
  // default, AOI(2), is AoiOrders.NeighboursAreSecondaryUnlessThePathChangesIntoThem): their geometry is the same.
  AoiParams primary;
  primary.lane_change_neighbours_primary = true;
  const AreaOfInterest aoi = core::computeAreaOfInterest(map, routeOf({201, 202}), {40.0, 0.0}, 0.0, 10.0, primary);
  ASSERT_EQ(aoi.status, AoiStatus::Ok) << aoi.message;
  EXPECT_EQ(aoi.ego_lane, 201);
  EXPECT_NEAR(aoi.ego_s, 40.0, 1e-6);
  EXPECT_NEAR(aoi.path_length_ahead, 100.0, 1e-9);
  ASSERT_EQ(aoi.path.size(), 1u);
  EXPECT_NEAR(aoi.path[0].s_begin, 20.0, 1e-6);
  EXPECT_NEAR(aoi.path[0].s_end, 140.0, 1e-6);
  EXPECT_EQ(laneSet(aoi, 1), (std::set<LaneId>{201, 101, 100})) << describe(aoi);
  // The ego lane's predecessor beyond the 20 m behind is a neighbour of the right lane's rear span: secondary.
  EXPECT_EQ(laneSet(aoi, 2), (std::set<LaneId>{200})) << describe(aoi);
  EXPECT_EQ(aoi.find(301), nullptr) << "solid line: no lane change, no interaction";

  const AoiLane* m = aoi.find(201);
  ASSERT_NE(m, nullptr);
  EXPECT_EQ(m->type, InteractionType::Keeping);
  EXPECT_EQ(m->order, 1);
  EXPECT_TRUE(m->interacts_with.empty());
  ASSERT_EQ(m->cells.size(), 120u);  // 20 m behind + 100 m ahead in 1 m cells
  EXPECT_NEAR(m->cells.front().distance, -19.5, 1e-6);
  EXPECT_NEAR(m->cells.back().distance, 99.5, 1e-6);
  EXPECT_NEAR(m->cells[20].s_begin, 40.0, 1e-6);  // the ego sits on a cell boundary
  for (const core::AoiCell& c : m->cells) EXPECT_NEAR(c.s_end - c.s_begin, 1.0, 1e-6);

  // Right neighbour: alongside the path plus 50 m rear span from the ego, continued on its predecessor.
  const AoiLane* r = aoi.find(101);
  ASSERT_NE(r, nullptr);
  EXPECT_EQ(r->type, InteractionType::Changing);
  EXPECT_EQ(r->order, 1);
  EXPECT_EQ(r->interacts_with, std::vector<LaneId>{201});
  EXPECT_EQ(r->leads_into, 0);
  EXPECT_NEAR(r->interaction.s, 40.0, 1e-3);
  EXPECT_NEAR(r->interaction.distance, 0.0, 1e-3);
  EXPECT_NEAR(r->s_begin, 0.0, 1e-3);
  EXPECT_NEAR(r->s_end, 140.0, 1e-3);
  EXPECT_EQ(r->cells.size(), 140u);
  const AoiLane* r0 = aoi.find(100);
  ASSERT_NE(r0, nullptr);
  EXPECT_EQ(r0->type, InteractionType::Changing);
  EXPECT_EQ(r0->leads_into, 101);
  EXPECT_NEAR(r0->s_begin, 90.0, 1e-3);
  EXPECT_NEAR(r0->s_end, 100.0, 1e-3);
  EXPECT_EQ(r0->cells.size(), 10u);
  EXPECT_NEAR(r0->cells.front().distance, -49.5, 1e-3);
  EXPECT_NEAR(r0->cells.back().distance, -40.5, 1e-3);
  checkInvariants(map, aoi, "three lanes");
}

TEST(AoiThreeLaneRoad, ForbiddenLaneChangesOnlyWithTheParameter) {
  const core::LaneMap map = threeLaneRoad("dashed", "solid");
  AoiParams p;
  p.include_forbidden_lane_changes = true;
  p.lane_change_neighbours_primary = true;
  const AreaOfInterest aoi = core::computeAreaOfInterest(map, routeOf({201, 202}), {40.0, 0.0}, 0.0, 10.0, p);
  EXPECT_EQ(laneSet(aoi, 1), (std::set<LaneId>{201, 101, 100, 301, 300})) << describe(aoi);
  const AoiLane* l = aoi.find(301);
  ASSERT_NE(l, nullptr);
  EXPECT_EQ(l->type, InteractionType::Changing);
  EXPECT_EQ(l->order, 1);
  checkInvariants(map, aoi, "forbidden");
}

TEST(AoiThreeLaneRoad, SecondaryLaneChangingIsPrunedToItsShortSpan) {
  // Ego on the left lane, all lines dashed: the middle lane is AOI(1), the right lane AOI(2) through it.
  const core::LaneMap map = threeLaneRoad("dashed", "dashed");
  AoiParams primary;  // the middle lane AOI(1) only as lane_change_neighbours_primary has it
  primary.lane_change_neighbours_primary = true;
  const AreaOfInterest aoi = core::computeAreaOfInterest(map, routeOf({301, 302}), {40.0, 3.5}, 0.0, 10.0, primary);
  ASSERT_EQ(aoi.status, AoiStatus::Ok) << aoi.message;
  EXPECT_EQ(laneSet(aoi, 1), (std::set<LaneId>{301, 201, 200})) << describe(aoi);
  EXPECT_EQ(laneSet(aoi, 2), (std::set<LaneId>{101, 100, 300})) << describe(aoi);
  const AoiLane* r = aoi.find(101);
  ASSERT_NE(r, nullptr);
  EXPECT_EQ(r->type, InteractionType::Changing);
  EXPECT_EQ(r->interacts_with, std::vector<LaneId>{201});
  // Alongside the middle lane's range [0, 140] ...
  EXPECT_NEAR(r->s_begin, 0.0, 1e-3);
  EXPECT_NEAR(r->s_end, 140.0, 1e-3);
  // ... and alongside the middle lane's rear span [90, 100] on its predecessor, plus the 30 m secondary span
  // upstream, not the 50 m primary rear span.
  const AoiLane* m0 = aoi.find(200);
  ASSERT_NE(m0, nullptr);
  EXPECT_NEAR(m0->s_begin, 90.0, 1e-3);
  const AoiLane* r0 = aoi.find(100);
  ASSERT_NE(r0, nullptr);
  EXPECT_NEAR(r0->s_begin, 60.0, 1e-3);
  EXPECT_NEAR(r0->s_end, 100.0, 1e-3);
  checkInvariants(map, aoi, "secondary changing");
}

TEST(AoiThreeLaneRoad, PathFollowsARouteLaneChangeAtTheSameStation) {
  const core::LaneMap map = threeLaneRoad("dashed", "solid");
  // The route changes right where the ego is (the router counts a change where the lane is entered).
  core::Route route;
  route.steps = {{201, core::Transition::Start}, {101, core::Transition::ChangeRight}, {102, core::Transition::Follow}};
  const AreaOfInterest aoi = core::computeAreaOfInterest(map, route, {40.0, 0.0}, 0.0, 10.0, {});
  ASSERT_EQ(aoi.status, AoiStatus::Ok) << aoi.message;
  checkInvariants(map, aoi, "lane change route");
  ASSERT_EQ(aoi.path.size(), 2u);
  EXPECT_EQ(aoi.path[0].lane, 201);
  EXPECT_NEAR(aoi.path[0].s_begin, 20.0, 1e-6);
  EXPECT_NEAR(aoi.path[0].s_end, 40.0, 1e-6);
  EXPECT_EQ(aoi.path[1].lane, 101);
  EXPECT_EQ(aoi.path[1].via, core::Transition::ChangeRight);
  EXPECT_NEAR(aoi.path[1].s_begin, 40.0, 1e-6);  // the same longitudinal station
  EXPECT_NEAR(aoi.path[1].distance_begin, 0.0, 1e-6);
  EXPECT_NEAR(aoi.path[1].s_end, 140.0, 1e-6);
  EXPECT_NEAR(aoi.path_length_ahead, 100.0, 1e-6);
  // The lane the ego leaves stays in the AOI alongside the path; the target lane keeps its rear span.
  const AoiLane* src = aoi.find(201);
  ASSERT_NE(src, nullptr);
  EXPECT_EQ(src->type, InteractionType::Keeping);
  EXPECT_NEAR(src->s_end, 140.0, 1e-3);
  const AoiLane* dst = aoi.find(101);
  ASSERT_NE(dst, nullptr);
  EXPECT_EQ(dst->type, InteractionType::Keeping);
  EXPECT_NEAR(dst->s_begin, 0.0, 1e-3);
  ASSERT_NE(aoi.find(100), nullptr);
  EXPECT_EQ(aoi.find(100)->type, InteractionType::Changing);
  EXPECT_NEAR(aoi.find(100)->s_begin, 90.0, 1e-3);
  EXPECT_NEAR(aoi.find(100)->cells.front().distance, -49.5, 1e-3);
  EXPECT_EQ(aoi.find(301), nullptr);
}

// ------------------------------------------------------------------------------------------------ merge, cross

/// Main road A1 (x 0..100), A2 (100..200), A3 (200..300) eastbound on y in [-1.75, 1.75]; an on-ramp K0 -> K joining
/// A2 with a taper that overlaps A1 (merging); a northbound road C0 (y -100..-20), C1 (-20..20), C2 (20..100) on x in
/// [148.25, 151.75] crossing A2; an eastbound road E0 (x 80..140), E1 (140..220) on y in [-51.75, -48.25] crossing C0;
/// an exit D leaving A2's end (diverging from A3).
core::LaneMap junctionMap() {
  std::vector<core::Lane> lanes;
  auto lane = [&](LaneId id, std::vector<Point2> l, std::vector<Point2> r, int64_t wl, int64_t wr,
                  const std::string& sub = "solid") {
    lanes.push_back(
        core::makeLane(id, bound(std::move(l), wl, "line_thin", sub), bound(std::move(r), wr, "line_thin", sub)));
  };
  const double h = 1.75;
  for (int k = 0; k < 3; ++k) {
    const double x0 = 100.0 * k, x1 = x0 + 100.0;
    lane(11 + k, line({x0, h}, {x1, h}), line({x0, -h}, {x1, -h}), 500 + 2 * k, 501 + 2 * k);
  }
  // Ramp: straight taper from (40, -7.75) to A2's start, its left bound entering A1 at x ~ 72.9.
  const Point2 u = Point2(60.0, 7.75).normalized();
  lane(21, line({40.0, -6.0}, {100.0, h}), line({40.0, -9.5}, {100.0, -h}), 520, 521);
  lane(20, line(Point2(40.0, -6.0) - 100.0 * u, {40.0, -6.0}), line(Point2(40.0, -9.5) - 100.0 * u, {40.0, -9.5}), 522,
       523);
  const double cx0 = 148.25, cx1 = 151.75;
  lane(30, line({cx0, -100.0}, {cx0, -20.0}), line({cx1, -100.0}, {cx1, -20.0}), 530, 531);
  lane(31, line({cx0, -20.0}, {cx0, 20.0}), line({cx1, -20.0}, {cx1, 20.0}), 532, 533);
  lane(32, line({cx0, 20.0}, {cx0, 100.0}), line({cx1, 20.0}, {cx1, 100.0}), 534, 535);
  lane(40, line({80.0, -48.25}, {140.0, -48.25}), line({80.0, -51.75}, {140.0, -51.75}), 540, 541);
  lane(41, line({140.0, -48.25}, {220.0, -48.25}), line({140.0, -51.75}, {220.0, -51.75}), 542, 543);
  lane(50, line({200.0, h}, {300.0, -20.0}), line({200.0, -h}, {300.0, -23.5}), 550, 551);
  return core::LaneMap(std::move(lanes), {});
}

const core::Conflict& conflictOf(const core::LaneMap& map, LaneId a, LaneId b) {
  for (const core::Conflict& c : map.relations(a).conflicts) {
    if (c.other == b) return c;
  }
  throw std::runtime_error("no conflict " + std::to_string(a) + " / " + std::to_string(b));
}

TEST(AoiJunction, MapHasTheIntendedRelations) {
  const core::LaneMap map = junctionMap();
  EXPECT_EQ(conflictOf(map, 11, 21).type, core::ConflictType::Merging);
  EXPECT_EQ(conflictOf(map, 12, 31).type, core::ConflictType::Crossing);
  EXPECT_EQ(conflictOf(map, 30, 41).type, core::ConflictType::Crossing);
  EXPECT_EQ(conflictOf(map, 13, 50).type, core::ConflictType::Diverging);
  EXPECT_EQ(map.relations(21).successors, std::vector<LaneId>{12});
}

TEST(AoiJunction, MergingCrossingAndSecondaryLanesWithExactRanges) {
  const core::LaneMap map = junctionMap();
  AoiParams p;
  p.horizon = 150.0;
  const AreaOfInterest aoi = core::computeAreaOfInterest(map, routeOf({11, 12, 13}), {60.0, 0.0}, 0.0, 10.0, p);
  ASSERT_EQ(aoi.status, AoiStatus::Ok) << aoi.message;
  checkInvariants(map, aoi, "junction");
  EXPECT_EQ(laneSet(aoi, 1), (std::set<LaneId>{11, 12, 13, 21, 20, 31, 30})) << describe(aoi);
  EXPECT_EQ(laneSet(aoi, 2), (std::set<LaneId>{41, 40})) << describe(aoi);
  EXPECT_EQ(aoi.find(50), nullptr) << "a diverging lane is not an interaction";
  EXPECT_EQ(aoi.find(32), nullptr) << "the crossing road's far side is not upstream";

  // Path: 20 m behind, 150 m ahead over three lanes.
  ASSERT_EQ(aoi.path.size(), 3u);
  EXPECT_NEAR(aoi.path[0].s_begin, 40.0, 1e-6);
  EXPECT_NEAR(aoi.path[2].s_end, 10.0, 1e-6);
  EXPECT_EQ(aoi.find(11)->cells.size(), 60u);
  EXPECT_EQ(aoi.find(12)->cells.size(), 100u);
  EXPECT_EQ(aoi.find(13)->cells.size(), 10u);

  // Merging: the interaction point is where the ramp starts to overlap A1; cells walk from it upstream.
  const core::Conflict& km = conflictOf(map, 21, 11);
  const AoiLane* k = aoi.find(21);
  ASSERT_NE(k, nullptr);
  EXPECT_EQ(k->type, InteractionType::Merging);
  EXPECT_EQ(k->interacts_with, std::vector<LaneId>{11});
  EXPECT_NEAR(k->interaction.s, km.s_begin, 1e-9);
  EXPECT_NEAR(k->interaction.other_s, km.other_s_begin, 1e-9);
  EXPECT_NEAR(k->interaction.distance, km.other_s_begin - 60.0, 1e-6);
  EXPECT_NEAR(k->s_begin, 0.0, 1e-9);
  EXPECT_NEAR(k->s_end, km.s_begin, 1e-9);
  ASSERT_FALSE(k->cells.empty());
  EXPECT_NEAR(k->cells.front().s_end, km.s_begin, 1e-9);
  EXPECT_NEAR(k->cells.front().distance, k->interaction.distance + 0.5, 1e-6);
  const AoiLane* k0 = aoi.find(20);
  ASSERT_NE(k0, nullptr);
  EXPECT_EQ(k0->type, InteractionType::Merging);
  EXPECT_EQ(k0->leads_into, 21);
  EXPECT_EQ(k0->interaction.lane, 21);  // inherited from the lane it leads into
  EXPECT_NEAR(k0->s_begin, 0.0, 1e-9);  // 150 m upstream reach beyond the ramp's 100 m
  EXPECT_NEAR(k0->s_end, map.lane(20).length(), 1e-9);
  // The distance counts through: K0's downstream end is as far as K's start.
  EXPECT_NEAR(k0->distanceAt(k0->s_end), k->distanceAt(0.0), 1e-9);

  // Crossing: C1 crosses A2 about 48.25 m after its start.
  const core::Conflict& cc = conflictOf(map, 31, 12);
  const AoiLane* c1 = aoi.find(31);
  ASSERT_NE(c1, nullptr);
  EXPECT_EQ(c1->type, InteractionType::Crossing);
  EXPECT_EQ(c1->order, 1);
  EXPECT_NEAR(cc.other_s_begin, 48.25, 0.3);
  EXPECT_NEAR(c1->interaction.distance, 40.0 + cc.other_s_begin, 1e-6);
  EXPECT_NEAR(c1->s_end, cc.s_begin, 1e-9);
  const AoiLane* c0 = aoi.find(30);
  ASSERT_NE(c0, nullptr);
  EXPECT_EQ(c0->leads_into, 31);
  EXPECT_NEAR(c0->s_begin, 0.0, 1e-9);
  EXPECT_EQ(c0->cells.size(), 80u);
  EXPECT_NEAR(c0->cells.front().distance, c1->interaction.distance + cc.s_begin + 0.5, 1e-6);

  // Secondary: E1 crosses C0; the shared space plus 30 m upstream (onto E0).
  const core::Conflict& ec = conflictOf(map, 41, 30);
  const AoiLane* e1 = aoi.find(41);
  ASSERT_NE(e1, nullptr);
  EXPECT_EQ(e1->order, 2);
  EXPECT_EQ(e1->type, InteractionType::Crossing);
  EXPECT_EQ(e1->interacts_with, std::vector<LaneId>{30});
  EXPECT_NEAR(e1->s_begin, 0.0, 1e-9);
  EXPECT_NEAR(e1->s_end, ec.s_end, 1e-9);
  EXPECT_NEAR(e1->interaction.distance, c0->distanceAt(ec.other_s_begin), 1e-9);
  const AoiLane* e0 = aoi.find(40);
  ASSERT_NE(e0, nullptr);
  EXPECT_EQ(e0->order, 2);
  EXPECT_NEAR(rangeLength(*e0), 30.0 - ec.s_begin, 1e-6);
}

TEST(AoiJunction, InteractionsBeyondThePrunedPathAreLeftOut) {
  const core::LaneMap map = junctionMap();
  AoiParams p;
  p.horizon = 40.0;  // up to A1's end: the merge is in, the crossing on A2 is not
  const AreaOfInterest aoi = core::computeAreaOfInterest(map, routeOf({11, 12, 13}), {60.0, 0.0}, 0.0, 10.0, p);
  ASSERT_EQ(aoi.status, AoiStatus::Ok) << aoi.message;
  EXPECT_EQ(laneSet(aoi), (std::set<LaneId>{11, 21, 20})) << describe(aoi);
  EXPECT_NEAR(rangeLength(*aoi.find(21)) + rangeLength(*aoi.find(20)), 40.0, 1e-6);  // upstream = horizon
  // The upstream reach of a merging lane is its own parameter.
  p.interaction_upstream = 10.0;
  const AreaOfInterest shorter = core::computeAreaOfInterest(map, routeOf({11, 12, 13}), {60.0, 0.0}, 0.0, 10.0, p);
  ASSERT_NE(shorter.find(21), nullptr);
  EXPECT_NEAR(rangeLength(*shorter.find(21)), 10.0, 1e-6);
  EXPECT_EQ(shorter.find(20), nullptr);
  checkInvariants(map, shorter, "short upstream");
}

TEST(AoiJunction, TimeHorizonAndCellGrowth) {
  const core::LaneMap map = junctionMap();
  AoiParams p;
  p.horizon = 40.0;
  p.horizon_time = 10.0;  // 15 m/s -> 150 m
  const AreaOfInterest aoi = core::computeAreaOfInterest(map, routeOf({11, 12, 13}), {60.0, 0.0}, 0.0, 15.0, p);
  EXPECT_NEAR(aoi.horizon, 150.0, 1e-9);
  EXPECT_NE(aoi.find(31), nullptr);

  p.horizon = 150.0;
  p.horizon_time = 0.0;
  p.cell_growth = 1.0;
  const AreaOfInterest grown = core::computeAreaOfInterest(map, routeOf({11, 12, 13}), {60.0, 0.0}, 0.0, 15.0, p);
  checkInvariants(map, grown, "growth");
  const AoiLane* a2 = grown.find(12);
  ASSERT_NE(a2, nullptr);
  ASSERT_GT(a2->cells.size(), 3u);
  EXPECT_LT(a2->cells.size(), 100u);
  // Steps grow with distance (the last cell may absorb a remainder, so compare the first and the one before last).
  const auto& c = a2->cells;
  EXPECT_GT(c[c.size() - 2].s_end - c[c.size() - 2].s_begin, 1.3 * (c[0].s_end - c[0].s_begin));
}

// ------------------------------------------------------------------------------------------------ case studies

namespace ti = core::case_study::t_intersection;
namespace ot = core::case_study::overtaking;
namespace rb = core::case_study::roundabout;

struct CaseStudyRun {
  core::LaneMap map;
  AreaOfInterest aoi;
};

CaseStudyRun runCaseStudy(core::CaseStudy which, const AoiParams& p = {}) {
  CaseStudyRun r{core::loadLaneMapFromString(core::caseStudyMapXml(which)), {}};
  const core::CaseStudyDemo demo = core::caseStudyDemo(which);
  const core::Route route = plan(r.map, demo.start_lanelet_id, demo.goal_lanelet_id);
  r.aoi = core::computeAreaOfInterest(r.map, route, {demo.x, demo.y}, demo.yaw, 8.0, p);
  return r;
}

TEST(AoiCaseStudy, TIntersectionMatchesThePaper) {
  const CaseStudyRun r = runCaseStudy(core::CaseStudy::TIntersection);
  const AreaOfInterest& aoi = r.aoi;
  ASSERT_EQ(aoi.status, AoiStatus::Ok) << aoi.message;
  checkInvariants(r.map, aoi, "t-intersection");
  EXPECT_EQ(aoi.ego_lane, ti::kRightTurnLane);
  // Lane keeping: the right-turn lane, its connector and the eastbound lane after the junction.
  for (LaneId id : {ti::kRightTurnLane, ti::kRightTurnConnector, ti::kEastboundEast}) {
    ASSERT_NE(aoi.find(id), nullptr) << id;
    EXPECT_EQ(aoi.find(id)->type, InteractionType::Keeping) << id;
  }
  // Lane merging: the main-road lane from the left, primary order, followed upstream.
  const AoiLane* merge = aoi.find(ti::kEastboundJunction);
  ASSERT_NE(merge, nullptr);
  EXPECT_EQ(merge->order, 1);
  EXPECT_EQ(merge->type, InteractionType::Merging);
  EXPECT_EQ(merge->interacts_with, std::vector<LaneId>{ti::kRightTurnConnector});
  const AoiLane* west = aoi.find(ti::kEastboundWest);
  ASSERT_NE(west, nullptr);
  EXPECT_EQ(west->order, 1);
  EXPECT_EQ(west->leads_into, ti::kEastboundJunction);
  // Upstream to the horizon from the interaction point.
  EXPECT_NEAR(merge->interaction.s + rangeLength(*west), 100.0, 1e-6);
  // The left-turn lane beside the ego: no lane change allowed, so not primary; secondary because its connector
  // crosses the merging lane; pruned within the 30 m secondary span.
  ASSERT_FALSE(r.map.laneChangeAllowed(ti::kRightTurnLane, ti::kLeftTurnLane));
  const AoiLane* conn = aoi.find(ti::kLeftTurnConnector);
  ASSERT_NE(conn, nullptr);
  EXPECT_EQ(conn->order, 2);
  EXPECT_EQ(conn->type, InteractionType::Crossing);
  EXPECT_EQ(conn->interacts_with, std::vector<LaneId>{ti::kEastboundJunction});
  const AoiLane* left = aoi.find(ti::kLeftTurnLane);
  ASSERT_NE(left, nullptr);
  EXPECT_EQ(left->order, 2);
  EXPECT_EQ(left->leads_into, ti::kLeftTurnConnector);
  double upstream = conn->interaction.s - conn->s_begin;
  for (const AoiLane& l : aoi.lanes) {
    if (l.order == 2 && l.interaction.lane == ti::kLeftTurnConnector && l.leads_into != 0) upstream += rangeLength(l);
  }
  EXPECT_NEAR(upstream, 30.0, 1e-6) << "pruned very early";
  EXPECT_EQ(aoi.find(ti::kApproach)->type, InteractionType::Keeping);  // 20 m behind the ego
  EXPECT_EQ(aoi.find(ti::kStemExit), nullptr);
  EXPECT_EQ(aoi.find(ti::kWestboundWest), nullptr);
  // Distances grow from the interaction point upstream along the merging lane.
  EXPECT_NEAR(merge->cells.front().distance, merge->interaction.distance + 0.5, 0.3);
  EXPECT_GT(west->cells.front().distance, merge->cells.back().distance);

  // With forbidden lane changes included (as if the line were dashed), the left-turn lane stays secondary (the
  // paper's orders); with lane_change_neighbours_primary it becomes primary (lane changing).
  AoiParams p;
  p.include_forbidden_lane_changes = true;
  const CaseStudyRun f2 = runCaseStudy(core::CaseStudy::TIntersection, p);
  ASSERT_NE(f2.aoi.find(ti::kLeftTurnLane), nullptr);
  EXPECT_EQ(f2.aoi.find(ti::kLeftTurnLane)->order, 2);
  checkInvariants(f2.map, f2.aoi, "t-intersection forbidden, paper orders");
  p.lane_change_neighbours_primary = true;
  const CaseStudyRun f = runCaseStudy(core::CaseStudy::TIntersection, p);
  ASSERT_NE(f.aoi.find(ti::kLeftTurnLane), nullptr);
  EXPECT_EQ(f.aoi.find(ti::kLeftTurnLane)->order, 1);
  EXPECT_EQ(f.aoi.find(ti::kLeftTurnLane)->type, InteractionType::Changing);
  checkInvariants(f.map, f.aoi, "t-intersection forbidden");
}

TEST(AoiCaseStudy, OvertakingNeighboursAreLaneChangingWithARearSpan) {
  const CaseStudyRun r = runCaseStudy(core::CaseStudy::Overtaking);
  const AreaOfInterest& aoi = r.aoi;
  ASSERT_EQ(aoi.status, AoiStatus::Ok) << aoi.message;
  checkInvariants(r.map, aoi, "overtaking");
  // Keeping the middle lane: the neighbours are AOI(2) (paper III-A).
  for (const AoiLane& l : aoi.lanes) {
    if (l.order == 1) {
      EXPECT_EQ(l.type, InteractionType::Keeping) << l.lane;
    }
  }
  for (const auto* side : {&ot::kLeftLane, &ot::kRightLane}) {
    double min_d = 1e9, max_d = -1e9;
    for (LaneId id : *side) {
      const AoiLane* l = aoi.find(id);
      if (l == nullptr) continue;
      EXPECT_EQ(l->order, 2);
      EXPECT_EQ(l->type, InteractionType::Changing);
      for (const core::AoiCell& c : l->cells) {
        min_d = std::min(min_d, c.distance);
        max_d = std::max(max_d, c.distance);
      }
    }
    EXPECT_NEAR(min_d, -49.5, 1e-3) << "50 m rear span";
    EXPECT_NEAR(max_d, 99.5, 1e-3) << "alongside the 100 m path";
  }
  for (LaneId id : ot::kMiddleLane) {
    if (const AoiLane* l = aoi.find(id)) {
      EXPECT_EQ(l->type, InteractionType::Keeping);
    }
  }
}

TEST(AoiCaseStudy, RoundaboutEntriesMergeAndTheRingAheadIsKept) {
  const CaseStudyRun r = runCaseStudy(core::CaseStudy::Roundabout);
  const AreaOfInterest& aoi = r.aoi;
  ASSERT_EQ(aoi.status, AoiStatus::Ok) << aoi.message;
  checkInvariants(r.map, aoi, "roundabout");
  // Path: south entry, its connector, the outer ring east side, the north exit connector.
  const LaneId path_lanes[] = {rb::kArmEntry[3], rb::kEntryConnector[3], rb::kOuterRing[7], rb::kOuterRing[0],
                               rb::kOuterRing[1]};
  for (LaneId id : path_lanes) {
    ASSERT_NE(aoi.find(id), nullptr) << id;
    EXPECT_EQ(aoi.find(id)->type, InteractionType::Keeping) << id;
  }
  // The east entry merges into the ring ahead of the ego.
  const AoiLane* east = aoi.find(rb::kEntryConnector[0]);
  ASSERT_NE(east, nullptr);
  EXPECT_EQ(east->order, 1);
  EXPECT_EQ(east->type, InteractionType::Merging);
  EXPECT_EQ(east->interacts_with, std::vector<LaneId>{rb::kOuterRing[0]});
  // The circulating traffic the ego enters in front of merges with the ego's entry connector.
  const AoiLane* ring = aoi.find(rb::kOuterRing[6]);
  ASSERT_NE(ring, nullptr);
  EXPECT_EQ(ring->type, InteractionType::Merging);
  EXPECT_EQ(ring->leads_into, 0);
  EXPECT_EQ(ring->interacts_with, std::vector<LaneId>{rb::kEntryConnector[3]});
  // The inner ring beside the path: lane changing (dashed).
  ASSERT_NE(aoi.find(rb::kInnerRing[0]), nullptr);
  EXPECT_EQ(aoi.find(rb::kInnerRing[0])->type, InteractionType::Changing);
  // Exit connectors diverge: not interactions (the one on the path is kept).
  EXPECT_EQ(aoi.find(rb::kExitConnector[0]), nullptr);
  EXPECT_EQ(aoi.find(rb::kExitConnector[1])->type, InteractionType::Keeping);
}

// ------------------------------------------------------------------------------------------------ real maps

std::string sharedDataDir() {
#ifdef ILG_SHARED_DATA_DIR
  return ILG_SHARED_DATA_DIR;
#else
  return "/work/shared/data";
#endif
}

TEST(AoiRealMaps, InvariantsOnManyRoutes) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(sharedDataDir()) / "maps";
  if (!fs::is_directory(dir)) GTEST_SKIP() << "shared map folder " << dir << " not found";
  std::vector<fs::path> maps;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().extension() == ".osm") maps.push_back(e.path());
  }
  std::sort(maps.begin(), maps.end());
  if (maps.empty()) GTEST_SKIP() << "no .osm map in " << dir;
  std::size_t checked = 0;
  for (const fs::path& path : maps) {
    SCOPED_TRACE(path.filename().string());
    const core::LaneMap map = core::loadLaneMap(path.string());
    std::vector<LaneId> ids;
    for (const core::Lane& l : map.lanes()) {
      if (l.vehicle && l.length() > 1.0) ids.push_back(l.id);
    }
    ASSERT_FALSE(ids.empty());
    std::mt19937 rng(42);
    std::uniform_int_distribution<std::size_t> pick(0, ids.size() - 1);
    std::size_t routes = 0;
    for (int attempt = 0; attempt < 3000 && routes < 40; ++attempt) {
      const LaneId a = ids[pick(rng)], b = ids[pick(rng)];
      const auto route = core::planRoute(map, a, b);
      if (!route) continue;
      ++routes;
      // The ego at the route start, half-way and on the last lane.
      for (std::size_t step : {std::size_t{0}, route->steps.size() / 2, route->steps.size() - 1}) {
        const core::Lane& l = map.lane(route->steps[step].lane);
        const double s = std::min(5.0, 0.5 * l.length());
        const Point2 xy = l.centerline.pointAt(s);
        const AreaOfInterest aoi = core::computeAreaOfInterest(map, *route, xy, l.centerline.headingAt(s), 10.0, {});
        const std::string ctx = std::to_string(a) + "->" + std::to_string(b) + " step " + std::to_string(step);
        EXPECT_TRUE(aoi.ego_route_step.has_value()) << ctx << ": " << aoi.message;
        EXPECT_TRUE(aoi.status == AoiStatus::Ok || aoi.status == AoiStatus::RouteShorterThanHorizon)
            << ctx << ": " << aoi.message;
        checkInvariants(map, aoi, ctx);
        ++checked;
        if (::testing::Test::HasFailure()) return;  // one broken route is enough to read
      }
    }
    EXPECT_GT(routes, 0u);
    RecordProperty("routes_" + path.stem().string(), static_cast<int>(routes));
  }
  EXPECT_GT(checked, 40u);
}

// ------------------------------------------------------------------------------------------------ bad input

TEST(AoiBadInput, EgoOffTheMap) {
  const core::LaneMap map = threeLaneRoad();
  AreaOfInterest aoi;
  EXPECT_NO_THROW(aoi = core::computeAreaOfInterest(map, routeOf({201, 202}), {40.0, 50.0}, 0.0, 10.0, {}));
  EXPECT_EQ(aoi.status, AoiStatus::EgoOffMap);
  EXPECT_FALSE(aoi.message.empty());
  EXPECT_TRUE(aoi.lanes.empty());
  EXPECT_NO_THROW(aoi = core::computeAreaOfInterest(map, routeOf({201}), {NAN, 0.0}, 0.0, 10.0, {}));
  EXPECT_EQ(aoi.status, AoiStatus::EgoOffMap);
  // Driving the wrong way is not being on the lane.
  EXPECT_NO_THROW(aoi = core::computeAreaOfInterest(map, routeOf({201}), {40.0, 0.0}, M_PI, 10.0, {}));
  EXPECT_EQ(aoi.status, AoiStatus::EgoOffMap);
}

// ------------------------------------------------------------------------------------------------ oncoming lane

/// A two-lane two-way road in three 100 m segments k = 1..3 (x 100(k-1)..100k): eastbound lanes 10+k at y in
/// [-3.5, 0], westbound lanes 20+k at y in [0, 3.5], 3.5 m wide. Each segment's centre line is one way (2000+k)
/// of the given subtype: the eastbound lane's left bound, the westbound lane's left bound inverted.
core::LaneMap twoWayRoad(const std::string& centre = "dashed") {
  std::vector<core::Lane> lanes;
  for (int k = 1; k <= 3; ++k) {
    const double x0 = 100.0 * (k - 1), x1 = 100.0 * k;
    const int64_t c = 2000 + k;
    lanes.push_back(core::makeLane(10 + k, bound(line({x0, 0}, {x1, 0}), c, "line_thin", centre),
                                   bound(line({x0, -3.5}, {x1, -3.5}), 2100 + k, "curbstone", "high")));
    core::LaneBound left = bound(line({x1, 0}, {x0, 0}), c, "line_thin", centre);
    left.inverted = true;
    lanes.push_back(core::makeLane(20 + k, left, bound(line({x1, 3.5}, {x0, 3.5}), 2200 + k, "curbstone", "high")));
  }
  return core::LaneMap(std::move(lanes), {});
}

/// Overtaking: from 11 into the oncoming lane 21 (against traffic), along 22, back into 12, on to 13.
core::Route overtakingRoute(const core::LaneMap& map) {
  core::RouteFailure why;
  auto r = core::routeFromLanes(map, {11, 21, 22, 12, 13}, {}, 0.0, &why);
  if (!r) throw std::runtime_error("test route: " + why.reason);
  return *r;
}

TEST(AoiOncomingLane, OvertakingPutsTheOncomingLaneInTheAoiAsALaneChangeAgainstTraffic) {
  const core::LaneMap map = twoWayRoad();
  ASSERT_TRUE(map.relations(11).oncoming_left.has_value());
  ASSERT_EQ(map.relations(11).oncoming_left->id, 21);
  const core::Route route = overtakingRoute(map);
  ASSERT_EQ(route.steps[1].via, core::Transition::ChangeOncoming);
  const AreaOfInterest aoi = computeAreaOfInterest(map, route, {30.0, -1.75}, 0.0, 10.0);
  checkInvariants(map, aoi, "overtaking");
  EXPECT_EQ(aoi.status, AoiStatus::Ok) << aoi.message;
  EXPECT_EQ(aoi.ego_lane, 11);
  // The path stays in the driving direction: the own lanes beside the oncoming stretch.
  ASSERT_EQ(aoi.path.size(), 2u) << describe(aoi);
  EXPECT_EQ(aoi.path[0].lane, 11);
  EXPECT_EQ(aoi.path[1].lane, 12);
  EXPECT_NEAR(aoi.path[1].s_end, 30.0, 1e-6);
  const AoiLane* o = aoi.find(21);
  ASSERT_NE(o, nullptr) << describe(aoi);
  EXPECT_EQ(o->type, InteractionType::ChangingOncoming);
  EXPECT_EQ(o->order, 1);
  EXPECT_EQ(o->interacts_with, std::vector<LaneId>{11});
  EXPECT_EQ(o->leads_into, 0);
  EXPECT_EQ(o->priority, core::ConflictPriority::OtherLane) << "oncoming traffic has the right of way";
  EXPECT_NEAR(o->interaction.s, 70.0, 1e-3) << "beside the ego";
  EXPECT_NEAR(o->interaction.other_s, 30.0, 1e-3);
  EXPECT_NEAR(o->interaction.distance, 0.0, 1e-3);
  EXPECT_EQ(o->distance_slope, -1) << "head-on: distance grows upstream";
  EXPECT_NEAR(o->s_begin, 0.0, 1e-6);
  EXPECT_NEAR(o->s_end, 70.0, 1e-3) << "traffic that has passed the ego does not matter";
  ASSERT_FALSE(o->cells.empty());
  EXPECT_NEAR(o->cells.front().distance, 0.5, 1e-3);
  EXPECT_GT(o->cells.front().s_begin, o->cells.back().s_begin) << "walked upstream, towards the oncoming traffic";
  // The next oncoming lane (beside 12) too, up to the horizon.
  const AoiLane* o2 = aoi.find(22);
  ASSERT_NE(o2, nullptr) << describe(aoi);
  EXPECT_EQ(o2->type, InteractionType::ChangingOncoming);
  EXPECT_NEAR(o2->interaction.distance, 70.0, 1e-3);
  EXPECT_NEAR(o2->s_end, 100.0, 1e-6);
  EXPECT_NEAR(o2->distanceAt(0.0), 170.0, 1e-3);
  EXPECT_EQ(aoi.find(23), nullptr) << "beyond the horizon";
  EXPECT_STREQ(core::toString(InteractionType::ChangingOncoming), "changing_oncoming");
  EXPECT_LT(core::importanceRank(InteractionType::ChangingOncoming), core::importanceRank(InteractionType::Merging));

  // Without the overtaking, the oncoming lanes are not in the AOI.
  const AreaOfInterest plain = computeAreaOfInterest(map, routeOf({11, 12, 13}), {30.0, -1.75}, 0.0, 10.0);
  checkInvariants(map, plain, "plain");
  EXPECT_EQ(plain.find(21), nullptr) << describe(plain);
  EXPECT_EQ(plain.find(22), nullptr) << describe(plain);
}

TEST(AoiOncomingLane, EgoOnTheOncomingLaneIsOnTheRoute) {
  const core::LaneMap map = twoWayRoad();
  const core::Route route = overtakingRoute(map);
  // Heading east on the westbound lane 21, at x = 50.
  const AreaOfInterest aoi = computeAreaOfInterest(map, route, {50.0, 1.75}, 0.0, 10.0);
  checkInvariants(map, aoi, "on the oncoming lane");
  EXPECT_EQ(aoi.status, AoiStatus::Ok) << aoi.message;
  EXPECT_EQ(aoi.ego_lane, 21);
  EXPECT_NEAR(aoi.ego_s, 50.0, 1e-3);
  ASSERT_EQ(aoi.ego_route_step, std::optional<std::size_t>(1));
  ASSERT_FALSE(aoi.path.empty());
  EXPECT_EQ(aoi.path.front().lane, 11);
  EXPECT_NEAR(aoi.path.front().s_begin, 30.0, 1e-3) << "20 m behind the point beside the ego";
  EXPECT_EQ(aoi.find(11)->type, InteractionType::Keeping);
  const AoiLane* o = aoi.find(21);
  ASSERT_NE(o, nullptr) << describe(aoi);
  EXPECT_EQ(o->type, InteractionType::ChangingOncoming);
  EXPECT_NEAR(o->interaction.s, 50.0, 1e-3);
  EXPECT_NEAR(o->s_end, 50.0, 1e-3);
  // Heading west there (with traffic) is not this route: best effort from the matched lane, no oncoming lane.
  const AreaOfInterest wrong = computeAreaOfInterest(map, route, {50.0, 1.75}, M_PI, 10.0);
  EXPECT_EQ(wrong.status, AoiStatus::EgoOffRoute) << wrong.message;
}

// A route driven against traffic on a lane without an own-direction lane beside it: used up to that lane.
TEST(AoiOncomingLane, OncomingStepWithoutAnOwnLaneBesideItEndsThePath) {
  const core::LaneMap map = twoWayRoad();
  core::Route odd;
  odd.steps = {{11, core::Transition::Start}, {21, core::Transition::ChangeOncoming}};
  // The same two lanes restored without relations (as from a message that lost them): 21 has no lane beside it.
  std::vector<core::Lane> lanes{map.lane(11), map.lane(21)};
  std::vector<core::LaneRelations> rel(2);
  const core::LaneMap bare(lanes, rel, {});
  const AreaOfInterest aoi = computeAreaOfInterest(bare, odd, {30.0, -1.75}, 0.0, 0.0);
  EXPECT_EQ(aoi.status, AoiStatus::RouteInvalid) << aoi.message;
  EXPECT_NE(aoi.message.find("21"), std::string::npos) << aoi.message;
  EXPECT_EQ(aoi.find(21), nullptr);
  ASSERT_NE(aoi.find(11), nullptr);
}

TEST(AoiBadInput, RouteEndingBeforeTheHorizon) {
  const core::LaneMap map = threeLaneRoad();
  const AreaOfInterest aoi = core::computeAreaOfInterest(map, routeOf({201}), {150.0, 0.0}, 0.0, 10.0, {});
  EXPECT_EQ(aoi.status, AoiStatus::RouteShorterThanHorizon);
  EXPECT_NEAR(aoi.path_length_ahead, 50.0, 1e-6);
  ASSERT_NE(aoi.find(201), nullptr);
  EXPECT_EQ(aoi.find(202), nullptr);
  checkInvariants(map, aoi, "short route");
}

TEST(AoiBadInput, GoalBehindTheEgoIsOffRouteWithABestEffortPath) {
  const core::LaneMap map = threeLaneRoad();
  // The route ends on lane 200 but the ego already drives on 201.
  const AreaOfInterest aoi = core::computeAreaOfInterest(map, routeOf({200}), {40.0, 0.0}, 0.0, 10.0, {});
  EXPECT_EQ(aoi.status, AoiStatus::EgoOffRoute) << aoi.message;
  EXPECT_EQ(aoi.ego_lane, 201);
  EXPECT_FALSE(aoi.ego_route_step.has_value());
  EXPECT_NEAR(aoi.path_length_ahead, 100.0, 1e-6);  // straight on along the successors
  checkInvariants(map, aoi, "off route");
  // Beside the route: rejoin it by a lane change.
  const AreaOfInterest beside = core::computeAreaOfInterest(map, routeOf({101, 102}), {40.0, 0.0}, 0.0, 10.0, {});
  EXPECT_EQ(beside.status, AoiStatus::EgoOffRoute);
  ASSERT_GE(beside.path.size(), 2u);
  EXPECT_EQ(beside.path.back().lane, 101);
  EXPECT_EQ(beside.path.back().via, core::Transition::ChangeRight);
  checkInvariants(map, beside, "beside route");
}

TEST(AoiBadInput, EmptyAndInvalidRoutes) {
  const core::LaneMap map = threeLaneRoad();
  AreaOfInterest aoi;
  EXPECT_NO_THROW(aoi = core::computeAreaOfInterest(map, core::Route{}, {40.0, 0.0}, 0.0, 10.0, {}));
  EXPECT_EQ(aoi.status, AoiStatus::NoRoute);
  checkInvariants(map, aoi, "no route");
  EXPECT_NO_THROW(aoi = core::computeAreaOfInterest(map, routeOf({201, 999}), {40.0, 0.0}, 0.0, 10.0, {}));
  EXPECT_EQ(aoi.status, AoiStatus::RouteInvalid);
  EXPECT_NE(aoi.message.find("999"), std::string::npos);
  ASSERT_NE(aoi.find(201), nullptr);
}

TEST(AoiBadInput, ZeroLengthLaneOnThePath) {
  std::vector<core::Lane> lanes;
  const double h = 1.75, e = 0.005;  // a 5 mm lane between two real ones
  lanes.push_back(core::makeLane(1, bound({{0.0, h}, {50.0, h}}, 1), bound({{0.0, -h}, {50.0, -h}}, 2)));
  lanes.push_back(core::makeLane(2, bound({{50.0, h}, {50.0 + e, h}}, 3), bound({{50.0, -h}, {50.0 + e, -h}}, 4)));
  lanes.push_back(core::makeLane(3, bound({{50.0 + e, h}, {200.0, h}}, 5), bound({{50.0 + e, -h}, {200.0, -h}}, 6)));
  const core::LaneMap map(std::move(lanes), {});
  AreaOfInterest aoi;
  EXPECT_NO_THROW(aoi = core::computeAreaOfInterest(map, routeOf({1, 2, 3}), {30.0, 0.0}, 0.0, 10.0, {}));
  EXPECT_EQ(aoi.status, AoiStatus::DegenerateLane) << aoi.message;
  EXPECT_NEAR(aoi.path_length_ahead, 100.0, 1e-6);
  ASSERT_NE(aoi.find(3), nullptr);
  checkInvariants(map, aoi, "zero-length lane");
}

TEST(AoiParamsTest, InvalidParametersThrowNamingTheField) {
  const core::LaneMap map = threeLaneRoad();
  auto expectThrowNaming = [&](AoiParams p, const std::string& field) {
    try {
      core::computeAreaOfInterest(map, routeOf({201}), {40.0, 0.0}, 0.0, 10.0, p);
      ADD_FAILURE() << field << ": no exception";
    } catch (const core::InvalidArgument& ex) {
      EXPECT_NE(std::string(ex.what()).find(field), std::string::npos) << ex.what();
    }
  };
  AoiParams p;
  p.horizon = -1.0;
  expectThrowNaming(p, "horizon");
  p = {};
  p.behind = -0.1;
  expectThrowNaming(p, "behind");
  p = {};
  p.lane_change_rear = NAN;
  expectThrowNaming(p, "lane_change_rear");
  p = {};
  p.interaction_upstream = -5.0;
  expectThrowNaming(p, "interaction_upstream");
  p = {};
  p.secondary_upstream = -5.0;
  expectThrowNaming(p, "secondary_upstream");
  p = {};
  p.horizon_time = -1.0;
  expectThrowNaming(p, "horizon_time");
  p = {};
  p.cell_length = 0.0;
  expectThrowNaming(p, "cell_length");
  p = {};
  p.cell_growth = -1.0;
  expectThrowNaming(p, "cell_growth");
  p = {};
  p.max_heading_error = 0.0;
  expectThrowNaming(p, "max_heading_error");
  EXPECT_NO_THROW(AoiParams{}.validate());
}

}  // namespace

// ------------------------------------------------------------------------------------------------ orders (issue 16)

TEST(AoiOrders, NeighboursAreSecondaryUnlessThePathChangesIntoThem) {
  // The paper (III-A): "the changing lanes belong to the secondary order, as they are the primary order lanes of the
  // lane changing interaction type". Ego on the middle lane, both lines dashed.
  const core::LaneMap map = threeLaneRoad("dashed", "dashed");
  const AreaOfInterest keep = core::computeAreaOfInterest(map, routeOf({201, 202}), {40.0, 0.0}, 0.0, 10.0, {});
  ASSERT_EQ(keep.status, AoiStatus::Ok) << keep.message;
  checkInvariants(map, keep, "keeping, paper orders");
  EXPECT_EQ(laneSet(keep, 1), (std::set<LaneId>{201})) << describe(keep);
  EXPECT_EQ(laneSet(keep, 2), (std::set<LaneId>{101, 100, 301, 300})) << describe(keep);
  for (LaneId id : {101, 301}) {
    EXPECT_EQ(keep.find(id)->type, InteractionType::Changing) << id;
    EXPECT_EQ(keep.find(id)->interacts_with, std::vector<LaneId>{201}) << id;
    EXPECT_NEAR(keep.find(id)->s_end, 140.0, 1e-3) << "alongside the path, as before";
  }
  // The path changes right: the lane it changes into is a path lane (AOI(1)) and its rear span AOI(1) too; the
  // other neighbour stays AOI(2).
  core::Route change;
  change.steps = {
      {201, core::Transition::Start}, {101, core::Transition::ChangeRight}, {102, core::Transition::Follow}};
  const AreaOfInterest ch = core::computeAreaOfInterest(map, change, {40.0, 0.0}, 0.0, 10.0, {});
  ASSERT_EQ(ch.status, AoiStatus::Ok) << ch.message;
  checkInvariants(map, ch, "changing, paper orders");
  EXPECT_EQ(ch.find(101)->order, 1);
  EXPECT_EQ(ch.find(101)->type, InteractionType::Keeping);
  ASSERT_NE(ch.find(100), nullptr);
  EXPECT_EQ(ch.find(100)->order, 1);
  EXPECT_EQ(ch.find(100)->type, InteractionType::Changing);
  EXPECT_EQ(ch.find(301)->order, 2);
  // Today's choice before issue 16, as a parameter: every permitted change is an AOI(1) changing lane.
  AoiParams p;
  p.lane_change_neighbours_primary = true;
  const AreaOfInterest old = core::computeAreaOfInterest(map, routeOf({201, 202}), {40.0, 0.0}, 0.0, 10.0, p);
  EXPECT_EQ(laneSet(old, 1), (std::set<LaneId>{201, 101, 100, 301, 300})) << describe(old);
}

// ------------------------------------------------------------------------------------------------ VRU lanes (issue 17)

namespace {

namespace uc = core::case_study::urban_crossing;

struct UrbanScene {
  core::LaneMap map;
  core::Route route;
  core::CaseStudyDemo demo;
};

const UrbanScene& urbanScene() {
  static const UrbanScene s = [] {
    UrbanScene u{core::loadLaneMapFromString(core::caseStudyMapXml(core::CaseStudy::UrbanCrossing)),
                 {},
                 core::caseStudyDemo(core::CaseStudy::UrbanCrossing)};
    u.route = plan(u.map, u.demo.start_lanelet_id, u.demo.goal_lanelet_id);
    return u;
  }();
  return s;
}

/// Length covered upstream of a VRU lane's interaction point: its own range below the point plus the upstream
/// continuations that lead into it (transitively) [m].
double coveredUpstream(const AreaOfInterest& aoi, const AoiLane& root) {
  double covered = root.interaction.s - root.s_begin;
  std::set<LaneId> into{root.lane};
  bool grew = true;
  std::set<LaneId> counted;
  while (grew) {
    grew = false;
    for (const AoiLane& l : aoi.lanes) {
      if (l.leads_into != 0 && into.count(l.leads_into) && !counted.count(l.lane)) {
        counted.insert(l.lane);
        into.insert(l.lane);
        covered += l.s_end - l.s_begin;
        grew = true;
      }
    }
  }
  return covered;
}

}  // namespace

TEST(AoiVru, UrbanCrossingCrosswalkBothWaysAndTheRightHook) {
  const UrbanScene& u = urbanScene();
  const double speed = 10.0;
  const AreaOfInterest aoi = core::computeAreaOfInterest(u.map, u.route, {u.demo.x, u.demo.y}, u.demo.yaw, speed);
  ASSERT_TRUE(aoi.ok()) << describe(aoi);
  checkInvariants(u.map, aoi, "urban crossing");
  const AoiParams p;
  for (LaneId id : {uc::kCrosswalk, -uc::kCrosswalk}) {
    const AoiLane* x = aoi.find(id);
    ASSERT_NE(x, nullptr) << id << " " << describe(aoi);
    EXPECT_EQ(x->order, 1);
    EXPECT_EQ(x->type, InteractionType::Crossing);
    EXPECT_EQ(x->participants, core::kParticipantPedestrian);
    EXPECT_EQ(x->interacts_with, std::vector<LaneId>{uc::kEastboundWest});
    // The ego is 60 m before the crosswalk's west edge (x = 0), the eastbound lane is 3.5 m wide.
    EXPECT_NEAR(x->interaction.distance, 60.0, 1e-6);
    // The crosswalk's range covers the shared space (the path lane's width) too.
    const core::Conflict* c = nullptr;
    for (const core::Conflict& k : u.map.relations(id).conflicts) {
      if (k.other == uc::kEastboundWest) c = &k;
    }
    ASSERT_NE(c, nullptr);
    EXPECT_NEAR(x->s_end, c->s_end, 1e-9);
    EXPECT_NEAR(x->interaction.s, c->s_begin, 1e-9);
    // Its own horizon: a jogger over the ego's time to the conflict (60 m at 10 m/s: 6 s, 18 m), through the
    // walkway ramp upstream where the crosswalk is shorter than that.
    const double expected = std::max(p.pedestrian_speed_mps, p.jogger_speed_mps) * x->interaction.distance / speed;
    const double available = x->interaction.s + 4.0;  // the crosswalk up to the conflict, then the 4 m ramp
    EXPECT_NEAR(coveredUpstream(aoi, *x), std::min(expected, available), 1e-6) << id;
    // 1 m cells along the crosswalk, each across its whole width (4 m).
    ASSERT_FALSE(x->cells.empty());
    for (const core::AoiCell& cell : x->cells) {
      EXPECT_LE(cell.s_end - cell.s_begin, 1.5 * p.vru_cell_length_m + 1e-9);
      EXPECT_NEAR(std::abs(core::signedArea(cell.polygon)), 4.0 * (cell.s_end - cell.s_begin), 1e-6);
    }
  }
  // The walkway ramps lead into the crosswalk from either end.
  ASSERT_NE(aoi.find(uc::kWalkwaySouth), nullptr);
  EXPECT_EQ(aoi.find(uc::kWalkwaySouth)->leads_into, uc::kCrosswalk);
  ASSERT_NE(aoi.find(-uc::kWalkwayNorth), nullptr);
  EXPECT_EQ(aoi.find(-uc::kWalkwayNorth)->leads_into, -uc::kCrosswalk);
  // The right hook: the cycle lane across the side street's mouth crosses the ego's right turn; cyclists come from
  // behind along the cycle lane, a cyclist's 7 m/s over the ego's time to the conflict upstream.
  const AoiLane* hook = aoi.find(uc::kCycleJunction);
  ASSERT_NE(hook, nullptr) << describe(aoi);
  EXPECT_EQ(hook->order, 1);
  EXPECT_EQ(hook->type, InteractionType::Crossing);
  EXPECT_EQ(hook->participants, core::kParticipantBicycle);
  EXPECT_EQ(hook->interacts_with, std::vector<LaneId>{uc::kRightTurn});
  const double hook_span =
      std::min(aoi.horizon, p.cyclist_speed_mps * std::min(p.vru_max_time_s, hook->interaction.distance / speed));
  EXPECT_NEAR(coveredUpstream(aoi, *hook), hook_span, 1e-6);
  ASSERT_NE(aoi.find(uc::kCycleBeforeJunction), nullptr);
  EXPECT_EQ(aoi.find(uc::kCycleBeforeJunction)->leads_into, uc::kCycleJunction);
  // No vehicle lane is secondary through a VRU lane: the westbound lanes are in the AOI only through their own
  // relations with the path (none here: they are neither merging nor crossing it).
  EXPECT_EQ(aoi.find(uc::kWestboundWest), nullptr) << describe(aoi);
}

TEST(AoiVru, SlowerEgoLongerVruHorizonCappedInTime) {
  const UrbanScene& u = urbanScene();
  AoiParams p;
  p.jogger_speed_mps = 0.0;  // walkers only: 1.4 m/s
  const AreaOfInterest fast = core::computeAreaOfInterest(u.map, u.route, {u.demo.x, u.demo.y}, u.demo.yaw, 20.0, p);
  const AreaOfInterest stopped = core::computeAreaOfInterest(u.map, u.route, {u.demo.x, u.demo.y}, u.demo.yaw, 0.0, p);
  const AoiLane* xf = fast.find(uc::kCrosswalk);
  const AoiLane* xs = stopped.find(uc::kCrosswalk);
  ASSERT_NE(xf, nullptr);
  ASSERT_NE(xs, nullptr);
  // 60 m at 20 m/s: 3 s, 4.2 m; stopped: the floor speed 1 m/s gives 60 s, capped at 10 s: 14 m (crosswalk and
  // ramp upstream of the conflict are shorter: all of them).
  EXPECT_NEAR(coveredUpstream(fast, *xf), 1.4 * 3.0, 1e-6);
  EXPECT_NEAR(coveredUpstream(stopped, *xs), std::min(1.4 * p.vru_max_time_s, xs->interaction.s + 4.0), 1e-6);
  // A conflict right in front of the ego still keeps the minimum span.
  p.vru_min_upstream_m = 5.0;
  const AreaOfInterest near = core::computeAreaOfInterest(u.map, u.route, {-1.0, u.demo.y}, 0.0, 15.0, p);
  const AoiLane* xn = near.find(uc::kCrosswalk);
  ASSERT_NE(xn, nullptr) << describe(near);
  EXPECT_NEAR(coveredUpstream(near, *xn), std::min(5.0, xn->interaction.s + 4.0), 1e-6);
}

TEST(AoiVru, OffLeavesTheVehicleAoiAsItWas) {
  const UrbanScene& u = urbanScene();
  AoiParams off;
  off.vru = false;
  const AreaOfInterest with = core::computeAreaOfInterest(u.map, u.route, {u.demo.x, u.demo.y}, u.demo.yaw, 10.0);
  const AreaOfInterest without =
      core::computeAreaOfInterest(u.map, u.route, {u.demo.x, u.demo.y}, u.demo.yaw, 10.0, off);
  std::vector<const AoiLane*> vehicle;
  for (const AoiLane& l : with.lanes) {
    if (l.participants == core::kParticipantVehicle) vehicle.push_back(&l);
  }
  for (const AoiLane& l : without.lanes) EXPECT_EQ(l.participants, core::kParticipantVehicle) << l.lane;
  ASSERT_EQ(vehicle.size(), without.lanes.size());
  EXPECT_GT(with.lanes.size(), without.lanes.size());
  for (std::size_t i = 0; i < vehicle.size(); ++i) {
    EXPECT_EQ(vehicle[i]->lane, without.lanes[i].lane);
    EXPECT_EQ(vehicle[i]->type, without.lanes[i].type);
    EXPECT_EQ(vehicle[i]->order, without.lanes[i].order);
    EXPECT_DOUBLE_EQ(vehicle[i]->s_begin, without.lanes[i].s_begin);
    EXPECT_DOUBLE_EQ(vehicle[i]->s_end, without.lanes[i].s_end);
    EXPECT_EQ(vehicle[i]->cells.size(), without.lanes[i].cells.size());
  }
}

TEST(AoiVru, InvalidVruParametersThrowNamingTheField) {
  const UrbanScene& u = urbanScene();
  auto expectThrowNaming = [&](AoiParams p, const std::string& field) {
    EXPECT_THROW(core::computeAreaOfInterest(u.map, u.route, {u.demo.x, u.demo.y}, 0.0, 10.0, p), core::InvalidArgument)
        << field;
    try {
      p.validate();
    } catch (const core::InvalidArgument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  AoiParams p;
  p.pedestrian_speed_mps = -1.0;
  expectThrowNaming(p, "pedestrian_speed_mps");
  p = {};
  p.jogger_speed_mps = NAN;
  expectThrowNaming(p, "jogger_speed_mps");
  p = {};
  p.cyclist_speed_mps = INFINITY;
  expectThrowNaming(p, "cyclist_speed_mps");
  p = {};
  p.vru_min_ego_speed_mps = 0.0;
  expectThrowNaming(p, "vru_min_ego_speed_mps");
  p = {};
  p.vru_max_time_s = -2.0;
  expectThrowNaming(p, "vru_max_time_s");
  p = {};
  p.vru_min_upstream_m = NAN;
  expectThrowNaming(p, "vru_min_upstream_m");
  p = {};
  p.vru_cell_length_m = 0.0;
  expectThrowNaming(p, "vru_cell_length_m");
}

namespace {

// Proper crossing of segments ab and cd (written here, apart from the core's geometry): the parameter along ab.
std::optional<double> crossAt(const Point2& a, const Point2& b, const Point2& c, const Point2& d) {
  const Point2 r = b - a, s = d - c;
  const double den = r.x() * s.y() - r.y() * s.x();
  if (std::abs(den) < 1e-12) return std::nullopt;
  const Point2 q = c - a;
  const double t = (q.x() * s.y() - q.y() * s.x()) / den, u = (q.x() * r.y() - q.y() * r.x()) / den;
  if (t < 0.0 || t > 1.0 || u < 0.0 || u > 1.0) return std::nullopt;
  return t;
}

// Station on `path` where the polyline `other` crosses it, from their vertices alone; nullopt if they do not cross.
std::optional<double> crossingStation(const core::Polyline& path, const core::Polyline& other) {
  const auto& p = path.points();
  const auto& o = other.points();
  double run = 0.0;
  for (std::size_t i = 0; i + 1 < p.size(); ++i) {
    for (std::size_t j = 0; j + 1 < o.size(); ++j) {
      if (auto t = crossAt(p[i], p[i + 1], o[j], o[j + 1])) return run + *t * (p[i + 1] - p[i]).norm();
    }
    run += (p[i + 1] - p[i]).norm();
  }
  return std::nullopt;
}

}  // namespace

// The crosswalks the ego's path crosses (their centerline crosses a path lane's, found here from the vertices) are
// in the AOI, both directions, as AOI(1) CROSSING lanes for pedestrians: on the shared maps with crosswalks.
TEST(AoiVru, SharedMapsCrosswalksOnThePathAreCrossingLanes) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(sharedDataDir()) / "maps";
  const std::vector<std::string> files{"kashiwanoha_lanelet2_map.osm",
                                       "autoware_core_vm03_right_hand_intersection.osm"};
  std::size_t checked_total = 0;
  for (const std::string& file : files) {
    const fs::path path = dir / file;
    if (!fs::exists(path)) GTEST_SKIP() << "shared map " << path << " not found";
    SCOPED_TRACE(file);
    const core::LaneMap map = core::loadLaneMap(path.string());
    std::size_t crosswalks = 0, checked = 0;
    std::set<LaneId> exercised;
    for (const core::Lane& xw : map.lanes()) {
      if (xw.subtype != core::LaneSubtype::Crosswalk || xw.reversed) continue;
      ++crosswalks;
      for (const core::Lane& road : map.lanes()) {
        if (!road.vehicle || !road.bbox.intersects(xw.bbox)) continue;
        const auto sx = crossingStation(road.centerline, xw.centerline);
        if (!sx || *sx > 80.0) continue;  // within the 100 m horizon from 5 m before the lane
        // The ego on a predecessor 5 m before the lane, or 0.5 m into the lane when it has none.
        const auto& preds = map.relations(road.id).predecessors;
        std::vector<LaneId> lanes;
        Point2 ego;
        double yaw = 0.0;
        if (!preds.empty()) {
          const core::Lane& pl = map.lane(preds.front());
          const double s = std::max(0.0, pl.length() - 5.0);
          ego = pl.centerline.pointAt(s);
          yaw = pl.centerline.headingAt(s);
          lanes = {pl.id, road.id};
        } else {
          // The piece starts at the lane's start (20 m behind the ego are kept): any overlap start is on it.
          ego = road.centerline.pointAt(0.5);
          yaw = road.centerline.headingAt(0.5);
          lanes = {road.id};
        }
        const AreaOfInterest aoi = core::computeAreaOfInterest(map, routeOf(lanes), ego, yaw, 8.0);
        const std::string ctx = "crosswalk " + std::to_string(xw.id) + " over lane " + std::to_string(road.id);
        checkInvariants(map, aoi, ctx);
        for (LaneId id : {xw.id, -xw.id}) {
          const AoiLane* a = aoi.find(id);
          ASSERT_NE(a, nullptr) << ctx << " direction " << id << ": " << describe(aoi);
          EXPECT_EQ(a->type, InteractionType::Crossing) << ctx;
          EXPECT_EQ(a->order, 1) << ctx;
          EXPECT_EQ(a->participants, core::kParticipantPedestrian) << ctx;
          EXPECT_FALSE(a->cells.empty()) << ctx;
        }
        ++checked;
        exercised.insert(xw.id);
      }
    }
    std::printf("[ info ] %s: %zu crosswalks, %zu crosswalk x path-lane crossings checked\n", file.c_str(), crosswalks,
                checked);
    EXPECT_GT(crosswalks, 0u);
    EXPECT_EQ(exercised.size(), crosswalks) << "every crosswalk is crossed by some road lane's centerline";
    checked_total += checked;
  }
  EXPECT_GT(checked_total, 0u);
}
