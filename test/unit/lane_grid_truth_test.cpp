// The simulation truth (truth::LaneGridTruth) on scenes whose answers are computed by hand in the comments. Lanes
// are made in code and their cells cut here (1 m slices of the lane polygon): no AOI or characterizer code runs.

#include <cmath>
#include <limits>
#include <set>
#include <vector>

#include <gtest/gtest.h>

#include "interaction_lane_grid/core/common/errors.hpp"
#include "interaction_lane_grid/core/sim/lidar_model.hpp"
#include "interaction_lane_grid/truth/lane_grid_truth.hpp"

namespace core = interaction_lane_grid::core;
namespace truth = interaction_lane_grid::truth;
using core::Point2;

namespace {

constexpr double kDeg = M_PI / 180.0;

core::LaneBound bound(Point2 a, Point2 b) {
  core::LaneBound l;
  l.line = core::Polyline({a, b});
  l.type = "line_thin";
  return l;
}

// A straight 3.5 m wide lane from a to b.
core::Lane straight(core::LaneId id, Point2 a, Point2 b) {
  const Point2 d = (b - a).normalized(), left(-d.y(), d.x());
  return core::makeLane(id, bound(a + 1.75 * left, b + 1.75 * left), bound(a - 1.75 * left, b - 1.75 * left));
}

// An AOI lane of 1 m cells over the whole lane.
core::AoiLane aoiLane(const core::Lane& lane, int order, core::InteractionType type) {
  core::AoiLane al;
  al.lane = lane.id;
  al.order = order;
  al.type = type;
  al.s_begin = 0.0;
  al.s_end = lane.length();
  for (int k = 0; k + 1 <= static_cast<int>(std::floor(lane.length() + 1e-9)); ++k) {
    core::AoiCell c;
    c.lane = lane.id;
    c.index = static_cast<std::size_t>(k);
    c.s_begin = k;
    c.s_end = k + 1;
    c.polygon = lane.slicePolygon(k, k + 1);
    c.center = lane.centerline.pointAt(k + 0.5);
    c.distance = k + 0.5;
    al.cells.push_back(c);
  }
  return al;
}

// Sensor 2 m above flat ground. Beams: -45 deg (near limit (2 - 0.5) / tan 45 = 1.5 m), -10, -2 (the farthest ground
// hit in range: 2 / tan 2 deg = 57.27 m), -1 (ground at 114.6 m: beyond R = 100, so not a ground beam), -0.5, 0, 2.
truth::TruthSensor sensorAt(Point2 p) {
  truth::TruthSensor s;
  s.position = p;
  s.height = 2.0;
  s.elevations_rad = {-45 * kDeg, -10 * kDeg, -2 * kDeg, -1 * kDeg, -0.5 * kDeg, 0.0, 2 * kDeg};
  s.max_range = 100.0;
  s.min_range = 0.5;
  return s;
}
constexpr double kFar = 57.2725;  // 2 / tan(2 deg)

core::TrackedObject car(int32_t id, Point2 centre, double yaw, double speed, double length = 4.5, double width = 1.8,
                        double height = 1.5) {
  core::TrackedObject o;
  o.id = id;
  o.cls = core::ObjectClass::Car;
  o.box = {centre, yaw, length, width};
  o.height = height;
  o.velocity = speed * Point2(std::cos(yaw), std::sin(yaw));
  o.moving = speed > 0.1;
  return o;
}

// The simulator's world for road users: one box per road user with its id.
void addRoadUsers(core::LidarWorld& w, const std::vector<core::TrackedObject>& users) {
  for (const auto& o : users) {
    core::BoxObstacle b;
    b.center_xy = o.box.centre;
    b.yaw_rad = o.box.yaw;
    b.length_m = o.box.length;
    b.width_m = o.box.width;
    b.height_m = o.height;
    b.z_bottom_m = o.z_bottom;
    b.label = core::PointLabel::kRoadUser;
    b.object_id = o.id;
    w.addBox(b);
  }
}

struct Scene {
  std::vector<core::Lane> lanes;
  core::LaneMap map;
  core::AreaOfInterest aoi;
};

Scene scene(std::vector<std::pair<core::Lane, std::pair<int, core::InteractionType>>> lanes) {
  Scene s;
  std::vector<core::Lane> ls;
  for (auto& l : lanes) ls.push_back(l.first);
  s.map = core::LaneMap(ls, core::LoadReport{});
  for (auto& l : lanes) s.aoi.lanes.push_back(aoiLane(s.map.lane(l.first.id), l.second.first, l.second.second));
  return s;
}

const truth::TruthCell& cell(const truth::TruthGrid& g, core::LaneId lane, int index) {
  const truth::TruthLane* l = g.find(lane);
  EXPECT_NE(l, nullptr);
  return l->cells.at(static_cast<std::size_t>(index));
}

}  // namespace

TEST(LaneGridTruth, FieldOfViewLimitsFollowTheRule) {
  // The VLP-32C at 1.85 m: the -1.333 deg beam meets the ground at 1.85 / tan(1.333 deg) = 79.5 m (fov_rule.md);
  // its steepest beam, -25 deg, hits a 0.5 m road user from (1.85 - 0.5) / tan(25 deg) = 2.90 m.
  const core::LidarSpec vlp = core::LidarSpec::vlp32c();
  EXPECT_NEAR(truth::farLimit(vlp.elevations_rad, 1.85, 100.0), 79.5, 0.1);
  EXPECT_NEAR(truth::nearLimit(vlp.elevations_rad, 1.85, 0.5, 0.5), 1.35 / std::tan(25 * kDeg), 1e-6);
  // VLP-16 (-15..+15 every 2 deg, 100 m): the -1 deg beam's ground hit, 1.85 / tan(1 deg) = 106.0 m, is beyond the
  // range, so the -3 deg beam decides: 1.85 / tan(3 deg) = 35.30 m; near: 1.35 / tan(15 deg) = 5.04 m.
  const core::LidarSpec v16 = core::LidarSpec::vlp16();
  EXPECT_NEAR(truth::farLimit(v16.elevations_rad, 1.85, v16.max_range_m), 1.85 / std::tan(3 * kDeg), 1e-3);
  EXPECT_NEAR(truth::nearLimit(v16.elevations_rad, 1.85, v16.min_range_m, 0.5), 1.35 / std::tan(15 * kDeg), 1e-3);
  // HDL-64E (120 m): the -1 deg beam reaches the ground at 106.0 m (slant 106.0 <= 120); the -2/3 deg one at 159 m.
  const core::LidarSpec h64 = core::LidarSpec::hdl64e();
  EXPECT_NEAR(truth::farLimit(h64.elevations_rad, 1.85, h64.max_range_m), 1.85 / std::tan(1 * kDeg), 0.05);
  // No downward beam within range: R; a sensor below h_min: the minimum range.
  EXPECT_DOUBLE_EQ(truth::farLimit({0.0, 0.1}, 1.85, 100.0), 100.0);
  EXPECT_DOUBLE_EQ(truth::nearLimit({-0.1}, 0.4, 0.7, 0.5), 0.7);
  EXPECT_NEAR(truth::farLimit(sensorAt({0, 0}).elevations_rad, 2.0, 100.0), kFar, 1e-3);
}

TEST(LaneGridTruth, OneBoxInFrontOfALaneHidesTheCellsInItsShadow) {
  // Lane along y = 20 from x = -50 to 50 (s = x + 50), sensor at the origin, a 2 x 2 m static box at (0, 10).
  // Its widest rays pass the near corners (+-1, 9): the shadow is |x| <= y / 9, i.e. |x| <= 2.03 at the lane's
  // near edge y = 18.25 and 2.42 at its far edge 21.75. So cells x in [-2, 2] are hidden whole; the cell
  // x in [2, 3] loses the integral over y in [18.25, 21.75] of (y / 9 - 2) = 0.778 m^2 of 3.5 m^2 (22.2 %, so it
  // is not Free at 90 %: Hidden); x in [3, 4] is all visible.
  Scene s = scene({{straight(1, {-50, 20}, {50, 20}), {1, core::InteractionType::Keeping}}});
  core::LidarWorld world;
  core::BoxObstacle box;
  box.center_xy = {0.0, 10.0};
  box.length_m = box.width_m = 2.0;
  box.height_m = 2.0;
  box.label = core::PointLabel::kStatic;
  world.addBox(box);
  truth::LaneGridTruth t;
  const truth::TruthGrid g = t.compute(s.map, s.aoi, sensorAt({0, 0}), world, {});
  for (int x = -2; x < 2; ++x) {
    EXPECT_EQ(cell(g, 1, x + 50).state, truth::TruthState::Hidden) << x;
    EXPECT_NEAR(cell(g, 1, x + 50).hidden, 1.0, 1e-6) << x;
  }
  EXPECT_EQ(cell(g, 1, 52).state, truth::TruthState::Hidden);
  EXPECT_NEAR(cell(g, 1, 52).hidden, 0.778 / 3.5, 0.003);
  EXPECT_NEAR(cell(g, 1, 52).free, 1.0 - 0.778 / 3.5, 0.003);
  EXPECT_EQ(cell(g, 1, 47).state, truth::TruthState::Hidden);  // x in [-3, -2], the mirror image
  EXPECT_NEAR(cell(g, 1, 47).hidden, 0.778 / 3.5, 0.003);
  for (int i : {0, 20, 46, 53, 80, 99}) {
    EXPECT_EQ(cell(g, 1, i).state, truth::TruthState::Free) << i;
    EXPECT_NEAR(cell(g, 1, i).free, 1.0, 1e-6) << i;
  }
  // A static obstacle is not a road user: nothing Occupied.
  for (const auto& c : g.find(1)->cells) EXPECT_NE(c.state, truth::TruthState::Occupied);
}

