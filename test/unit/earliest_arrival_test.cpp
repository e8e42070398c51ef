// Earliest arrival of tracked road users (core/grid/earliest_arrival.hpp): hand-computed times and distances on a
// straight lane, a merge, a branch, two lanes side by side and a crossing; a stopped car starting at the acceleration
// bound; the minimum with the hidden space's arrival; the ego's time to clear and go / no-go; bad input.

#include <cmath>
#include <limits>
#include <unordered_set>
#include <vector>

#include <gtest/gtest.h>

#include "interaction_lane_grid/core/common/errors.hpp"
#include "interaction_lane_grid/core/grid/earliest_arrival.hpp"
#include "interaction_lane_grid/core/grid/hidden_space.hpp"
#include "interaction_lane_grid/core/grid/lane_grid.hpp"
#include "interaction_lane_grid/core/map/lane_map.hpp"
#include "interaction_lane_grid/core/perception/objects.hpp"
#include "support/lane_fixtures.hpp"

namespace core = interaction_lane_grid::core;
using core::LaneId;
using core::Point2;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

using interaction_lane_grid::test_support::MapBuilder;
using interaction_lane_grid::test_support::mergeWithBranchMap;
using interaction_lane_grid::test_support::straight;

std::unordered_set<LaneId> all(const MapBuilder& m) {
  std::unordered_set<LaneId> s;
  for (const auto& l : m.lanes) s.insert(l.id);
  return s;
}

TEST(EarliestArrival, TimeToCoverWithTheAccelerationBound) {
  EXPECT_DOUBLE_EQ(core::timeToCover(10.0, 10.0, 3.0, 10.0), 1.0);   // already at the cap
  EXPECT_DOUBLE_EQ(core::timeToCover(6.0, 0.0, 3.0, 16.0), 2.0);     // stopped: sqrt(2 * 6 / 3)
  EXPECT_DOUBLE_EQ(core::timeToCover(12.0, 0.0, 2.0, 4.0), 4.0);     // 2 s ramp to 4 m/s (4 m), 8 m at 4 m/s
  EXPECT_NEAR(core::timeToCover(8.0, 2.0, 2.0, 100.0), 2.0, 1e-12);  // 2 t + t^2 = 8
  EXPECT_DOUBLE_EQ(core::timeToCover(0.0, 0.0, 3.0, 10.0), 0.0);     // there now
  EXPECT_DOUBLE_EQ(core::timeToCover(-3.0, 5.0, 3.0, 10.0), 0.0);
  EXPECT_EQ(core::timeToCover(5.0, 0.0, 3.0, 0.0), kInf);                  // cannot move
  EXPECT_DOUBLE_EQ(core::timeToCover(10.0, 12.0, 3.0, 5.0), 10.0 / 12.0);  // the cap never slows it down
}

TEST(EarliestArrival, StraightLaneFromTheFront) {
  MapBuilder m;
  m.add(straight(1, {0, 0}, {100, 0}));
  const core::LaneMap map = m.build();
  core::LaneReach r;
  r.compute(map, all(m), 1, 20.0, 25.0);
  EXPECT_DOUBLE_EQ(r.distanceTo(1, 50, 51), 25.0);
  EXPECT_DOUBLE_EQ(r.distanceTo(1, 22, 23), 0.0) << "under its box now";
  EXPECT_DOUBLE_EQ(r.distanceTo(1, 24, 30), 0.0) << "overlapping its front";
  EXPECT_EQ(r.distanceTo(1, 10, 15), kInf) << "behind it: it does not reverse";
  EXPECT_EQ(r.distanceTo(2, 0, 1), kInf) << "a lane not in the set";
}

