// The characterizer's hidden space over time (step 7, issue 16): a lane seen free, then occluded, is Hidden and
// provably empty; not before it was seen, not without a stamp, not after a restart (new map, gap), not with
// tracking off.

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "interaction_lane_grid/core/aoi/area_of_interest.hpp"
#include "interaction_lane_grid/core/case_study/case_study_maps.hpp"
#include "interaction_lane_grid/core/case_study/map_source.hpp"
#include "interaction_lane_grid/core/common/errors.hpp"
#include "interaction_lane_grid/core/grid/lane_grid.hpp"
#include "interaction_lane_grid/core/map/routing.hpp"
#include "support/visibility_grid.hpp"

namespace core = interaction_lane_grid::core;
namespace test_support = interaction_lane_grid::test_support;
using core::CellState;
using core::Point2;

namespace {

constexpr int64_t kTenth = 100'000'000;  // [ns]

struct Counts {
  int hidden = 0, proven = 0, proven_not_hidden = 0, free_with_arrival = 0;
};

Counts count(const core::LaneGridResult& r) {
  Counts n;
  for (const auto& l : r.lanes) {
    for (const auto& c : l.cells) {
      n.hidden += c.state == CellState::Hidden ? 1 : 0;
      n.proven += c.provably_empty ? 1 : 0;
      n.proven_not_hidden += c.provably_empty && c.state != CellState::Hidden && c.state != CellState::Unknown ? 1 : 0;
      n.free_with_arrival += c.state == CellState::Free && c.earliest_arrival > 0.0 ? 1 : 0;
    }
  }
  return n;
}

class HiddenSpaceInTheCharacterizer : public ::testing::Test {
 protected:
  void SetUp() override {
    namespace t = core::case_study::t_intersection;
    const Point2 ego(3.5, -22.0);
    const auto m = map.matchPose(ego, M_PI / 2);
    ASSERT_TRUE(m.has_value());
    route = *core::planRoute(map, m->lane, t::kEastboundEast, {}, m->s);
    aoi = core::computeAreaOfInterest(map, route, ego, M_PI / 2, 0.0);
  }
  core::LaneMap map = core::loadLaneMapFromString(core::caseStudyMapXml(core::CaseStudy::TIntersection));
  core::Route route;
  core::AreaOfInterest aoi;
  const Point2 sensor{3.5, -21.0};
  // Everything in range seen, then a van between the sensor and the lane from the left hides a stretch of it.
  const test_support::VisibilityGrid open = test_support::visibilityGrid(sensor, 100.0, {});
  const test_support::VisibilityGrid occluded =
      test_support::visibilityGrid(sensor, 100.0, {core::OrientedBox2{{-6.5, -14.3}, 0.0, 4.0, 2.0}});
};

TEST_F(HiddenSpaceInTheCharacterizer, SeenFreeThenOccludedIsProvablyEmptyAndStaysHidden) {
  core::LaneGridCharacterizer ch;
  const Counts first = count(ch.characterize(map, aoi, occluded.view, occluded.fov, {}, 0));
  EXPECT_GT(first.hidden, 5) << "the van hides part of the lane";
  EXPECT_EQ(first.proven, 0) << "first frame: what is hidden was never seen";
  ch.characterize(map, aoi, open.view, open.fov, {}, kTenth);
  const core::LaneGridResult r = ch.characterize(map, aoi, occluded.view, occluded.fov, {}, 2 * kTenth);
  const Counts then = count(r);
  EXPECT_EQ(then.hidden, first.hidden) << "the state is still Hidden";
  EXPECT_GT(then.proven, 5) << "seen free 0.1 s ago and in the van's shadow since";
  // Every stretch around the shadow is seen free in both frames, joined across the lane boundaries (1011 -> 1012):
  // nothing is left in the set next to it to get in (before the cross-boundary join the last 3.7 m of 1011 stayed
  // in the set and reached the shadow's end).
  EXPECT_EQ(then.proven, then.hidden);
  EXPECT_EQ(then.proven_not_hidden, 0);
  EXPECT_GT(then.free_with_arrival, 100) << "what is seen free gets an arrival time";
  EXPECT_EQ(ch.hiddenSpace().lastReset(), "");
}

TEST_F(HiddenSpaceInTheCharacterizer, NoProofWithoutAStampAfterARestartOrWithTrackingOff) {
  {
    core::LaneGridCharacterizer ch;
    ch.characterize(map, aoi, open.view, open.fov, {}, 0);
    EXPECT_EQ(count(ch.characterize(map, aoi, occluded.view, occluded.fov, {})).proven, 0) << "no stamp";
    ch.mapChanged();
    EXPECT_EQ(count(ch.characterize(map, aoi, occluded.view, occluded.fov, {}, kTenth)).proven, 0) << "new map";
    EXPECT_EQ(ch.hiddenSpace().lastReset(), "the map changed");
    ch.characterize(map, aoi, open.view, open.fov, {}, 2 * kTenth);
    EXPECT_EQ(count(ch.characterize(map, aoi, occluded.view, occluded.fov, {}, 30 * kTenth)).proven, 0) << "gap";
  }
  core::CharacterizerParams p;
  p.track_hidden_space = false;
  core::LaneGridCharacterizer ch(p);
  ch.characterize(map, aoi, open.view, open.fov, {}, 0);
  const Counts off = count(ch.characterize(map, aoi, occluded.view, occluded.fov, {}, kTenth));
  EXPECT_EQ(off.proven, 0);
  EXPECT_EQ(off.free_with_arrival, 0) << "tracking off: 0 (may be there) everywhere";
  p.track_hidden_space = true;
  p.hidden_space.free_margin_m = -1.0;
  EXPECT_THROW(core::LaneGridCharacterizer{p}, core::InvalidArgument);
}

// Rule 4 (issue 16): the cells a tracked road user explains (observed entirely, Occupied by it, nothing but free
// evidence outside its box) leave the hidden space with the cells seen free; without the tracked road user (or with
// it unmatched) they stay in it. Fed by the characterizer's own matching (out.objects), no separate path.
TEST_F(HiddenSpaceInTheCharacterizer, CellsATrackedRoadUserExplainsLeaveTheHiddenSpace) {
  // A stopped car on the far half of a lane beside the ego (its shadow falls beyond the lane's far bound).
  const core::AoiLane* al = nullptr;
  for (const auto& l : aoi.lanes) {
    if (l.lane != aoi.ego_lane && l.cells.size() >= 30 && (!al || l.cells.size() > al->cells.size())) al = &l;
  }
  ASSERT_NE(al, nullptr);
  const core::Lane& lane = map.lane(al->lane);
  const std::size_t mid = al->cells.size() / 3;
  const double s = 0.5 * (al->cells[mid].s_begin + al->cells[mid].s_end);
  const Point2 p = lane.centerline.pointAt(s);
  const double h = lane.centerline.headingAt(s);
  const Point2 n(-std::sin(h), std::cos(h));
  const double side = n.dot(p - sensor) > 0.0 ? 1.0 : -1.0;
  core::TrackedObject car;
  car.id = 7;
  car.cls = core::ObjectClass::Car;
  car.box = core::OrientedBox2{p + side * 0.8 * n, h, 4.5, 1.8};
  car.height = 1.5;
  car.hits = 20;
  car.age = 5.0;
  const test_support::VisibilityGrid g = test_support::visibilityGrid(sensor, 100.0, {car.box});
  auto held = [&](const std::vector<core::TrackedObject>& objects) {
    core::LaneGridCharacterizer ch;
    const core::LaneGridResult r = ch.characterize(map, aoi, g.view, g.fov, objects, 0);
    double len = 0.0;
    for (const auto& q : ch.hiddenSpace().reachable(al->lane)) {
      len += std::max(0.0, std::min(q.end, s + 4.0) - std::max(q.begin, s - 4.0));
    }
    int occupied = 0;
    for (const auto& l : r.lanes) {
      for (const auto& c : l.cells) occupied += l.lane == al->lane && c.occupying_object == 7 ? 1 : 0;
    }
    return std::make_pair(len, occupied);
  };
  const auto without = held({});
  const auto with = held({car});
  EXPECT_GT(with.second, 0) << "the car occupies cells of lane " << al->lane;
  EXPECT_GT(without.first, 4.0) << "its cells stay in the set when nothing explains them";
  EXPECT_LT(with.first, without.first - 1.0) << "cells it explains leave the set";
}

// The set holds unseen road users only: a tracked road user's cells are never provably empty, even where its box
// falls just short of them (its fit: a face at the nearest noisy return, a guessed length), so the boxes count grown
// by the rule-4 margin. Session 10: a car's front 0.09 m^2 into a Hidden cell proven empty (hidden_space_ros_test,
// highway_lane_change).
TEST_F(HiddenSpaceInTheCharacterizer, NoCellATrackedRoadUserMayReachIntoIsProvablyEmpty) {
  core::LaneGridCharacterizer plain;  // as in SeenFreeThenOccludedIsProvablyEmptyAndStaysHidden
  plain.characterize(map, aoi, occluded.view, occluded.fov, {}, 0);
  plain.characterize(map, aoi, open.view, open.fov, {}, kTenth);
  const core::LaneGridResult r = plain.characterize(map, aoi, occluded.view, occluded.fov, {}, 2 * kTenth);
  // The last pair of proven cells one after the other on a lane: a car behind the van ends 0.2 m before the second.
  std::size_t lane_index = 0, k = 0;
  bool found = false;
  for (std::size_t li = 0; li < r.lanes.size(); ++li) {
    const auto& cells = r.lanes[li].cells;
    for (std::size_t i = 0; i + 1 < cells.size(); ++i) {
      // Cells run either way along a lane (the AOI lists them from the interaction point): adjacent in s.
      const bool adjacent = std::abs(cells[i].s_end - cells[i + 1].s_begin) < 1e-6 ||
                            std::abs(cells[i].s_begin - cells[i + 1].s_end) < 1e-6;
      if (cells[i].provably_empty && cells[i + 1].provably_empty && adjacent) {
        lane_index = li;
        k = i;
        found = true;
      }
    }
  }
  ASSERT_TRUE(found) << "the van's shadow has two proven cells in a row";
  const core::Lane& lane = map.lane(r.lanes[lane_index].lane);
  // A 4.5 m car in cell k and beyond it, away from cell k + 1, its end 0.2 m before their shared station.
  const core::GridCell& a = r.lanes[lane_index].cells[k];
  const core::GridCell& b = r.lanes[lane_index].cells[k + 1];
  const double s = b.s_begin >= a.s_end - 1e-6 ? a.s_end - 0.2 - 2.25 : a.s_begin + 0.2 + 2.25;
  core::TrackedObject car;
  car.id = 9;
  car.cls = core::ObjectClass::Car;
  car.box = core::OrientedBox2{lane.centerline.pointAt(s), lane.centerline.headingAt(s), 4.5, 1.8};
  car.height = 1.5;
  car.hits = 20;
  car.age = 5.0;
  core::LaneGridCharacterizer ch;
  ch.characterize(map, aoi, occluded.view, occluded.fov, {}, 0);
  ch.characterize(map, aoi, open.view, open.fov, {}, kTenth);
  const core::LaneGridResult with = ch.characterize(map, aoi, occluded.view, occluded.fov, {car}, 2 * kTenth);
  ASSERT_EQ(with.lanes.size(), r.lanes.size());
  const core::GridCell& next = with.lanes[lane_index].cells[k + 1];
  EXPECT_EQ(next.state, CellState::Hidden) << "the box itself does not reach the cell";
  EXPECT_FALSE(next.provably_empty) << "0.2 m beyond a tracked car's box: the car may be there";
  int proven_before = 0, proven_with = 0;
  for (const auto& l : r.lanes) {
    for (const auto& c : l.cells) proven_before += c.provably_empty ? 1 : 0;
  }
  for (const auto& l : with.lanes) {
    for (const auto& c : l.cells) proven_with += c.provably_empty ? 1 : 0;
  }
  EXPECT_GT(proven_with, 0) << "the rest of the shadow stays proven";
  EXPECT_LT(proven_with, proven_before);
}

}  // namespace