TEST(LaneGridTruth, ALongWallHidesTheLaneBehindItsMiddle) {
  // A 20 m wall (x in [-10, 10], y in [9.9, 10.1], 3 m high): the shadow at the lane's near edge is
  // |x| <= 10 * 18.25 / 9.9 = 18.4 m. The cells behind the middle of the wall, far from its ends, are hidden whole
  // (a truth casting shadows from the wall's vertices only sees them).
  Scene s = scene({{straight(1, {-50, 20}, {50, 20}), {1, core::InteractionType::Keeping}}});
  core::LidarWorld world;
  world.addPrism(core::PrismObstacle::wall({-10, 10}, {10, 10}, 0.2, 3.0));
  truth::LaneGridTruth t;
  const truth::TruthGrid g = t.compute(s.map, s.aoi, sensorAt({0, 0}), world, {});
  for (int x = -18; x < 18; ++x) {
    EXPECT_EQ(cell(g, 1, x + 50).state, truth::TruthState::Hidden) << x;
    EXPECT_NEAR(cell(g, 1, x + 50).hidden, 1.0, 1e-6) << x;
  }
  // Beyond the shadow's far-edge reach 10 * 21.75 / 9.9 = 22.0 m: visible.
  for (int x : {-50, -30, -23, 22, 30, 49}) EXPECT_EQ(cell(g, 1, x + 50).state, truth::TruthState::Free) << x;
  EXPECT_DOUBLE_EQ(t.visibleArea({{-1, 19}, {1, 19}, {1, 21}, {-1, 21}}), 0.0);
  EXPECT_NEAR(t.visibleArea({{-1, 5}, {1, 5}, {1, 7}, {-1, 7}}), 4.0, 1e-9);
  // A wall lower than occluder_min_top (a kerb) hides nothing; one above the sensor (a bridge deck) neither.
  core::LidarWorld low;
  low.addPrism(core::PrismObstacle::wall({-10, 10}, {10, 10}, 0.2, 0.2));
  low.addPrism(core::PrismObstacle::wall({-10, 12}, {10, 12}, 0.2, 1.0, 2.5));
  const truth::TruthGrid g2 = t.compute(s.map, s.aoi, sensorAt({0, 0}), low, {});
  for (const auto& c : g2.find(1)->cells) EXPECT_EQ(c.state, truth::TruthState::Free) << c.index;
}

TEST(LaneGridTruth, EmptyRoadIsUnknownBeyondTheFarLimitAndNearTheSensor) {
  // Lane along x from 0 to 150, sensor on its centre line at x = 0: r_near = 1.5 m, r_far = 57.27 m.
  Scene s = scene({{straight(1, {0, 0}, {150, 0}), {1, core::InteractionType::Keeping}}});
  truth::LaneGridTruth t;
  const truth::TruthGrid g = t.compute(s.map, s.aoi, sensorAt({0, 0}), core::LidarWorld(), {});
  EXPECT_NEAR(g.r_near, 1.5, 1e-9);
  EXPECT_NEAR(g.r_far, kFar, 1e-3);
  // x in [0, 1]: the 1.5 m disc covers most of it (about 2.6 of 3.5 m^2).
  EXPECT_EQ(cell(g, 1, 0).state, truth::TruthState::Unknown);
  for (int x = 2; x < 56; ++x) EXPECT_EQ(cell(g, 1, x).state, truth::TruthState::Free) << x;
  // sqrt(57^2 + 1.75^2) = 57.03 < r_far < 58: cell 57 straddles the limit; from 58 on, nothing is in view, and
  // out of view is Unknown, not Hidden (no occlusion).
  for (int x = 58; x < 150; ++x) {
    EXPECT_EQ(cell(g, 1, x).state, truth::TruthState::Unknown) << x;
    EXPECT_NEAR(cell(g, 1, x).out_of_view, 1.0, 1e-6) << x;
  }
  // A blind sector behind the sensor (sensor frame azimuths 170..190 deg) leaves that lane out of view.
  Scene back = scene({{straight(2, {-40, 0}, {-3, 0}), {1, core::InteractionType::Keeping}}});
  truth::TruthSensor blind = sensorAt({0, 0});
  blind.blind_sectors = {{170 * kDeg, 190 * kDeg}};
  const truth::TruthGrid gb = t.compute(back.map, back.aoi, blind, core::LidarWorld(), {});
  for (int x = 0; x < 27; ++x) EXPECT_EQ(cell(gb, 2, x).state, truth::TruthState::Unknown) << x;
}

TEST(LaneGridTruth, ACarJustOutsideTheRangeIsNotKnown) {
  // Lane along x from 0 to 150, sensor at x = 0. A car whose rear face is at x = 100.5: every beam's slant range
  // there exceeds R = 100 m, so no beam hits it: not known, its cells stay Unknown (beyond r_far), not Occupied.
  Scene s = scene({{straight(1, {0, 0}, {150, 0}), {1, core::InteractionType::Keeping}}});
  const std::vector<core::TrackedObject> far{car(7, {102.75, 0}, 0.0, 0.0)};
  core::LidarWorld world;
  addRoadUsers(world, far);
  truth::LaneGridTruth t;
  const truth::TruthGrid g = t.compute(s.map, s.aoi, sensorAt({0, 0}), world, far);
  ASSERT_EQ(g.objects.size(), 1u);
  EXPECT_FALSE(g.objects[0].known);
  for (int x = 100; x < 105; ++x) EXPECT_EQ(cell(g, 1, x).state, truth::TruthState::Unknown) << x;

  // The same car at 10 m/s with its rear face at x = 99: the -1 deg beam is at 2 - 99 tan(1 deg) = 0.27 m there,
  // inside its 0 .. 1.5 m, at a slant range of 99.0 m: known. Its footprint is Occupied although the ground there
  // is out of view, and the safety distance 10^2 / 12 = 8.33 m ahead of its front (x = 103.5) is Safety.
  const std::vector<core::TrackedObject> near{car(7, {101.25, 0}, 0.0, 10.0)};
  core::LidarWorld world2;
  addRoadUsers(world2, near);
  const truth::TruthGrid g2 = t.compute(s.map, s.aoi, sensorAt({0, 0}), world2, near);
  EXPECT_TRUE(g2.objects[0].known);
  EXPECT_NEAR(g2.objects[0].visible_outline, 1.8, 0.05);  // its rear face only
  EXPECT_EQ(g2.objects[0].lane, 1);
  EXPECT_NEAR(g2.objects[0].safety_length, 100.0 / 12.0, 1e-9);
  for (int x = 99; x < 103; ++x) {
    EXPECT_EQ(cell(g2, 1, x).state, truth::TruthState::Occupied) << x;
    EXPECT_EQ(cell(g2, 1, x).occupying_object, 7);
  }
  // The front cell 103 (x 103..104) holds the last 0.5 m of the car: Occupied; then 104..111 are Safety (to 111.83).
  EXPECT_EQ(cell(g2, 1, 103).state, truth::TruthState::Occupied);
  for (int x = 104; x < 112; ++x) {
    EXPECT_EQ(cell(g2, 1, x).state, truth::TruthState::Safety) << x;
    EXPECT_EQ(cell(g2, 1, x).cause_object, 7);
  }
  EXPECT_EQ(cell(g2, 1, 112).state, truth::TruthState::Unknown);
}

