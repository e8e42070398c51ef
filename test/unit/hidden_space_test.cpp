// Hidden space tracked in time (core::HiddenSpaceTracker): hand-computed fronts on a straight lane, a merge, a
// branch and two lanes side by side; the resets; bad input; and soundness against simulated road users that nobody
// sees (none is ever inside a stretch called provably empty, none arrives anywhere before the predicted time).

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "interaction_lane_grid/core/common/errors.hpp"
#include "interaction_lane_grid/core/grid/hidden_space.hpp"
#include "interaction_lane_grid/core/map/lane_map.hpp"
#include "support/lane_fixtures.hpp"

namespace core = interaction_lane_grid::core;
using core::LaneId;
using core::Point2;
using core::StationInterval;

namespace {

constexpr int64_t kSecond = 1000000000;

using interaction_lane_grid::test_support::MapBuilder;
using interaction_lane_grid::test_support::mergeWithBranchMap;
using interaction_lane_grid::test_support::straight;

core::HiddenSpaceParams exactParams() {
  core::HiddenSpaceParams p;
  p.speed_factor = 1.0;     // v_max = the 10 m/s limit: fronts in round numbers
  p.scan_duration_s = 0.0;  // ranges seen free untrimmed (trimming has its own test)
  p.free_margin_m = 0.0;
  return p;
}

core::LaneObservation seen(LaneId lane, std::vector<StationInterval> free = {}) { return {lane, std::move(free)}; }

void expectSet(const core::HiddenSpaceTracker& h, LaneId lane, const std::vector<StationInterval>& want) {
  const auto got = h.reachable(lane);
  ASSERT_EQ(got.size(), want.size()) << "lane " << lane;
  for (std::size_t i = 0; i < want.size(); ++i) {
    EXPECT_NEAR(got[i].begin, want[i].begin, 1e-9) << "lane " << lane << " range " << i;
    EXPECT_NEAR(got[i].end, want[i].end, 1e-9) << "lane " << lane << " range " << i;
  }
}

TEST(HiddenSpace, StraightLaneFrontMovesAtVmaxFromTheOpenStart) {
  MapBuilder m;
  m.add(straight(1, {0, 0}, {100, 0}));
  const core::LaneMap map = m.build();
  core::HiddenSpaceTracker h(exactParams());
  h.update(map, 1, 0, {0, 0}, {seen(1, {{0, 100}})});
  EXPECT_EQ(h.lastReset(), "first frame");
  expectSet(h, 1, {});
  EXPECT_TRUE(h.provablyEmpty(1, 0, 100));
  EXPECT_NEAR(h.earliestArrival(1, 50, 51), 5.0, 1e-9);  // from the lane's start (nothing feeds it: the map's edge)

  h.update(map, 1, kSecond / 2, {0, 0}, {seen(1)});  // 0.5 s later, nothing seen
  EXPECT_EQ(h.lastReset(), "");
  expectSet(h, 1, {{0, 5}});
  EXPECT_TRUE(h.provablyEmpty(1, 10, 20));
  EXPECT_FALSE(h.provablyEmpty(1, 4, 6));
  EXPECT_NEAR(h.earliestArrival(1, 50, 51), 4.5, 1e-9);
  EXPECT_EQ(h.earliestArrival(1, 2, 3), 0.0);
}

TEST(HiddenSpace, AStretchSeenFreeStaysProvablyEmptyWhileHiddenUntilAFrontReachesIt) {
  MapBuilder m;
  m.add(straight(1, {0, 0}, {200, 0}));
  const core::LaneMap map = m.build();
  core::HiddenSpaceTracker h(exactParams());
  h.update(map, 1, 0, {0, 0}, {seen(1, {{0, 100}, {110, 200}})});  // [100, 110] hidden behind a truck
  expectSet(h, 1, {{100, 110}});
  h.update(map, 1, kSecond / 10, {1, 0}, {seen(1, {{0, 60}})});  // now only [0, 60] is seen
  expectSet(h, 1, {{100, 111}});
  EXPECT_TRUE(h.provablyEmpty(1, 60, 100)) << "hidden now, but nothing could have got there since it was seen free";
  EXPECT_TRUE(h.provablyEmpty(1, 111.5, 200));
  EXPECT_NEAR(h.earliestArrival(1, 60, 61), 6.0, 1e-9);    // 60 m from the start at 10 m/s
  EXPECT_NEAR(h.earliestArrival(1, 150, 151), 3.9, 1e-9);  // from the front at 111 m
  for (int f = 2; f <= 20; ++f) h.update(map, 1, f * kSecond / 10, {1, 0}, {seen(1, {{0, 60}})});
  // 1.9 s later the front from the start is at 19 m but seen free; the one from 111 m is at 130 m.
  expectSet(h, 1, {{100, 130}});
  EXPECT_TRUE(h.provablyEmpty(1, 60, 100));
}

TEST(HiddenSpace, MergeTakesTheFrontOfEitherIncomingLane) {
  MapBuilder m;
  const auto p = m.add(straight(1, {-100, 0}, {0, 0}));
  const auto a = m.add(straight(2, {0, 0}, {50, 0}));
  const auto b = m.add(straight(3, {0, -20}, {50, -10}));
  const auto c = m.add(straight(4, {50, 0}, {100, 0}));
  m.link(p, a);
  m.link(a, c);
  m.link(b, c);
  const core::LaneMap map = m.build();
  core::HiddenSpaceTracker h(exactParams());
  const double len_b = map.lane(3).length();
  h.update(map, 1, 0, {0, 0},
           {seen(1, {{0, 100}}), seen(2, {{0, 50}}), seen(3, {{0, len_b - 10}}), seen(4, {{0, 50}})});
  expectSet(h, 3, {{len_b - 10, len_b}});
  h.update(map, 1, kSecond / 2, {0, 0}, {seen(1), seen(2), seen(3), seen(4)});
  expectSet(h, 1, {{0, 5}});  // open start (nothing before it is tracked)
  expectSet(h, 2, {});        // fed only by lane 1, whose front is 95 m away
  expectSet(h, 3, {{0, 5}, {len_b - 10, len_b}});
  expectSet(h, 4, {{0, 5}});  // from lane 3's end, for the whole 0.5 s
  EXPECT_NEAR(h.earliestArrival(4, 20, 21), 1.5, 1e-9);
  EXPECT_NEAR(h.earliestArrival(2, 0, 1), 9.5, 1e-9);  // lane 1's front at 5 m has 95 m to go
}

TEST(HiddenSpace, BranchFeedsEverySuccessor) {
  MapBuilder m;
  const auto p = m.add(straight(1, {0, 0}, {100, 0}));
  const auto a = m.add(straight(2, {100, 0}, {150, 10}));
  const auto b = m.add(straight(3, {100, 0}, {150, -10}));
  m.link(p, a);
  m.link(p, b);
  const core::LaneMap map = m.build();
  core::HiddenSpaceTracker h(exactParams());
  h.update(map, 1, 0, {0, 0}, {seen(1, {{0, 90}}), seen(2, {{0, 100}}), seen(3, {{0, 100}})});
  h.update(map, 1, 3 * kSecond / 10, {0, 0}, {seen(1, {{0, 90}}), seen(2), seen(3)});
  expectSet(h, 1, {{90, 100}});
  expectSet(h, 2, {{0, 3}});
  expectSet(h, 3, {{0, 3}});
}

TEST(HiddenSpace, ARoadUserMayChangeIntoTheNeighbourLane) {
  MapBuilder m;
  const auto l = m.add(straight(1, {0, 0}, {100, 0}));
  const auto n = m.add(straight(2, {0, 3.5}, {100, 3.5}));
  m.rel[l].left = core::Neighbour{2, false};  // a solid line: not trusted, a road user may cross it
  m.rel[n].right = core::Neighbour{1, false};
  const core::LaneMap map = m.build();
  core::HiddenSpaceTracker h(exactParams());
  h.update(map, 1, 0, {0, 0}, {seen(1, {{0, 20}, {30, 100}}), seen(2, {{0, 100}})});
  h.update(map, 1, kSecond / 10, {0, 0}, {seen(1), seen(2)});
  expectSet(h, 1, {{0, 1}, {20, 31}});
  expectSet(h, 2, {{0, 1}, {20, 31}});
  EXPECT_TRUE(h.provablyEmpty(2, 2, 19));
  EXPECT_FALSE(h.provablyEmpty(2, 25, 26));
  EXPECT_NEAR(h.earliestArrival(2, 40, 41), 0.9, 1e-9);
}

TEST(HiddenSpace, RangesSeenFreeLoseTheMarginAtBothEndsAndTheSweepDownstream) {
  MapBuilder m;
  m.add(straight(1, {0, 0}, {100, 0}));
  const core::LaneMap map = m.build();
  core::HiddenSpaceParams p = exactParams();
  p.scan_duration_s = 0.1;  // 10 m/s x 0.1 s = 1 m off the downstream end
  p.free_margin_m = 0.5;
  core::HiddenSpaceTracker h(p);
  // Two adjacent cells make one range: trimmed once, at its ends.
  h.update(map, 1, 0, {0, 0}, {seen(1, {{10, 50}, {50, 90}})});
  expectSet(h, 1, {{0, 10.5}, {88.5, 100}});
  EXPECT_TRUE(h.provablyEmpty(1, 10.5, 88.5));
}

TEST(HiddenSpace, AStretchSeenFreeIntoEverySuccessorIsTrimmedAtItsFarEndOnly) {
  // Lane 1 (50 m) branches into lanes 2 and 3 (50 m each); v_max 10 m/s, sweep 0.1 s, margin 1.5 m: a stretch loses
  // 1.5 m upstream and 1.5 + 1 = 2.5 m downstream, but not where it runs on seen free across a lane boundary.
  MapBuilder m;
  const auto a = m.add(straight(1, {0, 0}, {50, 0}));
  const auto b = m.add(straight(2, {50, 0}, {100, 0}));
  const auto c = m.add(straight(3, {50, 0}, {90, 30}));
  m.link(a, b);
  m.link(a, c);
  const core::LaneMap map = m.build();
  core::HiddenSpaceParams p = exactParams();
  p.scan_duration_s = 0.1;
  p.free_margin_m = 1.5;
  {
    core::HiddenSpaceTracker h(p);
    h.update(map, 1, 0, {0, 0}, {seen(1, {{0, 50}}), seen(2, {{0, 50}}), seen(3, {{0, 50}})});
    expectSet(h, 1, {{0, 1.5}});    // the map's edge upstream: the margin; downstream it runs on into both
    expectSet(h, 2, {{47.5, 50}});  // its start runs on from lane 1's 50 m: no margin
    expectSet(h, 3, {{47.5, 50}});
  }
  {
    // Lane 3 seen free only over its first metre: the road user at lane 1's end may leave into it, 1 m of the
    // 2.5 m is seen beyond the boundary, so lane 1 loses 1.5 m; lane 3's short stretch runs on from lane 1 upstream
    // (no margin there) and loses its own 2.5 m downstream (nothing of it is left).
    core::HiddenSpaceTracker h(p);
    h.update(map, 1, 0, {0, 0}, {seen(1, {{0, 50}}), seen(2, {{0, 50}}), seen(3, {{0, 1}})});
    expectSet(h, 1, {{0, 1.5}, {48.5, 50}});
    expectSet(h, 2, {{47.5, 50}});
    expectSet(h, 3, {{0, map.lane(3).length()}});
  }
  {
    // Lane 3 not tracked: nothing is known beyond lane 1's end on that side.
    core::HiddenSpaceTracker h(p);
    h.update(map, 1, 0, {0, 0}, {seen(1, {{0, 50}}), seen(2, {{0, 50}})});
    expectSet(h, 1, {{0, 1.5}, {47.5, 50}});
    expectSet(h, 2, {{47.5, 50}});
  }
}

TEST(HiddenSpace, StationsWithoutCellsAreProbedWhereTheSetIsOrWhereTheTrimsReach) {
  MapBuilder m;
  m.add(straight(1, {0, 0}, {100, 0}));
  const core::LaneMap map = m.build();
  core::HiddenSpaceParams p = exactParams();
  p.scan_duration_s = 0.1;
  p.free_margin_m = 1.5;
  core::HiddenSpaceTracker h(p);
  int calls = 0;
  // The grid sees [50, 80] free (cells cover [0, 50] only).
  const core::ProbeFree probe = [&](LaneId lane, double s0, double s1) {
    EXPECT_EQ(lane, 1);
    EXPECT_NEAR(s1 - s0, 1.0, 1e-9) << "1 m slabs on a fixed raster";
    ++calls;
    return s0 >= 50.0 - 1e-9 && s1 <= 80.0 + 1e-9;
  };
  core::LaneObservation o{1, {{0, 50}}, {{50, 100}}, {}};
  h.update(map, 1, 0, {0, 0}, {o}, probe);
  expectSet(h, 1, {{0, 1.5}, {77.5, 100}});  // one stretch [0, 80]: the margin upstream, 2.5 m downstream
  // The whole lane is in the set at first: the probe range is walked from both ends, each way until 3 slabs in a
  // row are not free: 50..79 free and 80..82 from below, 99..97 from above.
  EXPECT_EQ(calls, 36);
  // 0.1 s later the set is [0, 2.5] and [77.5, 100] (+1 m of growth is at the lane's end): only the slabs within
  // the trims' reach (1.5 + 1 + 1 = 3.5 m) of [77.5, 100] are probed, from 74 m: 74..79 free and 80..82 from below,
  // 99..97 from above.
  calls = 0;
  h.update(map, 1, kSecond / 10, {0, 0}, {o}, probe);
  expectSet(h, 1, {{0, 1.5}, {77.5, 100}});
  EXPECT_EQ(calls, 12);
  // Without a probe function the probe ranges are not seen.
  core::HiddenSpaceTracker q(p);
  q.update(map, 1, 0, {0, 0}, {o});
  expectSet(q, 1, {{0, 1.5}, {47.5, 100}});
}

TEST(HiddenSpace, AStretchExplainedByATrackedRoadUserLeavesTheSetUntilItIsLost) {
  MapBuilder m;
  m.add(straight(1, {0, 0}, {100, 0}));
  const core::LaneMap map = m.build();
  core::HiddenSpaceParams p = exactParams();
  p.scan_duration_s = 0.1;
  p.free_margin_m = 1.5;
  core::HiddenSpaceTracker h(p);
  // A tracked car over [40, 45], seen free before and after it: one stretch with the free ranges.
  const core::LaneObservation tracked{1, {{0, 40}, {45, 100}}, {}, {{40, 45}}};
  h.update(map, 1, 0, {0, 0}, {tracked});
  expectSet(h, 1, {{0, 1.5}, {97.5, 100}});
  EXPECT_TRUE(h.provablyEmpty(1, 40, 45)) << "no unseen road user there: the one there is tracked";
  // Without it, the free ranges are trimmed on either side of the car.
  core::HiddenSpaceTracker q(p);
  q.update(map, 1, 0, {0, 0}, {{1, {{0, 40}, {45, 100}}, {}, {}}});
  expectSet(q, 1, {{0, 1.5}, {37.5, 46.5}, {97.5, 100}});
  // Still tracked 0.1 s later: its stretch is put back, grows 1 m, and leaves again.
  h.update(map, 1, kSecond / 10, {0, 0}, {tracked});
  expectSet(h, 1, {{0, 1.5}, {97.5, 100}});
  // Lost from tracking (its cells hidden, [38, 50]): where it was is in the set again, grown 1 m ([40, 46]); what
  // was seen free around it stays out.
  h.update(map, 1, 2 * kSecond / 10, {0, 0}, {{1, {{0, 38}, {50, 100}}, {}, {}}});
  expectSet(h, 1, {{0, 1.5}, {40, 46}, {97.5, 100}});
  EXPECT_FALSE(h.provablyEmpty(1, 45, 46)) << "the car may be there, unseen";
}

TEST(HiddenSpace, AStoppedBlockerHoldsBackWhatIsBehindItUntilItCouldHaveOpenedAGap) {
  // Issue 16, the blocker hold: a blocker closes lane 1 over [40, 42] (LaneHold, released 2 s from the stamp); behind
  // it the lane is unseen, ahead of it seen free.
  MapBuilder m;
  m.add(straight(1, {0, 0}, {100, 0}));
  const core::LaneMap map = m.build();
  auto frame = [](double release, std::vector<StationInterval> free) {
    core::LaneObservation o{1, std::move(free), {}, {{40, 42}}};  // the blocker's stretch: nothing else there
    o.hold = core::LaneHold{7, 40.0, 42.0, release};
    return o;
  };
  core::HiddenSpaceTracker h(exactParams());
  h.update(map, 1, 0, {0, 0}, {frame(2.0, {{42, 100}})});
  expectSet(h, 1, {{0, 40}});
  // A front at 40 m (the set's end, behind the blocker) passes 42 m at the release, 2 s, and is at 60 m 1.8 s later
  // at 10 m/s: 3.8 s (without the hold 2.0 s). Into the blocker's stretch it comes at once: [41, 41.5] at 0.1 s.
  EXPECT_NEAR(h.earliestArrival(1, 60, 60.5), 3.8, 1e-9);
  EXPECT_NEAR(h.earliestArrival(1, 41, 41.5), 0.1, 1e-9);
  core::HiddenSpaceTracker free_to_go(exactParams());
  free_to_go.update(map, 1, 0, {0, 0}, {{1, {{42, 100}}, {}, {{40, 42}}}});
  EXPECT_NEAR(free_to_go.earliestArrival(1, 60, 60.5), 2.0, 1e-9);

  // 0.5 s later, the stretch 42-60 m now unseen (hidden behind something else), the blocker still there, its release
  // now 1.5 s: the set grew 5 m but not past the blocker's far end, 42 m, and the stretch left the set again; what
  // lies ahead of it is still provably empty. Release 1.5 s: 60 m at 1.5 + 1.8 = 3.3 s.
  h.update(map, 1, kSecond / 2, {0, 0}, {frame(1.5, {{60, 100}})});
  EXPECT_EQ(h.lastReset(), "");
  expectSet(h, 1, {{0, 40}});
  EXPECT_TRUE(h.provablyEmpty(1, 42, 60));
  EXPECT_NEAR(h.earliestArrival(1, 60, 60.5), 3.3, 1e-9);

  // A blocker that could have opened a gap between the frames (release 0.3 s < 0.5 s) holds nothing back: what its
  // stretch took out is put back and the set grows through it, 5 m from 42 m.
  core::HiddenSpaceTracker q(exactParams());
  q.update(map, 1, 0, {0, 0}, {frame(0.3, {{42, 100}})});
  q.update(map, 1, kSecond / 2, {0, 0}, {frame(0.3, {{60, 100}})});
  expectSet(q, 1, {{0, 40}, {42, 47}});
  // Nor does another blocker in its place (another id), nor none: the stretch it explained is put back and grows.
  core::HiddenSpaceTracker other(exactParams());
  other.update(map, 1, 0, {0, 0}, {frame(2.0, {{42, 100}})});
  core::LaneObservation next = frame(2.0, {{60, 100}});
  next.hold->id = 8;
  other.update(map, 1, kSecond / 2, {0, 0}, {next});
  expectSet(other, 1, {{0, 40}, {42, 47}});
  core::HiddenSpaceTracker gone(exactParams());
  gone.update(map, 1, 0, {0, 0}, {frame(2.0, {{42, 100}})});
  gone.update(map, 1, kSecond / 2, {0, 0}, {{1, {{60, 100}}, {}, {}}});
  expectSet(gone, 1, {{0, 47}});

  // What the set holds in the stretch without having come from behind it (here: the whole lane at the first frame,
  // the stretch not explained) may be a road user ahead of the blocker: not held.
  core::HiddenSpaceTracker unclear(exactParams());
  core::LaneObservation o = frame(2.0, {{50, 100}});
  o.explained.clear();
  unclear.update(map, 1, 0, {0, 0}, {o});
  EXPECT_NEAR(unclear.earliestArrival(1, 60, 60.5), 1.0, 1e-9);

  // A hold that is not a stretch, or has no finite release, is refused.
  core::LaneObservation bad = frame(2.0, {});
  bad.hold->s_end = 39.0;
  EXPECT_THROW(h.update(map, 1, kSecond, {0, 0}, {bad}), core::InvalidArgument);
  bad = frame(std::numeric_limits<double>::infinity(), {});
  EXPECT_THROW(h.update(map, 1, kSecond, {0, 0}, {bad}), core::InvalidArgument);
}

TEST(HiddenSpace, AnUntrackedNeighbourMayChangeInAnywhere) {
  MapBuilder m;
  const auto l = m.add(straight(1, {0, 0}, {100, 0}));
  m.add(straight(2, {0, 3.5}, {100, 3.5}));
  m.rel[l].left = core::Neighbour{2, false};
  const core::LaneMap map = m.build();
  core::HiddenSpaceTracker h(exactParams());
  h.update(map, 1, 0, {0, 0}, {seen(1, {{0, 100}})});
  EXPECT_TRUE(h.provablyEmpty(1, 40, 41)) << "seen free now";
  EXPECT_DOUBLE_EQ(h.earliestArrival(1, 40, 41), 0.0) << "but one may come over at once";
  h.update(map, 1, kSecond / 10, {0, 0}, {seen(1, {{0, 30}})});
  expectSet(h, 1, {{30, 100}});  // not the 1 m front of the open start alone
}

TEST(HiddenSpace, ARoadUserOnACrossingLaneStandsOnTheOverlapOfBothAndDrivesOnAlongItsOwn) {
  MapBuilder m;
  const auto a = m.add(straight(1, {0, 0}, {100, 0}));
  const auto b = m.add(straight(2, {50, -50}, {50, 50}));
  core::Conflict c;
  c.type = core::ConflictType::Crossing;
  c.s_begin = 48.25, c.s_end = 51.75, c.other_s_begin = 48.25, c.other_s_end = 51.75;
  c.other = 2;
  m.rel[a].conflicts.push_back(c);
  c.other = 1;
  m.rel[b].conflicts.push_back(c);
  const core::LaneMap map = m.build();
  {
    core::HiddenSpaceTracker h(exactParams());
    // Both seen free: lane 2's front (from its open start at 10 m/s) passes the 0.5 m bin boundary at 48 m before the
    // overlap after 4.8 s, lane 1's own front would reach 49 m after 4.9 s.
    h.update(map, 1, 0, {0, 0}, {seen(1, {{0, 100}}), seen(2, {{0, 100}})});
    EXPECT_NEAR(h.earliestArrival(1, 49, 50), 4.8, 1e-9);
  }
  {
    core::HiddenSpaceTracker h(exactParams());
    // Lane 2 unseen over its overlap: lane 1's stretch of it may hold one at once, and is in the set once not seen.
    h.update(map, 1, 0, {0, 0}, {seen(1, {{0, 100}}), seen(2, {{0, 40}, {60, 100}})});
    EXPECT_TRUE(h.provablyEmpty(1, 48.5, 51.5)) << "seen free now";
    EXPECT_DOUBLE_EQ(h.earliestArrival(1, 49, 50), 0.0);
    h.update(map, 1, kSecond / 10, {0, 0}, {seen(1, {{0, 40}, {60, 100}}), seen(2)});
    expectSet(h, 1, {});  // not a source on lane 1: a road user crossing drives on along lane 2
    EXPECT_FALSE(h.provablyEmpty(1, 48.5, 51.5)) << "one of lane 2 may stand on the crossing";
    EXPECT_DOUBLE_EQ(h.earliestArrival(1, 49, 50), 0.0);
    EXPECT_TRUE(h.provablyEmpty(1, 52, 60));
    EXPECT_GT(h.earliestArrival(1, 55, 56), 5.0) << "from lane 1's own start only, not from the crossing";
  }
  {
    core::HiddenSpaceTracker h(exactParams());  // lane 2 untracked: anything may be on the crossing at once
    h.update(map, 1, 0, {0, 0}, {seen(1, {{0, 100}})});
    EXPECT_DOUBLE_EQ(h.earliestArrival(1, 49, 50), 0.0);
    h.update(map, 1, kSecond / 10, {0, 0}, {seen(1, {{0, 40}, {60, 100}})});
    expectSet(h, 1, {});
    EXPECT_FALSE(h.provablyEmpty(1, 48.5, 51.5));
    EXPECT_TRUE(h.provablyEmpty(1, 52, 60));
  }
}

TEST(HiddenSpace, TheDecisionViewLeavesOutLeadVehiclesOnAMergeButNotWhereTheyLeaveThePath) {
  // The ego on lane 1 at 50 m (its rear at 49 m); lanes 1 and 2 merge over their last 10 m into lane 3, the ego's
  // path; lane 5 branches off lane 1 (off the path). An unseen road user may be at [55, 60] ahead of the ego (its
  // blind zone) and at [30, 35] behind it.
  const core::LaneMap map = mergeWithBranchMap();
  const double len_b = std::hypot(100.0, 20.0);  // lane 2's length
  const std::vector<core::SealedStretch> stream = {{1, 49.0}, {3, 0.0}};
  core::HiddenSpaceTracker h(exactParams());
  h.update(map, 1, 0, {50, 0},
           {seen(1, {{0, 30}, {35, 55}, {60, 100}}), seen(2, {{0, len_b}}), seen(3, {{0, 100}}),
            seen(5, {{0, map.lane(5).length()}})},
           {}, stream);
  // Published: the one ahead of the ego reaches the merge (lane 1 at 90 m) after 3 s and stands on lane 2's stretch.
  EXPECT_NEAR(h.earliestArrival(2, len_b - 9.5, len_b - 9.0), 3.0, 1e-9);
  // Decision: lane 2's stretch only from lane 2's own open start, at 10 m/s to the 0.5 m bin boundary at 92 m.
  const double own = std::floor((len_b - 9.5) / 0.5) * 0.5 / 10.0;
  EXPECT_NEAR(h.decisionArrival(2, len_b - 9.5, len_b - 9.0), own, 1e-9);
  EXPECT_GT(h.decisionArrival(2, len_b - 9.5, len_b - 9.0), h.earliestArrival(2, len_b - 9.5, len_b - 9.0));
  // Upstream of the merge the views agree (nothing of the ego's stream gets there).
  EXPECT_NEAR(h.decisionArrival(2, 50, 51), h.earliestArrival(2, 50, 51), 1e-9);
  // It may leave the path: into lane 5 after 4 s along lane 1, in both views. (Coupled over the merge's whole
  // stretch, the published arrival was 3.05 s: at the merge after 3 s the road user stood on both lanes' whole
  // stretches at once, so at lane 1's last bin boundary at 3 s. By the sub-stretch it stands on lane 2 only where
  // its slabs overlap lane 2, and does not come back from there into lane 1 ahead of where it is.)
  EXPECT_NEAR(h.earliestArrival(5, 0, 1), 4.0, 1e-9);
  EXPECT_NEAR(h.decisionArrival(5, 0, 1), 4.0, 1e-9);
  // In the ego's stream the decision view reports nobody (the ego follows what is there).
  EXPECT_TRUE(std::isinf(h.decisionArrival(1, 60, 61)));
  EXPECT_EQ(h.earliestArrival(1, 60, 61), 0.0);
  // Kept over frames: 0.5 s later, nothing seen, the views still differ on the merge.
  h.update(map, 1, kSecond / 2, {50, 0}, {seen(1), seen(2), seen(3), seen(5)}, {}, stream);
  EXPECT_NEAR(h.earliestArrival(2, len_b - 9.5, len_b - 9.0), 2.5, 1e-9);        // the one ahead, now at 65 m
  EXPECT_NEAR(h.decisionArrival(2, len_b - 9.5, len_b - 9.0), own - 0.5, 1e-9);  // lane 2's front, now at 5 m
  // The ego further on, its stream from 10 m: an unseen road user on [0, 95] of lane 1 (most of it behind the
  // ego) is on the merge's stretch only in the published view.
  core::HiddenSpaceTracker g(exactParams());
  g.update(map, 1, 0, {10, 0},
           {seen(1, {{95, 100}}), seen(2, {{0, len_b}}), seen(3, {{0, 100}}), seen(5, {{0, map.lane(5).length()}})}, {},
           {{1, 10.0}, {3, 0.0}});
  EXPECT_EQ(g.earliestArrival(2, len_b - 9.5, len_b - 9.0), 0.0);
  EXPECT_NEAR(g.decisionArrival(2, len_b - 9.5, len_b - 9.0), own, 1e-9);
  // A bad stream station is refused.
  EXPECT_THROW(h.update(map, 1, kSecond, {50, 0}, {seen(1)}, {}, {{1, std::nan("")}}), core::InvalidArgument);
}

// Overlap coupling by sub-stretch (issue 16): two lanes that overlap along their whole length (a lane drawn beside
// another, 0.75 m of shared width) couple only where the slabs overlap, not over the whole stretch.
core::LaneMap besideMap(core::ConflictType type) {
  MapBuilder m;
  const auto a = m.add(straight(1, {0, 0}, {100, 0}));        // y in [-1.75, 1.75]
  const auto b = m.add(straight(2, {0, 2.75}, {100, 2.75}));  // y in [1, 4.5]
  core::Conflict c;
  c.type = type;
  c.s_begin = 0.0, c.s_end = 100.0, c.other_s_begin = 0.0, c.other_s_end = 100.0;
  c.other = 2;
  m.rel[a].conflicts.push_back(c);
  c.other = 1;
  m.rel[b].conflicts.push_back(c);
  return m.build();
}

TEST(HiddenSpace, OverlapStationsAreWhereTheSlabMeetsTheOtherLane) {
  const core::LaneMap beside = besideMap(core::ConflictType::Crossing);
  const core::Conflict& c = beside.relations(1).conflicts[0];
  auto r = core::overlapStations(beside, 1, c, 40.0, 40.5);
  ASSERT_TRUE(r.has_value());
  EXPECT_NEAR(r->begin, 39.9, 1e-9);  // the slab's own stations, 0.1 m wider at both ends
  EXPECT_NEAR(r->end, 40.6, 1e-9);
  // A slanted lane (the merge fixture's lane 2, from (0, -20) to (100, 0)) over lane 1's slab [95, 95.5]: the cut is
  // lane 1's x in [95, 95.5], y from -1.75 up to lane 2's upper bound (y = -20 + 0.2 x + 1.75 / cos(atan 0.2)).
  const core::LaneMap merge = mergeWithBranchMap();
  const core::Conflict& k = merge.relations(1).conflicts[0];
  r = core::overlapStations(merge, 1, k, 95.0, 95.5);
  ASSERT_TRUE(r.has_value());
  const double norm = std::hypot(100.0, 20.0), half = 1.75 * norm / 100.0;
  auto station = [&](double x, double y) { return (100.0 * x + 20.0 * (y + 20.0)) / norm; };
  EXPECT_NEAR(r->begin, station(95.0, -1.75) - 0.1, 1e-6);
  EXPECT_NEAR(r->end, station(95.5, -20.0 + 0.2 * 95.5 + half) - 0.0 + 0.1, 1e-6);
  // Lane 2 is 18 m below lane 1 at x = 10: no overlap.
  EXPECT_FALSE(core::overlapStations(merge, 1, k, 10.0, 10.5).has_value());
  EXPECT_THROW(core::overlapStations(merge, 1, k, 10.0, 10.0), core::InvalidArgument);
  EXPECT_THROW(core::overlapStations(merge, 7, k, 10.0, 11.0), core::InvalidArgument);
}

TEST(HiddenSpace, ALaneBesideAnotherIsOccupiedOnlyWhereItsOverlapCanHoldOne) {
  const core::LaneMap map = besideMap(core::ConflictType::Crossing);
  core::HiddenSpaceTracker h(exactParams());
  // Lane 2 hidden over [40, 45] only: one of its road users there stands on lane 1's bins whose slabs overlap it.
  h.update(map, 1, 0, {0, 0}, {seen(1, {{0, 100}}), seen(2, {{0, 40}, {45, 100}})});
  // Lane 1 at [60, 60.5] overlaps lane 2's [59.9, 60.6]: lane 2's front (45 m) reaches its bin boundary at 59.5 m
  // after 1.45 s. Coupled over the whole stretch, it was 0 (lane 2's set is on the stretch).
  EXPECT_NEAR(h.earliestArrival(1, 60, 60.5), 1.45, 1e-9);
  // Lane 1 at [20, 20.5] overlaps lane 2's [19.9, 20.6]: lane 2's own front from its open start passes 19.5 m after
  // 1.95 s (lane 1's own front gets there after 2 s).
  EXPECT_NEAR(h.earliestArrival(1, 20, 20.5), 1.95, 1e-9);
  h.update(map, 1, kSecond / 10, {0, 0}, {seen(1, {{0, 35}, {50, 100}}), seen(2, {{0, 35}, {50, 100}})});
  expectSet(h, 2, {{40, 46}});
  expectSet(h, 1, {});  // a crossing: occupancy only
  EXPECT_FALSE(h.provablyEmpty(1, 44, 45));
  EXPECT_FALSE(h.provablyEmpty(1, 46, 46.5)) << "lane 1's bin [46, 46.5] overlaps lane 2's [45.9, 46.6]";
  EXPECT_TRUE(h.provablyEmpty(1, 46.5, 50)) << "the whole stretch was held while lane 2's set was on any of it";
  EXPECT_TRUE(h.provablyEmpty(1, 35, 39.5));
  // Lane 1 at [48, 48.5] overlaps lane 2's [47.9, 48.6]: lane 2's front (46 m) at its boundary 47.5 m after 0.15 s.
  EXPECT_NEAR(h.earliestArrival(1, 48, 48.5), 0.15, 1e-9);
}

TEST(HiddenSpace, AMergeCouplesMotionOnlyOverTheSubStretchAndNotBackAndForth) {
  const core::LaneMap map = besideMap(core::ConflictType::Merging);
  core::HiddenSpaceTracker h(exactParams());
  h.update(map, 1, 0, {0, 0}, {seen(1, {{0, 100}}), seen(2, {{0, 40}, {45, 100}})});
  // Lane 1 at [60, 60.5] overlaps lane 2's [59.9, 60.6]: a road user of lane 2 with its front at 45 m is there
  // after 1.49 s at the earliest. Each hop between the lanes may gain the 0.1 m slack (0.01 s), no more: over the
  // 15 m, at least 1.3 s. Coupled over the whole stretch it was 0 (lane 2's set is on the stretch).
  const double t = h.earliestArrival(1, 60, 60.5);
  EXPECT_LE(t, 1.49 + 1e-9);
  EXPECT_GE(t, 1.3);
  EXPECT_GT(h.earliestArrival(1, 90, 90.5), 4.0);
  EXPECT_DOUBLE_EQ(h.earliestArrival(1, 44, 44.5), 0.0);  // over lane 2's set now
  // 0.5 s later, [30, 60] of both lanes unseen: lane 2's set grows to [40, 50]; lane 1 takes the bins whose slabs
  // overlap it, [39.5, 50.5] (not the whole stretch; and that road user does not come back into lane 2 from there).
  h.update(map, 1, kSecond / 2, {0, 0}, {seen(1, {{0, 30}, {60, 100}}), seen(2, {{0, 30}, {60, 100}})});
  expectSet(h, 2, {{40, 50}});
  expectSet(h, 1, {{39.5, 50.5}});
  EXPECT_TRUE(h.provablyEmpty(1, 51, 60));
  // An untracked other lane still holds the whole stretch.
  core::HiddenSpaceTracker g(exactParams());
  g.update(map, 1, 0, {0, 0}, {seen(1, {{0, 100}})});
  g.update(map, 1, kSecond / 10, {0, 0}, {seen(1, {{0, 30}, {60, 100}})});
  expectSet(g, 1, {{30, 60}});
}

TEST(HiddenSpace, ResetsOnTimeGoingBackAGapAJumpOrANewMap) {
  MapBuilder m;
  m.add(straight(1, {0, 0}, {100, 0}));
  const core::LaneMap map = m.build();
  core::HiddenSpaceParams p = exactParams();
  p.max_frame_gap_s = 1.0;
  p.max_ego_jump_m = 15.0;
  core::HiddenSpaceTracker h(p);
  auto start = [&](int64_t t) {
    h.update(map, 1, t, {0, 0}, {seen(1, {{0, 100}})});
    ASSERT_TRUE(h.provablyEmpty(1, 50, 60));
  };
  start(10 * kSecond);
  h.update(map, 1, 9 * kSecond, {0, 0}, {seen(1)});
  EXPECT_NE(h.lastReset().find("time went back 1"), std::string::npos) << h.lastReset();
  expectSet(h, 1, {{0, 100}});
  start(20 * kSecond);
  h.update(map, 1, 22 * kSecond, {0, 0}, {seen(1)});
  EXPECT_NE(h.lastReset().find("gap of 2"), std::string::npos) << h.lastReset();
  expectSet(h, 1, {{0, 100}});
  start(30 * kSecond);
  h.update(map, 1, 30 * kSecond + kSecond / 10, {40, 0}, {seen(1)});
  EXPECT_NE(h.lastReset().find("jumped 40"), std::string::npos) << h.lastReset();
  expectSet(h, 1, {{0, 100}});
  start(40 * kSecond);
  h.update(map, 2, 40 * kSecond + kSecond / 10, {0, 0}, {seen(1)});
  EXPECT_EQ(h.lastReset(), "the map changed");
  expectSet(h, 1, {{0, 100}});
}

TEST(HiddenSpace, ALaneThatBecomesTrackedStartsFullAndOneThatIsDroppedIsForgotten) {
  MapBuilder m;
  m.add(straight(1, {0, 0}, {100, 0}));
  m.add(straight(2, {0, 10}, {100, 10}));
  const core::LaneMap map = m.build();
  core::HiddenSpaceTracker h(exactParams());
  h.update(map, 1, 0, {0, 0}, {seen(1, {{0, 100}})});
  EXPECT_FALSE(h.tracked(2));
  EXPECT_FALSE(h.provablyEmpty(2, 0, 1));
  EXPECT_EQ(h.earliestArrival(2, 50, 51), 0.0);
  h.update(map, 1, kSecond / 10, {0, 0}, {seen(1), seen(2, {{0, 40}})});
  expectSet(h, 2, {{40, 100}});
  h.update(map, 1, 2 * kSecond / 10, {0, 0}, {seen(2)});
  EXPECT_FALSE(h.tracked(1));
  h.update(map, 1, 3 * kSecond / 10, {0, 0}, {seen(1), seen(2)});
  expectSet(h, 1, {{0, 100}});
}

TEST(HiddenSpace, BadInputIsRefusedAndChangesNothing) {
  MapBuilder m;
  m.add(straight(1, {0, 0}, {100, 0}));
  const core::LaneMap map = m.build();
  core::HiddenSpaceTracker h(exactParams());
  h.update(map, 1, 0, {0, 0}, {seen(1, {{0, 100}})});
  EXPECT_THROW(h.update(map, 1, kSecond / 10, {0, 0}, {seen(7)}), core::InvalidArgument);
  EXPECT_THROW(h.update(map, 1, kSecond / 10, {0, 0}, {seen(1), seen(1)}), core::InvalidArgument);
  EXPECT_THROW(h.update(map, 1, kSecond / 10, {0, 0}, {seen(1, {{0, std::nan("")}})}), core::InvalidArgument);
  EXPECT_THROW(h.update(map, 1, kSecond / 10, {std::nan(""), 0}, {seen(1)}), core::InvalidArgument);
  EXPECT_TRUE(h.provablyEmpty(1, 10, 100)) << "a refused frame must not change the state";
  const std::vector<void (*)(core::HiddenSpaceParams&)> breakers = {
      [](core::HiddenSpaceParams& q) { q.bin_length_m = 0.0; },
      [](core::HiddenSpaceParams& q) { q.speed_factor = 0.5; },
      [](core::HiddenSpaceParams& q) { q.default_speed_limit_mps = std::nan(""); },
      [](core::HiddenSpaceParams& q) { q.max_frame_gap_s = -1.0; },
      [](core::HiddenSpaceParams& q) { q.max_ego_jump_m = 0.0; },
      [](core::HiddenSpaceParams& q) { q.scan_duration_s = 1.5; },
      [](core::HiddenSpaceParams& q) { q.free_margin_m = -0.1; },
  };
  for (std::size_t i = 0; i < breakers.size(); ++i) {
    core::HiddenSpaceParams bad = exactParams();
    breakers[i](bad);
    EXPECT_THROW(core::HiddenSpaceTracker{bad}, core::InvalidArgument) << "case " << i;
  }
}

// Soundness against road users nobody sees. A merge map; road users enter at the open starts at random times and
// drive at random speeds up to v_max, stopping now and then; every frame a random part of each lane is seen free,
// never where a road user is (2.5 m either side of it). Asserted: no road user is ever inside a stretch called
// provably empty, and none reaches any station before the earliest arrival predicted for it at any earlier frame.
TEST(HiddenSpace, NoUnseenRoadUserIsWhereTheTrackerSaysNoneCanBe) {
  MapBuilder m;
  const auto a = m.add(straight(1, {0, 0}, {120, 0}));
  const auto b = m.add(straight(2, {0, -40}, {120, -5}));
  const auto c = m.add(straight(3, {120, 0}, {300, 0}));
  const auto d = m.add(straight(4, {0, 3.5}, {120, 3.5}));  // beside lane 1
  m.link(a, c);
  m.link(b, c);
  m.rel[a].left = core::Neighbour{4, true};
  m.rel[d].right = core::Neighbour{1, true};
  const core::LaneMap map = m.build();
  const std::vector<LaneId> ids = {1, 2, 3, 4};
  const double vmax = 16.0;  // limit 10 x factor 1.6 (the default)

  struct User {
    LaneId lane;
    double s;
    double speed;
  };
  std::mt19937 rng(20261217);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  core::HiddenSpaceTracker h;  // default parameters: factor 1.6, 0.5 m bins
  std::vector<User> users;
  // Predictions to check later: (frame time, lane, station, earliest arrival from then).
  struct Promise {
    double t;
    LaneId lane;
    double s;
    double arrival;
  };
  std::vector<Promise> promises;
  int violations = 0, empty_checks = 0, proven = 0;
  const double dt = 0.1;
  for (int f = 0; f < 600; ++f) {
    const double t = f * dt;
    // Move the road users (before the frame: they drove during dt).
    if (f > 0) {
      for (User& usr : users) {
        if (u01(rng) < 0.05) usr.speed = u01(rng) < 0.3 ? 0.0 : vmax * u01(rng);
        usr.s += usr.speed * dt;
        const double len = map.lane(usr.lane).length();
        if (usr.s > len) {
          const auto& next = map.relations(usr.lane).successors;
          if (next.empty()) {
            usr.lane = 0;
            continue;
          }
          usr.s -= len;
          usr.lane = next[0];
        }
        if (usr.lane == 1 && u01(rng) < 0.02) usr.lane = 4;  // change lanes side by side
      }
      users.erase(std::remove_if(users.begin(), users.end(), [](const User& x) { return x.lane == 0; }), users.end());
      for (LaneId start : {1, 2, 4}) {
        if (u01(rng) < 0.03) users.push_back({start, vmax * dt * u01(rng), vmax * u01(rng)});
      }
    }
    // Check earlier promises against where the road users are now.
    for (const User& usr : users) {
      for (const Promise& p : promises) {
        if (p.lane == usr.lane && std::abs(p.s - usr.s) < 0.25 && t - p.t < p.arrival - 1e-9) ++violations;
      }
    }
    // Observe: a random window of each lane seen free, cut around every road user.
    std::vector<core::LaneObservation> obs;
    for (LaneId id : ids) {
      const double len = map.lane(id).length();
      const double a0 = len * u01(rng), a1 = std::min(len, a0 + len * u01(rng));
      std::vector<StationInterval> free = {{a0, a1}};
      for (const User& usr : users) {
        if (usr.lane != id) continue;
        std::vector<StationInterval> cut;
        for (const auto& r : free) {
          if (usr.s + 2.5 <= r.begin || usr.s - 2.5 >= r.end) {
            cut.push_back(r);
            continue;
          }
          if (usr.s - 2.5 > r.begin) cut.push_back({r.begin, usr.s - 2.5});
          if (usr.s + 2.5 < r.end) cut.push_back({usr.s + 2.5, r.end});
        }
        free = cut;
      }
      obs.push_back({id, free});
    }
    h.update(map, 1, static_cast<int64_t>(std::llround(t * 1e9)), {0, 0}, obs);
    for (const User& usr : users) {
      ++empty_checks;
      if (h.provablyEmpty(usr.lane, usr.s - 0.1, usr.s + 0.1)) ++violations;
    }
    for (LaneId id : ids) {
      for (double s = 0.5; s < map.lane(id).length(); s += 7.0) {
        const double arr = h.earliestArrival(id, s - 0.25, s + 0.25);
        if (h.provablyEmpty(id, s - 0.25, s + 0.25)) ++proven;
        if (arr > 0.0 && std::isfinite(arr)) promises.push_back({t, id, s, arr});
      }
    }
    promises.erase(std::remove_if(promises.begin(), promises.end(), [&](const Promise& p) { return t - p.t > 20.0; }),
                   promises.end());
  }
  EXPECT_EQ(violations, 0);
  EXPECT_GT(empty_checks, 500) << "the simulation must have road users to check";
  EXPECT_GT(proven, 1000) << "the tracker must prove something, or the check proves nothing";
}

}  // namespace