TEST(EarliestArrival, MergeIsReachedFromTheIncomingLaneOnly) {
  MapBuilder m;
  const auto a = m.add(straight(1, {-100, 0}, {0, 0}));
  const auto b = m.add(straight(2, {-50, -20}, {0, 0}));
  const auto c = m.add(straight(3, {0, 0}, {100, 0}));
  m.link(a, c);
  m.link(b, c);
  const core::LaneMap map = m.build();
  core::LaneReach r;
  r.compute(map, all(m), 1, 80.0, 90.0);
  EXPECT_DOUBLE_EQ(r.distanceTo(3, 5, 6), 15.0);  // 10 m to the end of lane 1, 5 m into lane 3
  EXPECT_EQ(r.distanceTo(2, 0, 53.9), kInf) << "the other incoming lane is upstream of the merge";
  r.compute(map, all(m), 2, 40.0, 50.0);  // lane 2 is 53.85 m long
  EXPECT_NEAR(r.distanceTo(3, 5, 6), std::hypot(50.0, 20.0) - 50.0 + 5.0, 1e-9);
}

TEST(EarliestArrival, BranchFeedsEverySuccessor) {
  MapBuilder m;
  const auto a = m.add(straight(1, {0, 0}, {50, 0}));
  const auto b = m.add(straight(2, {50, 0}, {100, 0}));
  const auto c = m.add(straight(3, {50, 0}, {80, 40}));
  m.link(a, b);
  m.link(a, c);
  const core::LaneMap map = m.build();
  core::LaneReach r;
  r.compute(map, all(m), 1, 30.0, 35.0);
  EXPECT_DOUBLE_EQ(r.distanceTo(2, 20, 21), 35.0);  // 15 m + 20 m
  EXPECT_DOUBLE_EQ(r.distanceTo(3, 20, 21), 35.0);
  // Without the straight-on lane in the set, the turn is still reached.
  r.compute(map, {1, 3}, 1, 30.0, 35.0);
  EXPECT_EQ(r.distanceTo(2, 20, 21), kInf);
  EXPECT_DOUBLE_EQ(r.distanceTo(3, 20, 21), 35.0);
}

TEST(EarliestArrival, ALaneChangeIsPossibleAtOnceWhateverThePermission) {
  MapBuilder m;
  const auto a = m.add(straight(1, {0, 0}, {100, 0}));
  const auto b = m.add(straight(2, {0, 3.5}, {100, 3.5}));
  m.rel[a].left = core::Neighbour{2, false};  // the line forbids it: not trusted
  m.rel[b].right = core::Neighbour{1, true};
  const core::LaneMap map = m.build();
  core::LaneReach r;
  r.compute(map, all(m), 1, 20.0, 25.0);
  EXPECT_DOUBLE_EQ(r.distanceTo(2, 30, 31), 6.0);  // from its front projected (25 m), placed 1 m early
  EXPECT_DOUBLE_EQ(r.distanceTo(2, 19.5, 20), 0.0) << "beside its box, 1 m early";
  EXPECT_EQ(r.distanceTo(2, 10, 18), kInf);
}

TEST(EarliestArrival, OnACrossingLaneItIsOnTheOverlapOfBothButDrivesOnAlongItsOwn) {
  MapBuilder m;
  const auto a = m.add(straight(1, {0, 0}, {100, 0}));
  const auto b = m.add(straight(2, {50, -50}, {50, 50}));
  core::Conflict c;
  c.other = 2;
  c.s_begin = 48.25;
  c.s_end = 51.75;
  c.other_s_begin = 48.25;
  c.other_s_end = 51.75;
  m.rel[a].conflicts.push_back(c);
  c.other = 1;
  m.rel[b].conflicts.push_back(c);
  const core::LaneMap map = m.build();
  core::LaneReach r;
  r.compute(map, all(m), 1, 20.0, 25.0);
  EXPECT_DOUBLE_EQ(r.distanceTo(2, 48.25, 49.25), 23.25);  // its front at the overlap's start: 48.25 - 25
  EXPECT_DOUBLE_EQ(r.distanceTo(2, 51.0, 52.0), 23.25) << "the whole overlap stretch at once";
  EXPECT_EQ(r.distanceTo(2, 60.0, 61.0), kInf) << "it crosses: it does not drive on along the crossed lane";
  EXPECT_EQ(r.distanceTo(2, 10, 20), kInf);
  EXPECT_DOUBLE_EQ(r.distanceTo(1, 60.0, 61.0), 35.0) << "it drives on along its own";
  // A merge (or a diverge) is driven on: the two lanes go the same way.
  MapBuilder mm;
  const auto ma = mm.add(straight(1, {0, 0}, {100, 0}));
  const auto mb = mm.add(straight(2, {0, 1}, {100, 1}));
  c.type = core::ConflictType::Merging;
  c.other = 2;
  mm.rel[ma].conflicts.push_back(c);
  c.other = 1;
  mm.rel[mb].conflicts.push_back(c);
  const core::LaneMap merge = mm.build();
  r.compute(merge, all(mm), 1, 20.0, 25.0);
  EXPECT_DOUBLE_EQ(r.distanceTo(2, 51.0, 52.0), 23.25);
  EXPECT_DOUBLE_EQ(r.distanceTo(2, 60.0, 61.0), 23.25 + 60.0 - 51.75) << "and on downstream";
}

