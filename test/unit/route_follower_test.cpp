// The ego's lane where lanes overlap (route lanes first, with hysteresis) and route following through a merge
// (the path behind the ego follows the lanes it drove), on maps built in code.

#include "interaction_lane_grid/core/map/route_follower.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "interaction_lane_grid/core/aoi/area_of_interest.hpp"
#include "interaction_lane_grid/core/common/errors.hpp"
#include "interaction_lane_grid/core/map/lane_map.hpp"
#include "interaction_lane_grid/core/map/routing.hpp"

namespace core = interaction_lane_grid::core;
using core::LaneId;
using core::Point2;

namespace {

core::LaneBound bound(std::vector<Point2> pts, int64_t way) {
  core::LaneBound b;
  b.way_id = way;
  b.type = "line_thin";
  b.subtype = "solid";
  b.line = core::Polyline(std::move(pts));
  return b;
}

/// Points along a centre line c(t), t in [0, 1], offset by `offset` to its left, every ~1 m.
template <typename F>
std::vector<Point2> offsetLine(F c, double length, double offset) {
  const int n = std::max(2, static_cast<int>(std::ceil(length)));
  std::vector<Point2> pts;
  for (int i = 0; i <= n; ++i) {
    const double t = static_cast<double>(i) / n, dt = 1e-4;
    const Point2 p = c(t);
    const Point2 d = (c(std::min(1.0, t + dt)) - c(std::max(0.0, t - dt))).normalized();
    pts.push_back(p + offset * Point2(-d.y(), d.x()));
  }
  return pts;
}

int64_t way_id = 1000;

/// A 3.5 m lane around the centre line c.
template <typename F>
core::Lane laneAlong(LaneId id, F c, double length) {
  way_id += 2;
  return core::makeLane(id, bound(offsetLine(c, length, 1.75), way_id),
                        bound(offsetLine(c, length, -1.75), way_id + 1));
}

Point2 lerp(Point2 a, Point2 b, double t) { return a + t * (b - a); }

/// A mini-roundabout-like overlap: the route R0 (x -50..0) -> R1 (x 0..40) -> R2 (x 40..100), eastbound on y = 0;
/// X leaves R0's end too and drifts north (to y = 3 at x = 40, then on to (100, 10)): for most of R1 it overlaps
/// it, and a pose a little north of R1's left bound lies in X only. X's heading is within 5 degrees of the road's.
core::LaneMap overlapMap() {
  std::vector<core::Lane> lanes;
  lanes.push_back(laneAlong(
      10,
      [](double t) {
        return lerp({-50, 0}, {0, 0}, t);
      },
      50));
  lanes.push_back(laneAlong(
      11,
      [](double t) {
        return lerp({0, 0}, {40, 0}, t);
      },
      40));
  lanes.push_back(laneAlong(
      12,
      [](double t) {
        return lerp({40, 0}, {100, 0}, t);
      },
      60));
  lanes.push_back(laneAlong(
      20,
      [](double t) {
        return lerp({0, 0}, {40, 3}, t);
      },
      40));
  lanes.push_back(laneAlong(
      21,
      [](double t) {
        return lerp({40, 3}, {100, 10}, t);
      },
      60));
  return core::LaneMap(std::move(lanes), core::LoadReport{});
}

core::Route routeOf(const core::LaneMap& map, const std::vector<LaneId>& lanes) {
  core::RouteFailure why;
  auto r = core::routeFromLanes(map, lanes, {}, 0.0, &why);
  if (!r) throw std::runtime_error("test route: " + why.reason);
  return *r;
}

TEST(EgoLane, TheMapTestedIsOneWhereLanesOverlap) {
  const core::LaneMap map = overlapMap();
  // At (20, 1.9): 0.15 m north of R1's left bound, inside X; at (20, 1.0) inside both.
  EXPECT_EQ(map.lanesContaining({20, 1.9}), (std::vector<LaneId>{20}));
  const auto both = map.lanesContaining({20, 1.0});
  EXPECT_EQ(both.size(), 2u);
  const auto succ = map.relations(10).successors;
  EXPECT_EQ(succ.size(), 2u) << "X and R1 both follow R0";
}

// The ego drives R1 about 1.9 m left of its centre line (GNSS offset, a wide car in a narrow mini roundabout): it
// is in X only now and then. Today's following (advanceRoute, else LaneMap::matchPose and a new plan) drops the
// route there and the AOI jumps to X; the route's lane, kept with hysteresis, does not.
TEST(EgoLane, RouteLaneKeptWithHysteresisWhereLanesOverlap) {
  const core::LaneMap map = overlapMap();
  const core::Route route = routeOf(map, {10, 11, 12});

  // What the AOI did without the follower's match: the pose off R1 is matched to X, off the route.
  const core::AreaOfInterest jumped = core::computeAreaOfInterest(map, route, {20, 1.9}, 0.0, 5.0);
  EXPECT_EQ(jumped.ego_lane, 20);
  EXPECT_EQ(jumped.status, core::AoiStatus::EgoOffRoute);
  // And advanceRoute alone loses the route there.
  core::Route advanced = route;
  EXPECT_FALSE(core::advanceRoute(map, advanced, {20, 1.9}, 0.0));

  core::RouteFollowerParams params;
  params.ego.hysteresis = 1.0;
  core::RouteFollower follower(params);
  follower.setRoute(route);
  const std::vector<Point2> poses = {{-10, 0.5}, {5, 1.2},  {12, 1.6}, {18, 1.9}, {22, 2.1},
                                     {28, 1.7},  {33, 2.3}, {38, 1.8}, {45, 1.0}, {55, 0.3}};
  for (const Point2& p : poses) {
    SCOPED_TRACE("ego at (" + std::to_string(p.x()) + ", " + std::to_string(p.y()) + ")");
    const core::RouteFollower::Result r = follower.update(map, p, 0.0);
    ASSERT_EQ(r.status, core::RouteFollower::Status::Ok) << r.message;
    EXPECT_FALSE(r.replanned);
    ASSERT_TRUE(follower.egoLane().has_value());
    const LaneId want = p.x() < 0 ? 10 : p.x() < 40 ? 11 : 12;
    EXPECT_EQ(follower.egoLane()->lane, want);
    EXPECT_EQ(follower.route()->steps.front().lane, want);
    const auto& lane = follower.egoLane();
    const core::AreaOfInterest aoi = core::computeAreaOfInterest(map, *follower.route(), p, 0.0, 5.0, {}, &*lane);
    EXPECT_EQ(aoi.ego_lane, want);
    EXPECT_NE(aoi.status, core::AoiStatus::EgoOffRoute) << aoi.message;
    ASSERT_TRUE(aoi.ego_route_step.has_value());
    EXPECT_EQ(*aoi.ego_route_step, 0u);
  }
  // Beyond the hysteresis (2.15 m from R1's bound, inside X) the ego has left R1: X.
  follower.update(map, {30, 3.9}, 0.07);
  ASSERT_TRUE(follower.egoLane().has_value());
  EXPECT_EQ(follower.egoLane()->lane, 20);
}

// The same drive without hysteresis jumps to X at the first pose off R1: the parameter is what keeps the lane.
TEST(EgoLane, WithoutHysteresisTheEgoJumpsToTheOverlappingLane) {
  const core::LaneMap map = overlapMap();
  core::RouteFollowerParams params;
  params.ego.hysteresis = 0.0;
  core::RouteFollower follower(params);
  follower.setRoute(routeOf(map, {10, 11, 12}));
  ASSERT_EQ(follower.update(map, {12, 1.6}, 0.0).status, core::RouteFollower::Status::Ok);
  EXPECT_EQ(follower.egoLane()->lane, 11);
  follower.update(map, {18, 1.9}, 0.0);
  EXPECT_EQ(follower.egoLane()->lane, 20);
}

TEST(EgoLane, MatchOrder) {
  const core::LaneMap map = overlapMap();
  const core::Route route = routeOf(map, {10, 11, 12});
  core::EgoLaneParams p;
  p.hysteresis = 1.0;
  // In both R1 and X: the route's lane, even without a previous match (X is not on the route).
  auto m = core::matchEgoLane(map, &route, {20, 1.0}, 0.07, std::nullopt, p);
  ASSERT_TRUE(m.has_value());
  EXPECT_EQ(m->lane, 11);
  EXPECT_EQ(m->route_step.value_or(99), 1u);
  EXPECT_FALSE(m->kept);
  // Previous X, in both: the route still comes first.
  m = core::matchEgoLane(map, &route, {20, 1.0}, 0.07, LaneId{20}, p);
  EXPECT_EQ(m->lane, 11);
  // Off R1 by 0.15 m: kept only when it was the previous lane.
  m = core::matchEgoLane(map, &route, {20, 1.9}, 0.0, LaneId{11}, p);
  EXPECT_EQ(m->lane, 11);
  EXPECT_TRUE(m->kept);
  EXPECT_NEAR(m->s, 20.0, 1e-6);
  EXPECT_NEAR(m->lateral, 1.9, 1e-6);
  m = core::matchEgoLane(map, &route, {20, 1.9}, 0.0, std::nullopt, p);
  EXPECT_EQ(m->lane, 20);
  EXPECT_FALSE(m->route_step.has_value());
  // Progress is not delayed: past R1's end, inside R2, R2 at once although R1 is within the hysteresis.
  m = core::matchEgoLane(map, &route, {40.5, 0.0}, 0.0, LaneId{11}, p);
  EXPECT_EQ(m->lane, 12);
  EXPECT_EQ(m->route_step.value_or(99), 2u);
  // Without a route: the previous lane with hysteresis, then the map.
  m = core::matchEgoLane(map, nullptr, {20, -2.2}, 0.0, LaneId{11}, p);
  EXPECT_EQ(m->lane, 11);
  EXPECT_FALSE(m->route_step.has_value());
  EXPECT_FALSE(core::matchEgoLane(map, nullptr, {20, -3.0}, 0.0, LaneId{11}, p).has_value()) << "1.25 m off";
  // A heading across every lane: no lane.
  EXPECT_FALSE(core::matchEgoLane(map, &route, {20, 1.0}, M_PI / 2, LaneId{11}, p).has_value());
  EXPECT_FALSE(core::matchEgoLane(map, &route, {NAN, 1.0}, 0.0, LaneId{11}, p).has_value());
}

TEST(EgoLane, BadParametersThrow) {
  const core::LaneMap map = overlapMap();
  core::EgoLaneParams p;
  p.hysteresis = -0.1;
  EXPECT_THROW(core::matchEgoLane(map, nullptr, {0, 0}, 0.0, std::nullopt, p), core::InvalidArgument);
  p.hysteresis = core::kMaxEgoLaneHysteresis + 0.1;
  EXPECT_THROW(p.validate(), core::InvalidArgument);
  p.hysteresis = NAN;
  EXPECT_THROW(p.validate(), core::InvalidArgument);
  p.hysteresis = 1.0;
  p.max_heading_error = 0.0;
  EXPECT_THROW(p.validate(), core::InvalidArgument);
  core::RouteFollowerParams fp;
  fp.ego.hysteresis = 6.0;
  EXPECT_THROW(core::RouteFollower{fp}, core::InvalidArgument);
  fp.ego.hysteresis = 1.0;
  fp.routing.lane_change_penalty = -1.0;
  EXPECT_THROW(core::RouteFollower{fp}, core::InvalidArgument);
  core::RouteFollower f;
  EXPECT_THROW(f.setRoute(core::Route{}), core::InvalidArgument);
  core::Route r;
  r.steps.push_back({10, core::Transition::Start});
  EXPECT_THROW(core::advanceRouteTo(map, r, 1, 0.0), core::InvalidArgument);
}

TEST(EgoLane, DistanceToPolygon) {
  const core::Ring2 square = {{0, 0}, {2, 0}, {2, 2}, {0, 2}};
  EXPECT_DOUBLE_EQ(core::distanceToPolygon(square, {1, 1}), 0.0);
  EXPECT_NEAR(core::distanceToPolygon(square, {3, 1}), 1.0, 1e-12);
  EXPECT_NEAR(core::distanceToPolygon(square, {3, 3}), std::sqrt(2.0), 1e-12);
}

/// A merge: M (x 0..60, y = 0) has two predecessors, S (straight, from (-60, 0)) and B (from the south-west, a
/// bend ending eastbound at (0, 0)); N follows M. The route comes from B. The straightest predecessor of M is S.
core::LaneMap mergeMap() {
  std::vector<core::Lane> lanes;
  lanes.push_back(laneAlong(
      1,
      [](double t) {
        return lerp({-60, 0}, {0, 0}, t);
      },
      60));
  // Quarter circle of radius 40 about (0, 40), counter-clockwise from (-40, 40) heading south to (0, 0) heading east.
  lanes.push_back(laneAlong(
      2,
      [](double t) {
        const double a = M_PI * (1.0 + 0.5 * t);
        return Point2(40.0 * std::cos(a), 40.0 + 40.0 * std::sin(a));
      },
      63));
  lanes.push_back(laneAlong(
      3,
      [](double t) {
        return lerp({0, 0}, {60, 0}, t);
      },
      60));
  lanes.push_back(laneAlong(
      4,
      [](double t) {
        return lerp({60, 0}, {160, 0}, t);
      },
      100));
  return core::LaneMap(std::move(lanes), core::LoadReport{});
}

// The route comes into M from B; once the ego is on M the passed step B is dropped. The path behind the ego must
// still be B (the lanes it drove), not the straightest predecessor S: today the AOI behind a merge follows S and
// differs from the truth's (the scenario's route), Karlsruhe's 14 frames at the merge into lane 45308.
TEST(RouteFollowing, PathBehindTheEgoFollowsTheLanesItDroveThroughAMerge) {
  const core::LaneMap map = mergeMap();
  const auto& preds = map.relations(3).predecessors;
  ASSERT_EQ(preds.size(), 2u) << "M has two predecessors";

  // Planned from B: the follower drops B once the ego is on M, and keeps it in Route::passed.
  core::RouteFollower follower;
  follower.setGoal(4);
  const Point2 on_b = map.lane(2).centerline.pointAt(50.0);
  const double yaw_b = map.lane(2).centerline.headingAt(50.0);
  ASSERT_EQ(follower.update(map, on_b, yaw_b).status, core::RouteFollower::Status::Ok);
  EXPECT_EQ(follower.route()->laneIds(), (std::vector<LaneId>{2, 3, 4}));
  ASSERT_EQ(follower.update(map, {8, 0.2}, 0.0).status, core::RouteFollower::Status::Ok);
  EXPECT_EQ(follower.route()->laneIds(), (std::vector<LaneId>{3, 4}));
  EXPECT_EQ(follower.route()->passed, (std::vector<LaneId>{2}));
  const auto& lane = follower.egoLane();
  const core::AreaOfInterest aoi = core::computeAreaOfInterest(map, *follower.route(), {8, 0.2}, 0.0, 5.0, {}, &*lane);
  ASSERT_FALSE(aoi.path.empty());
  EXPECT_EQ(aoi.path.front().lane, 2) << "behind the ego: the lane it came from";
  EXPECT_TRUE(aoi.path.front().behind);
  EXPECT_NEAR(aoi.path.front().s_begin, map.lane(2).length() - 12.0, 0.05) << "20 m behind: 8 on M, 12 on B";
  // The truth's AOI, on the whole route, agrees.
  const core::AreaOfInterest truth = core::computeAreaOfInterest(map, routeOf(map, {2, 3, 4}), {8, 0.2}, 0.0, 5.0);
  ASSERT_FALSE(truth.path.empty());
  EXPECT_EQ(truth.path.front().lane, 2);

  // advanceRoute keeps the passed steps too (the lane-map server's ~route from a mission planner).
  core::Route given = routeOf(map, {2, 3, 4});
  ASSERT_TRUE(core::advanceRoute(map, given, {8, 0.2}, 0.0));
  EXPECT_EQ(given.passed, (std::vector<LaneId>{2}));
  EXPECT_EQ(core::computeAreaOfInterest(map, given, {8, 0.2}, 0.0, 5.0).path.front().lane, 2);

  // A route with no history behind the ego takes the straightest predecessor, S.
  core::Route fresh = routeOf(map, {3, 4});
  EXPECT_EQ(core::computeAreaOfInterest(map, fresh, {8, 0.2}, 0.0, 5.0).path.front().lane, 1);
}

// Re-planned after leaving the route, the lanes driven stay known (the path behind follows them); passed is bounded.
TEST(RouteFollowing, PassedLanesSurviveARePlanAndAreBounded) {
  const core::LaneMap map = mergeMap();
  core::RouteFollower follower;
  follower.setRoute(routeOf(map, {1, 3, 4}));  // through S
  const Point2 on_b = map.lane(2).centerline.pointAt(30.0);
  // The ego is on B, not on the route: re-planned from B.
  const auto r = follower.update(map, on_b, map.lane(2).centerline.headingAt(30.0));
  ASSERT_EQ(r.status, core::RouteFollower::Status::Ok);
  EXPECT_TRUE(r.replanned);
  EXPECT_EQ(follower.route()->laneIds(), (std::vector<LaneId>{2, 3, 4}));
  ASSERT_EQ(follower.update(map, {5, 0}, 0.0).status, core::RouteFollower::Status::Ok);
  EXPECT_EQ(follower.route()->passed.back(), 2);

  core::Route r2;
  for (int i = 0; i < 100; ++i) core::rememberPassed(r2, i % 2 == 0 ? 1 : 3);
  EXPECT_EQ(r2.passed.size(), core::kMaxPassedLanes);
  core::rememberPassed(r2, 3);
  EXPECT_EQ(r2.passed.size(), core::kMaxPassedLanes) << "the last lane is not repeated";
}

}  // namespace