TEST(LaneGridTruth, ACarHiddenBehindATruckIsNotOccupied) {
  // Sensor at x = 0 on the lane; a stopped 10 m truck (x 10..20, 2.5 m wide, 3.5 m high) and, behind it, a car at
  // 10 m/s (x 32.75..37.25, 1.8 m wide). The truck's shadow at x = 32.75 spans |y| <= 1.25 * 32.75 / 10 = 4.1 m:
  // the car's whole outline is in it. The ideal observer does not know the car: its cells are Hidden (in view,
  // occluded), not Occupied, and there is no Safety ahead of it.
  Scene s = scene({{straight(1, {0, 0}, {150, 0}), {1, core::InteractionType::Keeping}}});
  const std::vector<core::TrackedObject> users{car(1, {15, 0}, 0.0, 0.0, 10.0, 2.5, 3.5), car(2, {35, 0}, 0.0, 10.0)};
  core::LidarWorld world;
  addRoadUsers(world, users);
  truth::LaneGridTruth t;
  const truth::TruthGrid g = t.compute(s.map, s.aoi, sensorAt({0, 0}), world, users);
  EXPECT_TRUE(g.objects[0].known);
  EXPECT_NEAR(g.objects[0].visible_outline, 2.5, 0.05);
  EXPECT_FALSE(g.objects[1].known);
  EXPECT_DOUBLE_EQ(g.objects[1].visible_outline, 0.0);
  for (int x = 10; x < 20; ++x) EXPECT_EQ(cell(g, 1, x).state, truth::TruthState::Occupied) << x;
  for (int x = 20; x < 57; ++x) EXPECT_EQ(cell(g, 1, x).state, truth::TruthState::Hidden) << x;
  for (int x = 2; x < 10; ++x) EXPECT_EQ(cell(g, 1, x).state, truth::TruthState::Free) << x;
}