TEST(EarliestArrival, ATrackedRoadUserStandsOnAnOverlappingLaneOnlyOverTheSubStretchItsBinsOverlap) {
  // Issue 16: two lanes drawn 1 m apart (2.5 m of shared width), a merge conflict over their stations 30-60. A road
  // user on lane 1 with its front at 25 m. Coupled whole (no tracker), its front 5 m from the stretch puts it on all of
  // lane 2's stretch at once: 5 m to lane 2's [58, 59]. By the sub-stretch (the hidden space's bins, 0.5 m): when its
  // front reaches a bin starting at h (after h - 25 m), it stands on lane 2's [h - 0.1, h + 0.6] and drives on from
  // h + 0.6: 58 - (h + 0.6) more, 58 - 25 - 0.6 = 32.4 m whichever bin it crossed over at.
  MapBuilder m;
  const auto a = m.add(straight(1, {0, 0}, {100, 0}));
  const auto b = m.add(straight(2, {0, 1}, {100, 1}));
  core::Conflict c;
  c.type = core::ConflictType::Merging;
  c.other = 2;
  c.s_begin = c.other_s_begin = 30.0;
  c.s_end = c.other_s_end = 60.0;
  m.rel[a].conflicts.push_back(c);
  c.other = 1;
  m.rel[b].conflicts.push_back(c);
  const core::LaneMap map = m.build();
  core::LaneReach whole, by_bins;
  whole.compute(map, all(m), 1, 20.0, 25.0);
  EXPECT_DOUBLE_EQ(whole.distanceTo(2, 58.0, 59.0), 5.0);
  core::HiddenSpaceTracker h;
  h.update(map, 1, 0, {0, 0}, {{1, {}}, {2, {}}});
  ASSERT_NE(h.overlapSlabs(map, 1, 0), nullptr);
  by_bins.compute(map, all(m), 1, 20.0, 25.0, nullptr, &h);
  EXPECT_NEAR(by_bins.distanceTo(2, 58.0, 59.0), 32.4, 1e-6);
  // The hidden space's bins reach a bin beyond the map's stretch (it is widened by one at both ends: [29.5, 30]),
  // where the slab does overlap lane 2: after 4.5 m there; coupled whole, lane 2 begins at the stretch's 30 m.
  EXPECT_NEAR(by_bins.distanceTo(2, 29.5, 30.0), 4.5, 1e-6);
  EXPECT_EQ(whole.distanceTo(2, 29.5, 30.0), kInf);
  // Along its own lane nothing changes.
  EXPECT_DOUBLE_EQ(by_bins.distanceTo(1, 58.0, 59.0), whole.distanceTo(1, 58.0, 59.0));
  // A tracker of another map, or one that tracks only lane 1: the whole stretch, as without one.
  core::HiddenSpaceTracker one;
  one.update(map, 1, 0, {0, 0}, {{1, {}}});
  EXPECT_EQ(one.overlapSlabs(map, 1, 0), nullptr);
  core::LaneReach with_one;
  with_one.compute(map, all(m), 1, 20.0, 25.0, nullptr, &one);
  EXPECT_DOUBLE_EQ(with_one.distanceTo(2, 58.0, 59.0), 5.0);
}

// A grid of one lane with 1 m cells on [0, 100], arrival from the hidden space +infinity everywhere.
core::LaneGridResult oneLane(LaneId id) {
  core::LaneGridResult out;
  core::GridLane gl;
  gl.lane = id;
  for (int k = 0; k < 100; ++k) {
    core::GridCell c;
    c.index = static_cast<std::size_t>(k);
    c.s_begin = k;
    c.s_end = k + 1;
    c.distance = k;
    c.earliest_arrival = kInf;
    c.decision_arrival = kInf;
    gl.cells.push_back(c);
  }
  out.lanes.push_back(gl);
  return out;
}

core::TrackedObject car(int32_t id, double vx) {
  core::TrackedObject o;
  o.id = id;
  o.box.length = 4.0;
  o.box.width = 2.0;
  o.velocity = {vx, 0.0};
  o.moving = vx != 0.0;
  return o;
}

TEST(EarliestArrival, AStoppedCarMayStartAtTheAccelerationBound) {
  MapBuilder m;
  m.add(straight(1, {0, 0}, {100, 0}));
  const core::LaneMap map = m.build();
  core::LaneGridResult out = oneLane(1);
  out.lanes[0].cells[60].earliest_arrival = 1.0;  // the hidden space says 1 s
  out.lanes[0].cells[70].earliest_arrival = 0.0;  // unseen: may be there now
  core::ObjectUse use;
  use.id = 7;
  use.lane = 1;
  use.s = 10.0;
  out.objects.push_back(use);
  core::ArrivalParams p;
  p.speed_factor = 1.0;  // cap 10 m/s
  p.position_margin_m = 0.0;
  p.max_acceleration_mps2 = 3.0;
  core::trackedArrivals(map, {car(7, 0.0)}, p, 13.9, out);
  const auto& cells = out.lanes[0].cells;
  const double front = 10.0 + std::sqrt(5.0);  // half the box's diagonal: sqrt(2^2 + 1^2)
  EXPECT_DOUBLE_EQ(cells[11].earliest_arrival, 0.0) << "under the box";
  EXPECT_DOUBLE_EQ(cells[20].earliest_arrival, std::sqrt(2.0 * (20.0 - front) / 3.0));  // 2.28 s
  // Beyond 16.7 m of ramp (10 m/s reached after 3.33 s) it cruises: cell 40 at 3.33 + (40 - front - 16.67) / 10.
  EXPECT_NEAR(cells[40].earliest_arrival, 10.0 / 3.0 + (40.0 - front - 50.0 / 3.0) / 10.0, 1e-9);
  EXPECT_DOUBLE_EQ(cells[60].earliest_arrival, 1.0) << "the hidden space's earlier arrival stays";
  EXPECT_DOUBLE_EQ(cells[70].earliest_arrival, 0.0);
  EXPECT_EQ(cells[5].earliest_arrival, kInf) << "behind the stopped car: it does not reverse";
}

TEST(EarliestArrival, AMovingCarAtConstantSpeedWithTheBoundOnTop) {
  MapBuilder m;
  m.add(straight(1, {0, 0}, {100, 0}));
  const core::LaneMap map = m.build();
  core::LaneGridResult out = oneLane(1);
  core::ObjectUse use;
  use.id = 3;
  use.lane = 1;
  use.s = 10.0;
  out.objects.push_back(use);
  core::ArrivalParams p;
  p.speed_factor = 1.0;
  p.position_margin_m = 1.0;
  // 12 m/s on a 10 m/s lane: the cap is its own speed (it is not slowed down to the limit).
  core::trackedArrivals(map, {car(3, 12.0)}, p, 13.9, out);
  const double front = 10.0 + std::sqrt(5.0) + 1.0;
  EXPECT_DOUBLE_EQ(out.lanes[0].cells[50].earliest_arrival, (50.0 - front) / 12.0);
}