TEST(LaneGridTruth, ABlockerOnASecondaryLaneProtectsThePrimaryLaneUpstream) {
  // AOI(1) merging lane A along y = 0 (x 0..100, s = x), AOI(2) lane B crossing it northwards at x = 30. A stopped
  // car on B at (30, 0) (x 29.1..30.9, y -2.25..2.25) covers A's cells 29 and 30. The sensor at (80, 0) sees A down
  // to x = 80 - 57.3 = 22.7, but behind the car the lane lies in its shadow (|y| <= 2.25 (80 - x) / 49.1 > 1.75):
  // upstream of the blocker, cells 0..21 are out of view and 23..28 hidden; all of them are Protected.
  Scene s = scene({{straight(10, {0, 0}, {100, 0}), {1, core::InteractionType::Merging}},
                   {straight(20, {30, -50}, {30, 50}), {2, core::InteractionType::Crossing}}});
  const std::vector<core::TrackedObject> users{car(5, {30, 0}, M_PI / 2, 0.0)};
  core::LidarWorld world;
  addRoadUsers(world, users);
  truth::LaneGridTruth t;
  // Just stopped (the first frame of a sequence, or no time at all): it does not block yet (1 s to stand still).
  EXPECT_TRUE(t.compute(s.map, s.aoi, sensorAt({80, 0}), world, users, 0).objects[0].blocks.empty());
  EXPECT_TRUE(t.compute(s.map, s.aoi, sensorAt({80, 0}), world, users, 900'000'000).objects[0].blocks.empty());
  const truth::TruthGrid g = t.compute(s.map, s.aoi, sensorAt({80, 0}), world, users, 1'000'000'000);
  ASSERT_TRUE(g.objects[0].known);
  EXPECT_NEAR(g.objects[0].visible_outline, 4.5, 0.05);  // its east side
  EXPECT_EQ(g.objects[0].lane, 20);
  ASSERT_EQ(g.objects[0].blocks.size(), 1u);
  EXPECT_EQ(g.objects[0].blocks[0], 10);
  for (int x = 0; x < 29; ++x) {
    EXPECT_EQ(cell(g, 10, x).state, truth::TruthState::Protected) << x;
    EXPECT_EQ(cell(g, 10, x).cause_object, 5);
    if (x < 22) {
      EXPECT_EQ(cell(g, 10, x).base, truth::TruthState::Unknown) << x;
    } else if (x > 22) {
      EXPECT_EQ(cell(g, 10, x).base, truth::TruthState::Hidden) << x;
    }
  }
  EXPECT_EQ(cell(g, 10, 29).state, truth::TruthState::Occupied);
  EXPECT_EQ(cell(g, 10, 30).state, truth::TruthState::Occupied);
  for (int x = 32; x < 57; ++x) EXPECT_EQ(cell(g, 10, x).state, truth::TruthState::Free) << x;
  // Without the car, no protection: the far cells are Unknown.
  const truth::TruthGrid g0 = t.compute(s.map, s.aoi, sensorAt({80, 0}), core::LidarWorld(), {});
  EXPECT_EQ(cell(g0, 10, 5).state, truth::TruthState::Unknown);
  // Time running backwards restarts the count.
  EXPECT_TRUE(t.compute(s.map, s.aoi, sensorAt({80, 0}), world, users, 500'000'000).objects[0].blocks.empty());
}

TEST(LaneGridTruth, OnlyARoadUserThatClosesTheLaneBlocksIt) {
  // The scene above. A car crossing at 5 m/s blocks nothing; a stopped one whose front covers 0.3 m, 1.5 m or
  // 2.4 m of the 3.5 m lane leaves 3.2, 2.0 or 1.1 m open (>= 1 m: a two-wheeler passes); covering 2.6 m (0.9 m
  // open) it blocks; along the lane (a car entering it) it never does.
  Scene s = scene({{straight(10, {0, 0}, {100, 0}), {1, core::InteractionType::Merging}},
                   {straight(20, {30, -50}, {30, 50}), {2, core::InteractionType::Crossing}}});
  auto blocksAfterTwoSeconds = [&](const core::TrackedObject& user) {
    core::LidarWorld world;
    addRoadUsers(world, {user});
    truth::LaneGridTruth t;
    t.compute(s.map, s.aoi, sensorAt({80, 0}), world, {user}, 0);
    return !t.compute(s.map, s.aoi, sensorAt({80, 0}), world, {user}, 2'000'000'000).objects[0].blocks.empty();
  };
  EXPECT_FALSE(blocksAfterTwoSeconds(car(5, {30, 0}, M_PI / 2, 5.0)));
  for (const double covered : {0.3, 1.5, 2.4}) {
    EXPECT_FALSE(blocksAfterTwoSeconds(car(5, {30, -1.75 + covered - 2.25}, M_PI / 2, 0.0))) << covered;
  }
  EXPECT_TRUE(blocksAfterTwoSeconds(car(5, {30, -1.75 + 2.6 - 2.25}, M_PI / 2, 0.0)));
  EXPECT_FALSE(blocksAfterTwoSeconds(car(5, {30.5, -0.2}, 0.25, 0.0))) << "on the lane itself";
  // Two stopped cars queueing on B, the gap between them centred on A: each alone leaves 1.75 m + half the gap
  // open; 0.3 m apart they close A together (both block), 1.2 m apart a two-wheeler passes between them.
  auto pairBlocks = [&](double gap) {
    const std::vector<core::TrackedObject> users{car(5, {30, -gap / 2 - 2.25}, M_PI / 2, 0.0),
                                                 car(6, {30, gap / 2 + 2.25}, M_PI / 2, 0.0)};
    core::LidarWorld world;
    addRoadUsers(world, users);
    truth::LaneGridTruth t;
    t.compute(s.map, s.aoi, sensorAt({80, 0}), world, users, 0);
    const truth::TruthGrid g = t.compute(s.map, s.aoi, sensorAt({80, 0}), world, users, 2'000'000'000);
    EXPECT_TRUE(g.objects[0].known && g.objects[1].known);
    return static_cast<int>(!g.objects[0].blocks.empty()) + static_cast<int>(!g.objects[1].blocks.empty());
  };
  EXPECT_EQ(pairBlocks(0.3), 2);
  EXPECT_EQ(pairBlocks(1.2), 0);
  EXPECT_FALSE(blocksAfterTwoSeconds(car(5, {30, -0.15 - 2.25}, M_PI / 2, 0.0))) << "either car alone";
}

TEST(LaneGridTruth, BadArgumentsThrow) {
  auto with = [](auto change) {
    truth::TruthParams p;
    change(p);
    return p;
  };
  EXPECT_THROW(truth::LaneGridTruth(with([](auto& p) { p.free_fraction = 0.0; })), core::InvalidArgument);
  EXPECT_THROW(truth::LaneGridTruth(with([](auto& p) { p.deceleration = 1.0; })), core::InvalidArgument);
  EXPECT_THROW(truth::LaneGridTruth(with([](auto& p) { p.min_visible_outline = 0.0; })), core::InvalidArgument);
  EXPECT_THROW(truth::LaneGridTruth(with([](auto& p) { p.lane_match_heading = 4.0; })), core::InvalidArgument);
  EXPECT_THROW(truth::LaneGridTruth(with([](auto& p) { p.occupied_min_area = std::nan(""); })), core::InvalidArgument);
  EXPECT_THROW(truth::farLimit({}, 1.85, 100.0), core::InvalidArgument);
  EXPECT_THROW(truth::farLimit({-0.1}, 0.0, 100.0), core::InvalidArgument);
  EXPECT_THROW(truth::nearLimit({-0.1}, 1.85, -1.0, 0.5), core::InvalidArgument);

  Scene s = scene({{straight(1, {0, 0}, {20, 0}), {1, core::InteractionType::Keeping}}});
  truth::LaneGridTruth t;
  const core::LidarWorld w;
  truth::TruthSensor bad = sensorAt({0, 0});
  bad.elevations_rad.clear();
  EXPECT_THROW(t.compute(s.map, s.aoi, bad, w, {}), core::InvalidArgument);
  bad = sensorAt({0, 0});
  bad.max_range = 0.2;  // below min_range
  EXPECT_THROW(t.compute(s.map, s.aoi, bad, w, {}), core::InvalidArgument);
  bad = sensorAt({std::nan(""), 0});
  EXPECT_THROW(t.compute(s.map, s.aoi, bad, w, {}), core::InvalidArgument);
  bad = sensorAt({0, 0});
  bad.height = -1.0;
  EXPECT_THROW(t.compute(s.map, s.aoi, bad, w, {}), core::InvalidArgument);
  core::AreaOfInterest broken = s.aoi;
  broken.lanes[0].cells[3].polygon[1].x() = std::numeric_limits<double>::infinity();
  EXPECT_THROW(t.compute(s.map, broken, sensorAt({0, 0}), w, {}), core::InvalidArgument);
  std::vector<core::TrackedObject> nan_user{car(1, {5, 0}, 0.0, 0.0)};
  nan_user[0].velocity.x() = std::nan("");
  EXPECT_THROW(t.compute(s.map, s.aoi, sensorAt({0, 0}), w, nan_user), core::InvalidArgument);
  // Still usable after a throw.
  EXPECT_NO_THROW(t.compute(s.map, s.aoi, sensorAt({0, 0}), w, {}));
}

TEST(LaneGridTruth, ALowCarHidesTheRoadOnlySoFarAndACarBehindItIsSeenOverIt) {
  // Sensor 2 m high at x = 0 on the lane. A stopped 1.5 m car at x 10..14.5: the rays over its top meet the ground
  // at the outline scaled by 2 / (2 - 1.5) = 4: its rear face's top edge (x = 10, |y| <= 0.9) at x = 40, |y| <= 3.6,
  // its front face's (x = 14.5) at x = 58. Behind it the lane is hidden up to r_far (57.27 m).
  // A second 1.5 m car at x 30..34.5: the -2 deg beam is at 2 - 14.5 tan 2deg = 1.49 m at the first car's front,
  // below its top: blocked; the -1 deg beam passes over the first car (1.75 m at x = 14.5) and is at
  // 2 - 30 tan 1deg = 1.48 m at the second car's rear face, inside its 0..1.5 m, at a slant of 30 m: the second car
  // is seen over the first one and known.
  Scene s = scene({{straight(1, {0, 0}, {150, 0}), {1, core::InteractionType::Keeping}}});
  const std::vector<core::TrackedObject> users{car(1, {12.25, 0}, 0.0, 0.0), car(2, {32.25, 0}, 0.0, 0.0)};
  core::LidarWorld world;
  addRoadUsers(world, {users[0]});
  truth::LaneGridTruth t;
  // Only the first car as an obstacle: the ground shadow.
  const truth::TruthGrid g = t.compute(s.map, s.aoi, sensorAt({0, 0}), world, {users[0]});
  for (int x = 10; x < 15; ++x) EXPECT_EQ(cell(g, 1, x).state, truth::TruthState::Occupied) << x;
  for (int x = 15; x < 38; ++x) EXPECT_EQ(cell(g, 1, x).state, truth::TruthState::Hidden) << x;
  EXPECT_DOUBLE_EQ(t.visibleArea({{45, -0.5}, {46, -0.5}, {46, 0.5}, {45, 0.5}}), 0.0);
  // Off the lane, at y = 3.5, x = 30: outside the shadow, bounded there by the rays past the rear corners
  // (|y| <= 0.09 x = 2.7): visible.
  EXPECT_NEAR(t.visibleArea({{29.5, 3.3}, {30.5, 3.3}, {30.5, 3.7}, {29.5, 3.7}}), 0.4, 1e-9);
  // A 0.2 m thick, 4 m wide, 1 m high wall across the road at x = 10 hides the ground from 9.9 m to its back face's
  // top image at 10.1 * 2 / (2 - 1) = 20.2 m only.
  Scene s2 = scene({{straight(1, {0, 0}, {150, 0}), {1, core::InteractionType::Keeping}}});
  core::LidarWorld low;
  low.addPrism(core::PrismObstacle::wall({10, -2}, {10, 2}, 0.2, 1.0));
  const truth::TruthGrid g2 = t.compute(s2.map, s2.aoi, sensorAt({0, 0}), low, {});
  for (int x = 11; x < 19; ++x) EXPECT_EQ(cell(g2, 1, x).state, truth::TruthState::Hidden) << x;
  for (int x = 22; x < 56; ++x) EXPECT_EQ(cell(g2, 1, x).state, truth::TruthState::Free) << x;
  // Both cars: the second is seen over the first.
  core::LidarWorld both;
  addRoadUsers(both, users);
  const truth::TruthGrid g3 = t.compute(s.map, s.aoi, sensorAt({0, 0}), both, users);
  EXPECT_TRUE(g3.objects[0].known);
  EXPECT_TRUE(g3.objects[1].known);
  EXPECT_GT(g3.objects[1].visible_outline, 1.0);
  for (int x = 30; x < 35; ++x) EXPECT_EQ(cell(g3, 1, x).state, truth::TruthState::Occupied) << x;
  // Moved to x 20..24.5, the second car is behind the first for every beam that reaches its height there (-2 deg
  // only, at 1.30 m): not known.
  const std::vector<core::TrackedObject> closer{users[0], car(2, {22.25, 0}, 0.0, 0.0)};
  core::LidarWorld both2;
  addRoadUsers(both2, closer);
  const truth::TruthGrid g4 = t.compute(s.map, s.aoi, sensorAt({0, 0}), both2, closer);
  EXPECT_FALSE(g4.objects[1].known);
  for (int x = 20; x < 25; ++x) EXPECT_EQ(cell(g4, 1, x).state, truth::TruthState::Hidden) << x;
}

TEST(LaneGridTruth, AnObstacleAboveTheGroundHidesTheRoadOnlyBeyondWhereTheRaysUnderItLand) {
  // A 4 m wide board across the lane at x = 10 (0.2 m thick), from 1 m to 3 m above the ground, sensor 2 m high:
  // rays under it meet the ground before 9.9 * 2 / (2 - 1) = 19.8 m; beyond, up to r_far, the road is hidden.
  Scene s = scene({{straight(1, {0, 0}, {150, 0}), {1, core::InteractionType::Keeping}}});
  core::LidarWorld world;
  world.addPrism(core::PrismObstacle::wall({10, -2}, {10, 2}, 0.2, 2.0, 1.0));
  truth::LaneGridTruth t;
  const truth::TruthGrid g = t.compute(s.map, s.aoi, sensorAt({0, 0}), world, {});
  for (int x = 2; x < 9; ++x) EXPECT_EQ(cell(g, 1, x).state, truth::TruthState::Free) << x;
  for (int x = 11; x < 19; ++x) EXPECT_EQ(cell(g, 1, x).state, truth::TruthState::Free) << x;
  for (int x = 21; x < 57; ++x) EXPECT_EQ(cell(g, 1, x).state, truth::TruthState::Hidden) << x;
}

TEST(LaneGridTruth, ProtectionStopsAtAPredecessorThatAlsoLeadsIntoTheAoi) {
  // A (x 0..100) is closed at x = 30 by a car standing on B. A's predecessor P (x -40..0) also leads to C, which
  // bends away south from x = 20. P's cells are Protected only while C is not an AOI lane: its traffic could
  // otherwise reach the ego's path round the blocker.
  auto polyline = [](std::vector<Point2> pts) {
    core::LaneBound l;
    l.line = core::Polyline(std::move(pts));
    l.type = "line_thin";
    return l;
  };
  const core::Lane c = core::makeLane(11, polyline({{0, 1.75}, {20, 1.75}, {50, -26.25}}),
                                      polyline({{0, -1.75}, {20, -1.75}, {47.5, -28.75}}));
  for (const bool c_in_aoi : {false, true}) {
    std::vector<std::pair<core::Lane, std::pair<int, core::InteractionType>>> lanes{
        {straight(10, {0, 0}, {100, 0}), {1, core::InteractionType::Merging}},
        {straight(9, {-40, 0}, {0, 0}), {1, core::InteractionType::Merging}},
        {straight(20, {30, -50}, {30, 50}), {2, core::InteractionType::Crossing}}};
    if (c_in_aoi) lanes.push_back({c, {2, core::InteractionType::Crossing}});
    Scene s = scene(lanes);
    if (!c_in_aoi) s.map = core::LaneMap({lanes[0].first, lanes[1].first, lanes[2].first, c}, core::LoadReport{});
    const auto& succ = s.map.relations(9).successors;
    ASSERT_EQ(std::set<core::LaneId>(succ.begin(), succ.end()), (std::set<core::LaneId>{10, 11}))
        << "P leads to A and C";
    const std::vector<core::TrackedObject> users{car(5, {30, 0}, M_PI / 2, 0.0)};
    core::LidarWorld world;
    addRoadUsers(world, users);
    truth::LaneGridTruth t;
    t.compute(s.map, s.aoi, sensorAt({80, 0}), world, users, 0);
    const truth::TruthGrid g = t.compute(s.map, s.aoi, sensorAt({80, 0}), world, users, 2'000'000'000);
    ASSERT_EQ(g.objects[0].blocks, std::vector<core::LaneId>{10}) << c_in_aoi;
    EXPECT_EQ(cell(g, 10, 5).state, truth::TruthState::Protected);
    EXPECT_EQ(cell(g, 9, 20).state, c_in_aoi ? truth::TruthState::Unknown : truth::TruthState::Protected) << c_in_aoi;
  }
}

// ------------------------------------------------------------------------------------------------ the sweep
namespace {
// The sensor of sensorAt() driving along +x at 20 m/s during a 0.1 s sweep, from (0, 0) to (2, 0), spinning
// clockwise from the seam behind it (the simulator's convention): the beam's world azimuth is
// theta(t) = pi - 2 pi t / 0.1, so it points to the right (-y) at t = 0.075 s, from x = 1.5.
truth::TruthSensor sweepingSensor() {
  truth::TruthSensor s = sensorAt({0, 0});
  s.sweep_period_s = 0.1;
  s.start_azimuth_rad = M_PI;
  s.clockwise = true;
  for (int j = 0; j <= 10; ++j) s.sweep.push_back({0.01 * j, Point2(0.2 * j, 0.0), 0.0});
  return s;
}
}  // namespace

TEST(LaneGridTruth, TheObserverFollowsTheSweep) {
  // A 3 m high wall (endless shadow: H = 2 m) along y = -5 (0.2 m thick), from x = -50 to its end at x = 1, and a
  // lane along y = -20 (cells x in [k, k + 1] at index k + 50, y in [-21.75, -18.25]). The shadow's edge is the ray
  // from the sensor past the wall's end. From the start pose (0, 0) it meets the lane's near edge at
  // x = 18.25 / 4.9 = 3.72: cells x in [0, 3] are hidden whole. The beam sweeps the lane there at t = 0.0766 s
  // (theta = atan2(-5.1, 1 - 20 t)), from x = 1.53: the edge is then at 1.53 - 0.53 * 18.25 / 5.1 = -0.37 (near
  // edge) .. -0.74 (far edge), so cells x in [0, 3] are seen during the sweep: Free. Cell x in [-1, 0] is 44.5 %
  // in that shadow (Hidden), although the sensor's pose at the END of the sweep, (2, 0), sees it whole (edge at
  // -1.58 .. -2.26): the beam pointed there earlier, from x = 1.53, not from (2, 0). Cell x in [-3, -2] needs a
  // sensor at x >= 2.23 at that azimuth, a pose the sweep never had: Hidden, though a sensor at (2.5, 0) sees it.
  Scene s = scene({{straight(1, {-50, -20}, {50, -20}), {1, core::InteractionType::Keeping}}});
  core::LidarWorld world;
  world.addPrism(core::PrismObstacle::wall({-50, -5}, {1, -5}, 0.2, 3.0));
  truth::LaneGridTruth t;
  const truth::TruthGrid still = t.compute(s.map, s.aoi, sensorAt({0, 0}), world, {});
  for (int x = 0; x < 3; ++x) {
    EXPECT_EQ(cell(still, 1, x + 50).state, truth::TruthState::Hidden) << x;
    EXPECT_NEAR(cell(still, 1, x + 50).hidden, 1.0, 1e-6) << x;
  }
  const truth::TruthGrid end = t.compute(s.map, s.aoi, sensorAt({2, 0}), world, {});
  EXPECT_EQ(cell(end, 1, 49).state, truth::TruthState::Free);
  const truth::TruthGrid beyond = t.compute(s.map, s.aoi, sensorAt({2.5, 0}), world, {});
  EXPECT_EQ(cell(beyond, 1, 47).state, truth::TruthState::Free);

  const truth::TruthGrid swept = t.compute(s.map, s.aoi, sweepingSensor(), world, {});
  for (int x = 0; x < 3; ++x) {
    EXPECT_EQ(cell(swept, 1, x + 50).state, truth::TruthState::Free) << x;
    EXPECT_NEAR(cell(swept, 1, x + 50).free, 1.0, 1e-3) << x;
  }
  EXPECT_EQ(cell(swept, 1, 49).state, truth::TruthState::Hidden);
  // The sector of that azimuth (theta in [-100, -95] deg) is seen from its middle time, x = 1.542 instead of 1.533:
  // within the bound v T / (2 N) = 1.4 cm, which moves the edge on the lane by up to 1.4 cm x (20 / 5 - 1) = 4.6 cm
  // (0.046 of the cell).
  EXPECT_NEAR(cell(swept, 1, 49).hidden, 0.445, 0.046);
  EXPECT_EQ(cell(swept, 1, 47).state, truth::TruthState::Hidden);
  EXPECT_NEAR(cell(swept, 1, 47).hidden, 1.0, 1e-6);
  // Past the wall's end the ground is seen whole (the sectors' union leaves no sliver between them), behind the
  // wall's middle it stays hidden.
  for (int i : {55, 60, 75, 90}) EXPECT_NEAR(cell(swept, 1, i).free, 1.0, 1e-6) << i;
  for (int i : {10, 30, 45}) EXPECT_NEAR(cell(swept, 1, i).hidden, 1.0, 1e-6) << i;
  // The field of view moved with the sensor: the far limit ahead (r_far = 57.27 m about x = 0 .. 2) reaches
  // sqrt(57.27^2 - 20^2) = 53.7 m from x = 0 along the lane's centre; seen from x about 1.5 when the beam points
  // there (theta = -20 deg, t = 0.0556 s, x = 1.11): to x = 54.8.
  EXPECT_GT(t.fieldOfViewArea({{54.0, -20.1}, {54.5, -20.1}, {54.5, -19.9}, {54.0, -19.9}}), 0.099);
  EXPECT_LT(still.r_far, 57.3);
}

TEST(LaneGridTruth, ARoadUserSeenOnlyLaterInTheSweepIsKnown) {
  // The wall of the test above and a parked car (4.5 x 1.8 m, 1.5 m high) centred at (1.5, -20): its near face
  // (y = -19.1, x in [-0.75, 3.75]) lies in the start pose's shadow (edge at x = 19.1 / 4.9 = 3.9) and its end face
  // turns away from (0, 0): unknown to a still observer. During the sweep the beam reaches it from x = 1.53 (edge at
  // -0.46; both end faces turn away from there): 4.2 m of the near face are seen, and the car is known, its cells
  // Occupied.
  Scene s = scene({{straight(1, {-50, -20}, {50, -20}), {1, core::InteractionType::Keeping}}});
  const std::vector<core::TrackedObject> users{car(1, {1.5, -20}, 0.0, 0.0)};
  core::LidarWorld world;
  world.addPrism(core::PrismObstacle::wall({-50, -5}, {1, -5}, 0.2, 3.0));
  addRoadUsers(world, users);
  truth::LaneGridTruth t;
  const truth::TruthGrid still = t.compute(s.map, s.aoi, sensorAt({0, 0}), world, users);
  EXPECT_FALSE(still.objects[0].known);
  EXPECT_NE(cell(still, 1, 51).state, truth::TruthState::Occupied);
  const truth::TruthGrid swept = t.compute(s.map, s.aoi, sweepingSensor(), world, users);
  EXPECT_TRUE(swept.objects[0].known);
  EXPECT_NEAR(swept.objects[0].visible_outline, 4.21, 0.1);
  EXPECT_EQ(cell(swept, 1, 51).state, truth::TruthState::Occupied);
}

TEST(LaneGridTruth, ABadSweepThrows) {
  Scene s = scene({{straight(1, {0, 0}, {50, 0}), {1, core::InteractionType::Keeping}}});
  truth::LaneGridTruth t;
  truth::TruthSensor bad = sweepingSensor();
  std::swap(bad.sweep[3], bad.sweep[4]);
  EXPECT_THROW(t.compute(s.map, s.aoi, bad, core::LidarWorld(), {}), core::InvalidArgument);
  bad = sweepingSensor();
  bad.sweep_period_s = 0.0;
  EXPECT_THROW(t.compute(s.map, s.aoi, bad, core::LidarWorld(), {}), core::InvalidArgument);
  bad = sweepingSensor();
  bad.sweep[2].position.x() = std::nan("");
  EXPECT_THROW(t.compute(s.map, s.aoi, bad, core::LidarWorld(), {}), core::InvalidArgument);
  truth::TruthParams p;
  p.sweep_sectors = 2;
  EXPECT_THROW(truth::LaneGridTruth{p}, core::InvalidArgument);
}

TEST(LaneGridTruth, ATurningSensorLeavesTheSeamWedgeUnswept) {
  // A sensor standing at the origin but turning left at 1 rad/s while its head spins clockwise from behind
  // (theta(t) = yaw(t) + pi - 2 pi t / 0.1): in the world the head turns 2 pi - 0.1 rad in one sweep, and the wedge
  // between the first column's azimuth (180 deg) and the last one's (180 deg + 0.1 rad = 185.7 deg) is never swept.
  Scene s = scene({{straight(1, {-60, 0}, {60, 0}), {1, core::InteractionType::Keeping}}});
  truth::TruthSensor turning = sensorAt({0, 0});
  for (int j = 0; j <= 10; ++j) turning.sweep.push_back({0.01 * j, Point2(0, 0), 0.1 * j * 0.1});
  truth::LaneGridTruth t;
  t.compute(s.map, s.aoi, turning, core::LidarWorld(), {});
  const core::Ring2 swept{{-30.2, 1.4}, {-29.8, 1.4}, {-29.8, 1.6}, {-30.2, 1.6}};        // 177.1 deg
  const core::Ring2 unswept{{-30.2, -1.6}, {-29.8, -1.6}, {-29.8, -1.4}, {-30.2, -1.4}};  // 182.9 deg
  EXPECT_NEAR(t.fieldOfViewArea(swept), 0.08, 1e-6);
  EXPECT_NEAR(t.fieldOfViewArea(unswept), 0.0, 1e-9);
  // Standing still and not turning, the same spot is seen.
  t.compute(s.map, s.aoi, sensorAt({0, 0}), core::LidarWorld(), {});
  EXPECT_NEAR(t.fieldOfViewArea(unswept), 0.08, 1e-6);
}

// ------------------------------------------------------------------------------------------------ sweep = still
namespace {
// A sensor that does not move during the sweep: its 11 poses all at p, yaw.
truth::TruthSensor stillSweep(truth::TruthSensor s, double start_azimuth, bool clockwise) {
  s.sweep_period_s = 0.1;
  s.start_azimuth_rad = start_azimuth;
  s.clockwise = clockwise;
  s.sweep.clear();
  for (int j = 0; j <= 10; ++j) s.sweep.push_back({0.01 * j, s.position, s.yaw});
  return s;
}

// Every cell's fractions of two truths agree to tol.
void expectSameCells(const truth::TruthGrid& a, const truth::TruthGrid& b, double tol, const std::string& what) {
  ASSERT_EQ(a.lanes.size(), b.lanes.size());
  int bad = 0;
  for (std::size_t l = 0; l < a.lanes.size(); ++l) {
    ASSERT_EQ(a.lanes[l].cells.size(), b.lanes[l].cells.size());
    for (std::size_t c = 0; c < a.lanes[l].cells.size(); ++c) {
      const truth::TruthCell &x = a.lanes[l].cells[c], &y = b.lanes[l].cells[c];
      const double d = std::max({std::abs(x.free - y.free), std::abs(x.hidden - y.hidden),
                                 std::abs(x.out_of_view - y.out_of_view), std::abs(x.occupied - y.occupied)});
      if ((d > tol || x.state != y.state) && ++bad <= 5) {
        ADD_FAILURE() << what << ": lane " << a.lanes[l].lane << " cell " << x.index << ": free " << x.free << " / "
                      << y.free << ", hidden " << x.hidden << " / " << y.hidden << ", out of view " << x.out_of_view
                      << " / " << y.out_of_view << ", state " << truth::toString(x.state) << " / "
                      << truth::toString(y.state);
      }
    }
  }
  EXPECT_EQ(bad, 0) << what << ": cells that differ";
}

// The VLP-32C 1.85 m over the ground standing at (-29, -1.75) on the eastbound lane of urban_crossing, 31 m before
// the crosswalk, five pedestrians on it (their legs, torsos and heads as the simulator builds them, at t = 8 s of
// urban_crossing_pairs_crosswalk, here standing still), the lane it stands on (1 m cells from x = -80) and the
// crosswalk's lane.
struct Crosswalk {
  Scene s;
  core::LidarWorld world;
  truth::TruthSensor sensor;
};
Crosswalk crosswalk() {
  Crosswalk c;
  c.s = scene({{straight(4001, {-80, -1.75}, {20, -1.75}), {1, core::InteractionType::Keeping}},
               {straight(4041, {2, -20}, {2, 20}), {1, core::InteractionType::Crossing}}});
  struct Part {
    double x, y, yaw, l, w, h, z;
  };
  const std::vector<Part> parts{
      {2.130, 1.246, 1.571, 0.15, 0.15, 0.875, 0},       {2.370, 0.954, 1.571, 0.15, 0.15, 0.875, 0},
      {2.250, 1.100, 1.571, 0.24, 0.48, 0.595, 0.875},   {2.250, 1.100, 1.571, 0.18, 0.18, 0.28, 1.47},
      {1.630, 1.246, 1.571, 0.15, 0.15, 0.875, 0},       {1.870, 0.954, 1.571, 0.15, 0.15, 0.875, 0},
      {1.750, 1.100, 1.571, 0.24, 0.48, 0.595, 0.875},   {1.750, 1.100, 1.571, 0.18, 0.18, 0.28, 1.47},
      {1.620, -0.617, -1.571, 0.15, 0.15, 0.875, 0},     {1.380, -0.383, -1.571, 0.15, 0.15, 0.875, 0},
      {1.500, -0.500, -1.571, 0.24, 0.48, 0.595, 0.875}, {1.500, -0.500, -1.571, 0.18, 0.18, 0.28, 1.47},
      {2.120, -0.617, -1.571, 0.15, 0.15, 0.875, 0},     {1.880, -0.383, -1.571, 0.15, 0.15, 0.875, 0},
      {2.000, -0.500, -1.571, 0.24, 0.48, 0.595, 0.875}, {2.000, -0.500, -1.571, 0.18, 0.18, 0.28, 1.47},
      {2.620, -0.617, -1.571, 0.15, 0.15, 0.875, 0},     {2.380, -0.383, -1.571, 0.15, 0.15, 0.875, 0},
      {2.500, -0.500, -1.571, 0.24, 0.48, 0.595, 0.875}, {2.500, -0.500, -1.571, 0.18, 0.18, 0.28, 1.47}};
  for (const Part& p : parts) {
    core::BoxObstacle b;
    b.center_xy = Point2(p.x, p.y);
    b.yaw_rad = p.yaw;
    b.length_m = p.l;
    b.width_m = p.w;
    b.height_m = p.h;
    b.z_bottom_m = p.z;
    b.label = core::PointLabel::kStatic;
    c.world.addBox(b);
  }
  const core::LidarSpec vlp = core::LidarSpec::vlp32c();
  c.sensor.position = Point2(-29.0, -1.75);
  c.sensor.yaw = 0.0;
  c.sensor.height = 1.85;
  c.sensor.elevations_rad = vlp.elevations_rad;
  c.sensor.max_range = vlp.max_range_m;
  c.sensor.min_range = vlp.min_range_m;
  return c;
}
}  // namespace

TEST(LaneGridTruth, AStillSensorsSweepSeesWhatTheStillObserverSeesAtTheCrosswalk) {
  // Issue 14/15: the ego stopped before the crosswalk of urban_crossing_pairs_crosswalk. The sweep observer called
  // lane 4001 0-15 m behind it Hidden (hidden_fraction up to 0.33) where the still observer sees it whole: GEOS's
  // union of the 72 sector wedges, which share their boundary rays, lost 2,200 m^2 of V (and 1,900 of the FOV). A
  // sensor that does not move sees what the still observer sees, in every cell, for every seam and sector count.
  Crosswalk c = crosswalk();
  truth::LaneGridTruth still;
  const truth::TruthGrid ref = still.compute(c.s.map, c.s.aoi, c.sensor, c.world, {});
  EXPECT_NEAR(cell(ref, 4001, 40).free, 1.0, 1e-9);  // x = -40 .. -39, 10 m behind: seen whole
  for (int sectors : {24, 72, 360}) {
    truth::TruthParams p;
    p.sweep_sectors = sectors;
    truth::LaneGridTruth t(p);
    const truth::TruthGrid swept = t.compute(c.s.map, c.s.aoi, stillSweep(c.sensor, M_PI, true), c.world, {});
    expectSameCells(swept, ref, 1e-6, "seam behind, clockwise, " + std::to_string(sectors) + " sectors");
    const core::Ring2 around{{-120, -100}, {100, -100}, {100, 100}, {-120, 100}};
    EXPECT_NEAR(t.visibleArea(around), still.visibleArea(around), 1e-6) << sectors;
    EXPECT_NEAR(t.fieldOfViewArea(around), still.fieldOfViewArea(around), 1e-6) << sectors;
  }
}

TEST(LaneGridTruth, AStillSensorsSweepSeesWhatTheStillObserverSeesForEverySeamAndSpin) {
  // The scenes of the tests above (a wall, a parked car beside and a truck before the lane) seen by a sensor that
  // stands still, turned by 0.7 rad, its seam anywhere, spinning either way, cut into 24, 72 or 360 sectors.
  Scene s = scene({{straight(1, {-50, -20}, {50, -20}), {1, core::InteractionType::Keeping}},
                   {straight(2, {-60, 0}, {60, 0}), {1, core::InteractionType::Keeping}},
                   {straight(3, {10, -50}, {10, 50}), {1, core::InteractionType::Crossing}}});
  const std::vector<core::TrackedObject> users{car(1, {1.5, -20}, 0.0, 0.0), car(2, {25, 0.2}, 0.0, 0.0),
                                               car(3, {-18, 3.5}, 0.3, 0.0, 10.0, 2.5, 3.5)};
  core::LidarWorld world;
  world.addPrism(core::PrismObstacle::wall({-50, -5}, {1, -5}, 0.2, 3.0));
  addRoadUsers(world, users);
  truth::TruthSensor sensor = sensorAt({0.3, -1.2});
  sensor.yaw = 0.7;
  truth::LaneGridTruth still;
  const truth::TruthGrid ref = still.compute(s.map, s.aoi, sensor, world, users);
  for (int sectors : {24, 72, 360}) {
    truth::TruthParams p;
    p.sweep_sectors = sectors;
    truth::LaneGridTruth t(p);
    for (double seam : {M_PI, 0.4, -2.0, 1.5 * M_PI}) {
      for (bool cw : {true, false}) {
        const truth::TruthGrid swept = t.compute(s.map, s.aoi, stillSweep(sensor, seam, cw), world, users);
        expectSameCells(swept, ref, 1e-6,
                        std::to_string(sectors) + " sectors, seam " + std::to_string(seam) + (cw ? " cw" : " ccw"));
        for (std::size_t k = 0; k < users.size(); ++k)
          EXPECT_EQ(swept.objects[k].known, ref.objects[k].known) << sectors << " " << seam << " " << k;
      }
    }
  }
}

TEST(LaneGridTruth, AMovingSensorsSweepHidesNothingNoOccluderShadows) {
  // Driving along +x at 20 m/s, straight or yawing either way at 0.5 rad/s, past a truck 30 m ahead: behind the
  // sensor nothing casts a shadow, so there every point of the field of view is visible (Hidden 0), and the ground
  // swept twice at the seam of a right turn (clockwise spin) counts once.
  Scene s = scene({{straight(1, {-60, 0}, {60, 0}), {1, core::InteractionType::Keeping}},
                   {straight(2, {-60, 3.5}, {60, 3.5}), {2, core::InteractionType::Keeping}}});
  const std::vector<core::TrackedObject> users{car(1, {30, 0}, 0.0, 0.0, 10.0, 2.5, 3.5)};
  core::LidarWorld world;
  addRoadUsers(world, users);
  for (double yaw_rate : {0.0, 0.5, -0.5}) {
    for (int sectors : {24, 72, 360}) {
      truth::TruthParams p;
      p.sweep_sectors = sectors;
      truth::LaneGridTruth t(p);
      truth::TruthSensor moving = sensorAt({0, 0});
      for (int j = 0; j <= 10; ++j) {
        const double tt = 0.01 * j, yaw = yaw_rate * tt;
        // An arc of radius 20 / yaw_rate (a straight line when not turning).
        const Point2 pos = yaw_rate == 0.0
                               ? Point2(20.0 * tt, 0.0)
                               : Point2(20.0 / yaw_rate * std::sin(yaw), 20.0 / yaw_rate * (1.0 - std::cos(yaw)));
        moving.sweep.push_back({tt, pos, yaw});
      }
      const truth::TruthGrid g = t.compute(s.map, s.aoi, moving, world, users);
      const std::string what = "yaw rate " + std::to_string(yaw_rate) + ", " + std::to_string(sectors) + " sectors";
      for (core::LaneId lane : {1, 2}) {
        for (int i = 5; i < 58; ++i) {  // x = -55 .. -2
          EXPECT_LT(cell(g, lane, i).hidden, 1e-9) << what << " lane " << lane << " cell " << i;
          EXPECT_LE(cell(g, lane, i).free + cell(g, lane, i).out_of_view, 1.0 + 1e-9) << what;
        }
      }
      const core::Ring2 behind{{-50, -10}, {-3, -10}, {-3, 10}, {-50, 10}};
      EXPECT_NEAR(t.visibleArea(behind), t.fieldOfViewArea(behind), 1e-6) << what;
      EXPECT_LE(t.fieldOfViewArea(behind), 47.0 * 20.0 + 1e-6) << what;
      // Straight behind (the seam): a 0.4 x 0.2 m patch 30 m back is in the field of view once, however it was swept.
      const core::Ring2 seam{{-30.2, -0.1}, {-29.8, -0.1}, {-29.8, 0.1}, {-30.2, 0.1}};
      EXPECT_LE(t.fieldOfViewArea(seam), 0.08 + 1e-9) << what;
    }
  }
}

TEST(LaneGridTruth, GroundSweptTwiceAtTheSeamCountsOnce) {
  // The mirror of ATurningSensorLeavesTheSeamWedgeUnswept: turning right at 1 rad/s while the head spins clockwise
  // from behind, the head turns 2 pi + 0.1 rad in the world; the wedge from 180 deg to 174.3 deg is swept at the
  // start and again at the end. Its ground is in the field of view once (the sectors' pieces are disjoint).
  Scene s = scene({{straight(1, {-60, 0}, {60, 0}), {1, core::InteractionType::Keeping}}});
  truth::TruthSensor turning = sensorAt({0, 0});
  for (int j = 0; j <= 10; ++j) turning.sweep.push_back({0.01 * j, Point2(0, 0), -0.1 * j * 0.1});
  truth::LaneGridTruth t;
  const truth::TruthGrid g = t.compute(s.map, s.aoi, turning, core::LidarWorld(), {});
  const core::Ring2 twice{{-30.2, 1.4}, {-29.8, 1.4}, {-29.8, 1.6}, {-30.2, 1.6}};  // 177.1 deg
  EXPECT_NEAR(t.fieldOfViewArea(twice), 0.08, 1e-9);
  EXPECT_NEAR(t.visibleArea(twice), 0.08, 1e-9);
  for (int i = 5; i < 55; ++i) {
    EXPECT_NEAR(cell(g, 1, i).free, 1.0, 1e-9) << i;
    EXPECT_NEAR(cell(g, 1, i).free + cell(g, 1, i).hidden + cell(g, 1, i).out_of_view, 1.0, 1e-9) << i;
  }
}

TEST(LaneGridTruth, ProtectedDoesNotDependOnTheSectorCount) {
  // The blocker scene of ABlockerOnASecondaryLaneProtectsThePrimaryLaneUpstream (a car standing across A at x = 30,
  // another parked beside A at x = 55), seen by a VLP-32C 1.85 m high standing at (20, 4) on A's upstream part
  // looking east, and by one driving east at 5 m/s: Protected (and every base state) must not depend on how the
  // sweep is cut. Upstream of the blocker A is seen Free except under the sensor's near disc (2 cells Protected).
  // Before the fix the union of the sectors lost visible ground, which then counted as Hidden, so Protected,
  // upstream of the blocker: 2 / 15 / 17 cells with 24 / 72 / 360 sectors standing still (t_intersection: 72 vs 24
  // sectors differed by 1,255 cells Free -> Protected). Standing still, every sector count gives the still
  // observer's grid. Moving, a sector is seen from a pose at most v T / (2 N) = 1 cm (N = 24) from where its beam
  // fired: a cell may change only where its free share lies within 0.02 of free_fraction (0.9) in one of the cuts.
  Scene s = scene({{straight(10, {0, 0}, {100, 0}), {1, core::InteractionType::Merging}},
                   {straight(20, {30, -50}, {30, 50}), {2, core::InteractionType::Crossing}}});
  const std::vector<core::TrackedObject> users{car(5, {30, 0}, M_PI / 2, 0.0), car(6, {55, -3.5}, 0.0, 0.0)};
  core::LidarWorld world;
  addRoadUsers(world, users);
  const core::LidarSpec vlp = core::LidarSpec::vlp32c();
  truth::TruthSensor still = sensorAt({20, 4});
  still.yaw = 0.0;
  still.height = 1.85;
  still.elevations_rad = vlp.elevations_rad;
  still.max_range = vlp.max_range_m;
  still.min_range = vlp.min_range_m;
  truth::TruthSensor moving = still;
  for (int j = 0; j <= 10; ++j) moving.sweep.push_back({0.01 * j, Point2(20.0 + 0.05 * j, 4.0), 0.0});
  auto run = [&](const truth::TruthSensor& sensor, int sectors) {
    truth::TruthParams p;
    p.sweep_sectors = sectors;
    truth::LaneGridTruth t(p);
    t.compute(s.map, s.aoi, sensor, world, users, 0);
    return t.compute(s.map, s.aoi, sensor, world, users, 1'000'000'000);  // the blocker has stood still 1 s
  };
  auto protectedCells = [](const truth::TruthGrid& g) {
    int n = 0;
    for (const auto& l : g.lanes)
      for (const auto& c : l.cells) n += c.state == truth::TruthState::Protected;
    return n;
  };
  const truth::TruthGrid ref = run(still, 72);  // no sweep poses: the still observer
  ASSERT_EQ(ref.objects[0].blocks.size(), 1u);
  const int protected_still = protectedCells(ref);
  EXPECT_EQ(protected_still, 2);
  std::vector<truth::TruthGrid> cuts;
  for (int sectors : {24, 72, 360}) {
    const truth::TruthGrid g = run(stillSweep(still, M_PI, true), sectors);
    expectSameCells(g, ref, 1e-6, "standing, " + std::to_string(sectors) + " sectors");
    EXPECT_EQ(protectedCells(g), protected_still) << sectors;
    cuts.push_back(run(moving, sectors));
    ASSERT_EQ(cuts.back().objects[0].blocks.size(), 1u) << sectors;
  }
  for (std::size_t k = 1; k < cuts.size(); ++k) {
    for (std::size_t l = 0; l < ref.lanes.size(); ++l) {
      for (std::size_t c = 0; c < ref.lanes[l].cells.size(); ++c) {
        const truth::TruthCell &a = cuts[0].lanes[l].cells[c], &b = cuts[k].lanes[l].cells[c];
        if (a.state == b.state) continue;
        EXPECT_TRUE(std::abs(a.free - 0.9) < 0.02 || std::abs(b.free - 0.9) < 0.02)
            << "moving, cut " << k << ": lane " << ref.lanes[l].lane << " cell " << c << " " << truth::toString(a.state)
            << " (free " << a.free << ") vs " << truth::toString(b.state) << " (free " << b.free << ")";
      }
    }
  }
}

TEST(LaneGridTruth, GroundARoadUserCoversOnlyDuringTheSweepIsNotHiddenByIt) {
  // Issue 15 (beyond_horizon, truck_parked): a car coming towards a still sensor at 20 m/s. The lane along
  // y = -3.5 from x = 0; the car (4.5 x 1.8 m, yaw pi) from x = 18 to 22.5 at the scan start. The beam, turning
  // clockwise from +y (theta(t) = pi / 2 - 2 pi t / 0.1), sweeps its front (azimuth -11 deg) at t = 28 ms, when the
  // front is at x = 17.44: cell 17 (x in [17, 18]) is under the car then over 0.56 x 1.8 m (29 % of its 3.5 m2).
  // At the stamp nothing stood there (whatever did would have stood there still when the car covered it), and the
  // car was behind it: the cell was Free at the grid's stamp, and the stack, whose free space takes the car's points
  // moved to the stamp, says so. Before the fix the truth called it 29 % hidden, so Safety (in the car's 33 m).
  // Going away from the sensor (yaw 0, from x = 13.5 to 18) the car covers x in [18, 18.56] at 28 ms: that ground
  // lay in its own shadow at the stamp too (behind its left side, between the rays through (18, -2.6) and
  // (13.5, -4.4)), and stays Hidden: cell 18's hidden share lies between that shadow's, y in [-5.25, -2.6 x / 18]
  // over x in [18, 19], 2.578 / 3.5 = 0.737, and the shadow of the car where it is at 27 ms, through (18.55, -2.6):
  // 0.759 (before the fix 0.753, the sectors' times; after it 0.747: the sliver of the strip between y = -2.6 and
  // the stamp shadow's edge, 0.02 m2, lay in view at the stamp).
  Scene s = scene({{straight(1, {0, -3.5}, {60, -3.5}), {1, core::InteractionType::Keeping}}});
  truth::LaneGridTruth t;
  auto run = [&](const core::TrackedObject& o) {
    core::LidarWorld world;
    addRoadUsers(world, {o});
    core::LidarWorld moving;
    for (core::BoxObstacle b : world.boxes()) {
      b.velocity_xy = o.velocity;
      moving.addBox(b);
    }
    return t.compute(s.map, s.aoi, stillSweep(sensorAt({0, 0}), M_PI / 2, true), moving, {o});
  };
  const truth::TruthGrid towards = run(car(1, {20.25, -3.5}, M_PI, 20.0));
  ASSERT_TRUE(towards.objects[0].known);
  EXPECT_EQ(cell(towards, 1, 17).state, truth::TruthState::Free);
  // Less the sector's step: the strip is cut at the sector's middle time, 1.4 ms x 20 m/s = 2.8 cm off (0.014).
  EXPECT_NEAR(cell(towards, 1, 17).free, 1.0, 0.015);
  EXPECT_EQ(cell(towards, 1, 18).state, truth::TruthState::Occupied);
  EXPECT_EQ(cell(towards, 1, 10).state, truth::TruthState::Free);  // ahead: seen
  const truth::TruthGrid away = run(car(1, {15.75, -3.5}, 0.0, 20.0));
  ASSERT_TRUE(away.objects[0].known);
  EXPECT_EQ(cell(away, 1, 17).state, truth::TruthState::Occupied);
  EXPECT_GT(cell(away, 1, 18).hidden, 0.737 - 0.005);
  EXPECT_LT(cell(away, 1, 18).hidden, 0.759 + 0.005);
  EXPECT_EQ(cell(away, 1, 18).state, truth::TruthState::Safety);
}