TEST(EarliestArrival, EgoClearTimeAndGoNoGo) {
  core::ArrivalParams p;                                    // 1.5 m/s^2 up to 8.33 m/s
  EXPECT_DOUBLE_EQ(core::egoClearTime(12.0, 0.0, p), 4.0);  // sqrt(2 * 12 / 1.5)
  EXPECT_NEAR(core::egoClearTime(50.0, 8.33, p), 50.0 / 8.33, 1e-12);

  MapBuilder m;
  m.add(straight(1, {0, 0}, {100, 0}));
  m.add(straight(2, {50, -50}, {50, 50}));
  const core::LaneMap map = m.build();  // no overlap in the map: conflict_half_length_m either side of the point
  core::AreaOfInterest aoi;
  aoi.ego_speed = 0.0;
  core::AoiLane al;
  al.lane = 1;
  al.order = 1;
  al.type = core::InteractionType::Crossing;
  al.interaction.lane = 1;
  al.interaction.s = 50.0;
  al.interaction.other = 2;
  al.interaction.distance = 10.0;
  aoi.lanes.push_back(al);
  core::LaneGridResult out = oneLane(1);
  auto at = [&](int k, double t) {
    out.lanes[0].cells[static_cast<std::size_t>(k)].earliest_arrival = t;
    out.lanes[0].cells[static_cast<std::size_t>(k)].decision_arrival = t;
  };
  at(47, 2.0);  // outside [48, 52]: not the conflict area
  at(49, 6.0);
  at(51, 5.5);
  out.lanes[0].cells[50].earliest_arrival = 0.3;  // a lead vehicle of the ego's: not in the decision (6 s there)
  out.lanes[0].cells[50].decision_arrival = 6.0;
  core::decideConflicts(map, aoi, p, out);
  const core::GridLane& gl = out.lanes[0];
  ASSERT_TRUE(gl.conflict_evaluated);
  EXPECT_DOUBLE_EQ(gl.conflict_arrival, 5.5);
  EXPECT_DOUBLE_EQ(gl.conflict_arrival_all, 0.3);
  EXPECT_DOUBLE_EQ(gl.conflict_s_begin, 48.0);
  EXPECT_DOUBLE_EQ(gl.conflict_s_end, 52.0);
  const double clear = std::sqrt(2.0 * (10.0 + 2.0 + 1.0) / 1.5);  // to the point, past it 2 m, the rear 1 m: 4.16 s
  EXPECT_DOUBLE_EQ(gl.ego_clear_time, clear);
  EXPECT_DOUBLE_EQ(gl.decision_margin, 5.5 - clear);
  EXPECT_TRUE(gl.go);  // margin 1.34 s >= 0.5 s
  at(50, 4.5);
  core::decideConflicts(map, aoi, p, out);
  EXPECT_FALSE(out.lanes[0].go) << "margin 0.34 s < 0.5 s";
  // An upstream continuation of an interacting lane is not evaluated itself (its road users reach the conflict
  // through the lane it leads into).
  aoi.lanes[0].leads_into = 5;
  core::LaneGridResult upstream = oneLane(1);
  core::decideConflicts(map, aoi, p, upstream);
  EXPECT_FALSE(upstream.lanes[0].conflict_evaluated);
  aoi.lanes[0].leads_into = 0;
  // A keeping lane is not a conflict.
  aoi.lanes[0].type = core::InteractionType::Keeping;
  core::LaneGridResult keep = oneLane(1);
  core::decideConflicts(map, aoi, p, keep);
  EXPECT_FALSE(keep.lanes[0].conflict_evaluated);
}

TEST(EarliestArrival, TheEgosStreamIsItsPathAheadOfItsRear) {
  core::AreaOfInterest aoi;
  aoi.ego_lane = 2;
  aoi.ego_s = 10.0;
  auto piece = [](LaneId lane, core::Transition via, bool behind, double s0) {
    core::PathPiece p;
    p.lane = lane;
    p.via = via;
    p.behind = behind;
    p.s_begin = s0;
    return p;
  };
  aoi.path = {piece(1, core::Transition::Follow, true, 0.0), piece(2, core::Transition::Start, false, 0.0),
              piece(3, core::Transition::Follow, false, 0.0), piece(4, core::Transition::ChangeLeft, false, 7.0),
              piece(5, core::Transition::ChangeOncoming, false, 0.0)};
  const auto z = core::egoStream(aoi);
  ASSERT_EQ(z.size(), 3u);  // not the lane behind, not the one driven against its direction
  EXPECT_EQ(z[0].lane, 2);
  EXPECT_DOUBLE_EQ(z[0].from, 0.0);  // the whole ego lane
  EXPECT_EQ(z[1].lane, 3);
  EXPECT_DOUBLE_EQ(z[1].from, 0.0);
  EXPECT_EQ(z[2].lane, 4);
  EXPECT_DOUBLE_EQ(z[2].from, 7.0);  // entered by a lane change there
  // As the AOI message has it (no transitions): the same stretches but the one driven against (no AOI type here).
  for (auto& p : aoi.path) {
    p.via = core::Transition::Follow;
    p.behind = false;
  }
  const auto w = core::egoStream(aoi);
  ASSERT_EQ(w.size(), 4u);
  EXPECT_EQ(w[0].lane, 2);
  EXPECT_DOUBLE_EQ(w[0].from, 0.0);
  EXPECT_DOUBLE_EQ(w[2].from, 7.0);
  aoi.ego_lane = 9;  // the ego lane not on the path: nothing sealed
  EXPECT_TRUE(core::egoStream(aoi).empty());
}

TEST(EarliestArrival, ALeadVehicleOnAMergeWithThePathDoesNotStandOnTheOtherLaneForTheDecision) {
  // Lane 1 (the ego's path from 40 m) and lane 2 merge over their last 10 m into lane 3; lane 5 branches off lane 1.
  const core::LaneMap map = mergeWithBranchMap();
  const double len_b = std::hypot(100.0, 20.0);  // lane 2's length
  const std::unordered_set<LaneId> lanes = {1, 2, 3, 5};
  const std::vector<core::SealedStretch> stream = {{1, 40.0}, {3, 0.0}};
  core::LaneReach all, decision;
  all.compute(map, lanes, 1, 48.0, 52.0);  // a car ahead of the ego, its front at 52 m
  decision.compute(map, lanes, 1, 48.0, 52.0, &stream);
  EXPECT_DOUBLE_EQ(all.distanceTo(2, len_b - 5.0, len_b - 4.0), 38.0);  // to the merge at 90 m: on lane 2 there
  EXPECT_TRUE(std::isinf(decision.distanceTo(2, len_b - 5.0, len_b - 4.0)));
  EXPECT_DOUBLE_EQ(decision.distanceTo(5, 0.0, 1.0), 48.0);  // it may leave the path
  EXPECT_DOUBLE_EQ(decision.distanceTo(3, 10.0, 11.0), 58.0);
}

TEST(EarliestArrival, BadInputIsRefused) {
  MapBuilder m;
  m.add(straight(1, {0, 0}, {100, 0}));
  const core::LaneMap map = m.build();
  core::LaneReach r;
  EXPECT_THROW(r.compute(map, {1}, 9, 0.0, 1.0), core::InvalidArgument);
  EXPECT_THROW(r.compute(map, {}, 1, 0.0, 1.0), core::InvalidArgument);
  EXPECT_THROW(r.compute(map, {1}, 1, std::nan(""), 1.0), core::InvalidArgument);
  core::ArrivalParams p;
  p.max_acceleration_mps2 = 0.0;
  EXPECT_THROW(p.validate(), core::InvalidArgument);
  p = {};
  p.ego_max_speed_mps = std::nan("");
  EXPECT_THROW(p.validate(), core::InvalidArgument);
  p = {};
  p.min_margin_s = -1.0;
  EXPECT_THROW(p.validate(), core::InvalidArgument);
  core::CharacterizerParams c;
  c.arrival.position_margin_m = 11.0;
  EXPECT_THROW(c.validate(), core::InvalidArgument);
}

}  // namespace
