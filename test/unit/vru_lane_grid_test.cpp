// Grid characterizer with pedestrians and cyclists (issue 17): their own Safety numbers, never a blocker, their
// footprint occupies the cells it stands on even off the lanes' directions.

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "interaction_lane_grid/core/aoi/area_of_interest.hpp"
#include "interaction_lane_grid/core/case_study/case_study_maps.hpp"
#include "interaction_lane_grid/core/common/errors.hpp"
#include "interaction_lane_grid/core/grid/lane_grid.hpp"
#include "interaction_lane_grid/core/grid/lane_grid_steps.hpp"
#include "interaction_lane_grid/core/map/routing.hpp"
#include "support/visibility_grid.hpp"

namespace core = interaction_lane_grid::core;
namespace detail = core::detail;
namespace test_support = interaction_lane_grid::test_support;
using core::CellState;
using core::ObjectClass;
using core::Point2;

namespace {

struct Case {
  core::LaneMap map;
  core::Route route;
  core::AreaOfInterest aoi;
};

Case makeCase(core::CaseStudy which, double x, double y, double yaw, core::LaneId goal) {
  Case c{core::loadLaneMapFromString(core::caseStudyMapXml(which)), {}, {}};
  const auto m = c.map.matchPose({x, y}, yaw);
  EXPECT_TRUE(m.has_value());
  c.route = *core::planRoute(c.map, m->lane, goal, {}, m->s);
  c.aoi = core::computeAreaOfInterest(c.map, c.route, {x, y}, yaw, 0.0);
  return c;
}

core::TrackedObject roadUser(int id, ObjectClass cls, const Point2& c, double yaw, double speed,
                             double heading_of_motion) {
  core::TrackedObject o;
  o.id = id;
  o.cls = cls;
  const Eigen::Vector3d size = core::defaultSize(cls);
  o.box = core::OrientedBox2{c, yaw, size.x(), size.y()};
  o.height = size.z();
  o.velocity = speed * Eigen::Vector2d(std::cos(heading_of_motion), std::sin(heading_of_motion));
  o.moving = speed > 0.1;
  return o;
}

core::TrackedObject alongLane(int id, ObjectClass cls, const core::LaneMap& m, core::LaneId lane, double s,
                              double speed) {
  const core::Lane& l = m.lane(lane);
  const double h = l.centerline.headingAt(s);
  return roadUser(id, cls, l.centerline.pointAt(s), h, speed, h);
}

/// The overtaking road with everything unknown in a 60 m field of view (so tracked footprints fill the cells).
struct Unseen {
  Case c = makeCase(core::CaseStudy::Overtaking, 0.0, 0.0, 0.0, core::case_study::overtaking::kMiddleLane[4]);
  std::vector<int8_t> data;
  core::GridView g;
  core::Ring2 fov;
  explicit Unseen(int8_t value = -1) : data(1000000, value) {
    g.resolution = 0.2;
    g.width = g.height = 1000;
    g.origin = Point2(-100.0, -100.0);
    g.data = data.data();
    for (int k = 0; k < 360; ++k) fov.emplace_back(60 * std::cos(k * M_PI / 180), 60 * std::sin(k * M_PI / 180));
  }
};

const core::ObjectUse* useOf(const core::LaneGridResult& r, int id) {
  for (const auto& u : r.objects)
    if (u.id == id) return &u;
  return nullptr;
}

}  // namespace

TEST(VruLaneGrid, SafetyAreaUsesTheClassOwnDeceleration) {
  namespace o = core::case_study::overtaking;
  const Unseen s;
  const core::LaneId right = o::kRightLane[1];
  // 1.4 m/s walking at -1.5 m/s^2: 0.653 m; a cyclist at 7 m/s at -3 m/s^2: 8.17 m; a car at 7 m/s at -6: 4.08 m.
  const std::vector<core::TrackedObject> objects = {alongLane(1, ObjectClass::Pedestrian, s.c.map, right, 20.0, 1.4),
                                                    alongLane(2, ObjectClass::TwoWheeler, s.c.map, right, 40.0, 7.0),
                                                    alongLane(3, ObjectClass::Car, s.c.map, right, 55.0, 7.0)};
  core::CharacterizerParams bicycles;
  bicycles.two_wheeler.deceleration = -3.0;  // a bicycle's (the default is the vehicles' -6: motorcycles)
  core::LaneGridCharacterizer ch(bicycles);
  const core::LaneGridResult r = ch.characterize(s.c.map, s.c.aoi, s.g, s.fov, objects);
  ASSERT_NE(useOf(r, 1), nullptr);
  ASSERT_NE(useOf(r, 2), nullptr);
  ASSERT_NE(useOf(r, 3), nullptr);
  EXPECT_NEAR(useOf(r, 1)->safety_length, 1.4 * 1.4 / 3.0, 1e-9);
  EXPECT_NEAR(useOf(r, 2)->safety_length, 49.0 / 6.0, 1e-9);
  EXPECT_NEAR(useOf(r, 3)->safety_length, 49.0 / 12.0, 1e-9);
  // The cyclist's Safety cells run 8.17 m ahead of its front (40 + 1.0 m).
  const core::GridLane* lane = r.find(right);
  ASSERT_NE(lane, nullptr);
  double safety_end = 0.0;
  for (const auto& c : lane->cells) {
    if (c.state == CellState::Safety && c.cause_object == 2) safety_end = std::max(safety_end, c.s_end);
  }
  EXPECT_GE(safety_end, 41.0 + 49.0 / 6.0);
  EXPECT_LT(safety_end, 41.0 + 49.0 / 6.0 + 1.5);

  // Parameters of their own: a slower-stopping pedestrian gets a longer area; the car's stays.
  core::CharacterizerParams p;
  p.pedestrian.deceleration = -0.7;
  core::LaneGridCharacterizer slow(p);
  const core::LaneGridResult r2 = slow.characterize(s.c.map, s.c.aoi, s.g, s.fov, objects);
  EXPECT_NEAR(useOf(r2, 1)->safety_length, 1.4, 1e-9);
  EXPECT_NEAR(useOf(r2, 3)->safety_length, 49.0 / 12.0, 1e-9);
  // With moving_source speed a slow walker (0.4 m/s) moves by the pedestrians' moving speed (0.3), not the cars'.
  p = core::CharacterizerParams();
  p.moving_source = core::MovingSource::Speed;
  core::TrackedObject walker = alongLane(4, ObjectClass::Pedestrian, s.c.map, right, 20.0, 0.4);
  core::TrackedObject crawler = alongLane(5, ObjectClass::Car, s.c.map, right, 50.0, 0.4);
  EXPECT_TRUE(detail::isMoving(walker, p));
  EXPECT_FALSE(detail::isMoving(crawler, p));
}

TEST(VruLaneGrid, APedestrianFasterThanARunnerGetsTheTwoWheelersNumbers) {
  // A cyclist taken for a pedestrian by its size, at 6 m/s: 12 m at the pedestrian's -1.5, 3 m at the two-wheeler's
  // -6; a jogger at 2.9 m/s keeps the pedestrian's.
  namespace o = core::case_study::overtaking;
  const Unseen s;
  const core::LaneId right = o::kRightLane[1];
  const std::vector<core::TrackedObject> objects = {alongLane(1, ObjectClass::Pedestrian, s.c.map, right, 20.0, 6.0),
                                                    alongLane(2, ObjectClass::Pedestrian, s.c.map, right, 50.0, 2.9)};
  core::LaneGridCharacterizer ch{core::CharacterizerParams()};
  const core::LaneGridResult r = ch.characterize(s.c.map, s.c.aoi, s.g, s.fov, objects);
  ASSERT_NE(useOf(r, 1), nullptr);
  ASSERT_NE(useOf(r, 2), nullptr);
  EXPECT_NEAR(useOf(r, 1)->safety_length, 36.0 / 12.0, 1e-9);
  EXPECT_NEAR(useOf(r, 2)->safety_length, 2.9 * 2.9 / 3.0, 1e-9);
  core::CharacterizerParams p;
  p.pedestrian_max_speed = 7.0;  // the bound is a parameter
  core::LaneGridCharacterizer loose(p);
  EXPECT_NEAR(useOf(loose.characterize(s.c.map, s.c.aoi, s.g, s.fov, objects), 1)->safety_length, 12.0, 1e-9);
  p.pedestrian_max_speed = 0.0;
  EXPECT_THROW(core::LaneGridCharacterizer{p}, core::InvalidArgument);
}

TEST(VruLaneGrid, PedestriansAndCyclistsNeverProtect) {
  namespace t = core::case_study::t_intersection;
  Case c = makeCase(core::CaseStudy::TIntersection, 3.5, -22.0, M_PI / 2, t::kEastboundEast);
  const core::Conflict* across = nullptr;
  for (const auto& k : c.map.relations(t::kLeftTurnConnector).conflicts)
    if (k.other == t::kEastboundJunction) across = &k;
  ASSERT_NE(across, nullptr);
  const double s_mid = 0.5 * (across->s_begin + across->s_end);
  const core::Lane& connector = c.map.lane(t::kLeftTurnConnector);
  // Two road users of a car's size stopped across the eastbound lane, as the paper's left-turners (which protect
  // it, the control below): of a vulnerable class they protect nothing, whatever their size.
  auto blockers = [&](ObjectClass cls) {
    std::vector<core::TrackedObject> v;
    for (int k = 0; k < 2; ++k) {
      const double s = k == 0 ? s_mid : std::max(0.5, s_mid - 5.5);
      core::TrackedObject o =
          roadUser(k + 1, cls, connector.centerline.pointAt(s), connector.centerline.headingAt(s), 0.0, 0.0);
      o.box.length = 4.5;
      o.box.width = 1.8;
      v.push_back(o);
    }
    return v;
  };
  const core::OrientedBox2 building{Point2(-27.0, -24.0), 0.0, 26.0, 32.0};
  auto protectedCells = [&](ObjectClass cls) {
    const auto objects = blockers(cls);
    test_support::VisibilityGrid g =
        test_support::visibilityGrid(Point2(3.5, -21.0), 70.0, {objects[0].box, objects[1].box, building});
    core::LaneGridCharacterizer ch;
    core::LaneGridResult r;
    for (int k = 0; k <= 3; ++k) r = ch.characterize(c.map, c.aoi, g.view, g.fov, objects, k * 500'000'000LL);
    int n = 0;
    for (const auto& l : r.lanes)
      for (const auto& cell : l.cells) n += cell.state == CellState::Protected ? 1 : 0;
    for (const auto& u : r.objects) EXPECT_TRUE(u.blocks.empty() || cls == ObjectClass::Car);
    return n;
  };
  EXPECT_GT(protectedCells(ObjectClass::Car), 10) << "the control: cars standing there protect the lane";
  EXPECT_EQ(protectedCells(ObjectClass::Pedestrian), 0);
  EXPECT_EQ(protectedCells(ObjectClass::TwoWheeler), 0);
  // The step itself.
  const core::CharacterizerParams p;
  const detail::MatchedObject m{0, 0.0, false, true};
  EXPECT_FALSE(detail::mayBlock(m, 10.0, c.aoi, p));
  EXPECT_TRUE(detail::isVulnerable(ObjectClass::Pedestrian));
  EXPECT_TRUE(detail::isVulnerable(ObjectClass::TwoWheeler));
  EXPECT_FALSE(detail::isVulnerable(ObjectClass::Car));
  EXPECT_FALSE(detail::isVulnerable(ObjectClass::Unknown));
}

TEST(VruLaneGrid, APedestrianCrossingTheRoadOccupiesItsCells) {
  namespace o = core::case_study::overtaking;
  const Unseen s;
  const core::LaneId right = o::kRightLane[1];
  const Point2 at = s.c.map.lane(right).centerline.pointAt(25.0);
  // Walking north across the lanes (off every lane's direction: matched to none) and standing across one.
  const std::vector<core::TrackedObject> objects = {
      roadUser(1, ObjectClass::Pedestrian, at, M_PI / 2, 1.4, M_PI / 2),
      roadUser(2, ObjectClass::TwoWheeler, at + Point2(15.0, 0.0), M_PI / 2, 0.0, 0.0),
      roadUser(3, ObjectClass::Car, at + Point2(30.0, 0.0), M_PI / 2, 3.0, M_PI / 2)};
  core::LaneGridCharacterizer ch;
  const core::LaneGridResult r = ch.characterize(s.c.map, s.c.aoi, s.g, s.fov, objects);
  const core::GridLane* lane = r.find(right);
  ASSERT_NE(lane, nullptr);
  auto occupiedBy = [&](int id) {
    int n = 0;
    for (const auto& c : lane->cells) n += c.state == CellState::Occupied && c.occupying_object == id ? 1 : 0;
    return n;
  };
  EXPECT_GE(occupiedBy(1), 1) << "the pedestrian's 0.6 m footprint covers one or two 1 m cells";
  EXPECT_LE(occupiedBy(1), 2);
  EXPECT_GE(occupiedBy(2), 1) << "a cyclist standing across the lane";
  EXPECT_LE(occupiedBy(2), 2);
  // A car crossing is matched to no lane: no Safety area, no lane use, but (issue 15: the truth calls every cell a
  // known road user covers Occupied) the seen part of its footprint, here the whole 1.8 m wide box, occupies the
  // unseen cells it crosses.
  EXPECT_GE(occupiedBy(3), 2);
  EXPECT_LE(occupiedBy(3), 3);
  ASSERT_NE(useOf(r, 1), nullptr);
  EXPECT_EQ(useOf(r, 1)->lane, 0) << "used for its footprint, on no lane";
  EXPECT_EQ(useOf(r, 1)->safety_length, 0.0);
  EXPECT_EQ(useOf(r, 3), nullptr);
  // Along the lane too (matched): occupied.
  const core::LaneGridResult r2 =
      ch.characterize(s.c.map, s.c.aoi, s.g, s.fov, {alongLane(4, ObjectClass::Pedestrian, s.c.map, right, 30.0, 1.4)});
  int along = 0;
  for (const auto& c : r2.find(right)->cells) along += c.state == CellState::Occupied && c.occupying_object == 4;
  EXPECT_GE(along, 1);
}

TEST(VruLaneGrid, BadClassParametersThrowNamingThem) {
  core::CharacterizerParams p;
  p.pedestrian.deceleration = 0.0;
  try {
    core::LaneGridCharacterizer ch(p);
    FAIL() << "accepted a zero pedestrian deceleration";
  } catch (const core::InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("pedestrian.deceleration"), std::string::npos) << e.what();
  }
  p = core::CharacterizerParams();
  p.two_wheeler.moving_speed = -1.0;
  try {
    core::LaneGridCharacterizer ch(p);
    FAIL() << "accepted a negative two-wheeler moving speed";
  } catch (const core::InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("two_wheeler.moving_speed"), std::string::npos) << e.what();
  }
  p = core::CharacterizerParams();
  p.two_wheeler.deceleration = std::nan("");
  EXPECT_THROW(core::LaneGridCharacterizer{p}, core::InvalidArgument);
}

TEST(VruLaneGrid, APedestrianOccupiesCellsTheGridCallsFreeACarDoesNot) {
  // The free-space grid sees the ground beside a person (its points are few): the edge of its footprint is free in
  // the grid. Its tracked footprint makes those cells Occupied (as the truth's box does); a car's leaves Free Free.
  namespace o = core::case_study::overtaking;
  const Unseen s(0);  // everything seen free
  const core::LaneId right = o::kRightLane[1];
  const std::vector<core::TrackedObject> objects = {alongLane(1, ObjectClass::Pedestrian, s.c.map, right, 20.0, 1.4),
                                                    alongLane(2, ObjectClass::TwoWheeler, s.c.map, right, 35.0, 5.0),
                                                    alongLane(3, ObjectClass::Car, s.c.map, right, 50.0, 5.0)};
  core::LaneGridCharacterizer ch;
  const core::LaneGridResult r = ch.characterize(s.c.map, s.c.aoi, s.g, s.fov, objects);
  int by[4] = {0, 0, 0, 0};
  for (const auto& c : r.find(right)->cells) {
    if (c.state == CellState::Occupied && c.occupying_object >= 1 && c.occupying_object <= 3) ++by[c.occupying_object];
  }
  EXPECT_GE(by[1], 1);
  EXPECT_LE(by[1], 2);
  EXPECT_GE(by[2], 2);
  EXPECT_LE(by[2], 3);
  EXPECT_EQ(by[3], 0) << "a car's footprint does not overrule the grid's free space";
}

TEST(VruLaneGrid, AHiddenRampGivesAPedestriansWorstCaseArrivalAtItsOwnSpeed) {
  // The urban crossing with the ego 60 m before the crosswalk: everything seen free except the south walkway ramp
  // (behind the parked van of the scenario). The crosswalk walked north (4041) meets the ego's lane 1.5 m after its
  // start (the cycle lane lies between): an unseen pedestrian on the ramp reaches the ego's path after 1.5 m at a
  // jogger's 3 m/s, not at the street's speed limit the crosswalk's lanelet carries (30 km/h, 0.18 s: the figure
  // before issue 17's VRU speeds).
  namespace uc = core::case_study::urban_crossing;
  const core::CaseStudyDemo demo = core::caseStudyDemo(core::CaseStudy::UrbanCrossing);
  const Case c = makeCase(core::CaseStudy::UrbanCrossing, demo.x, demo.y, demo.yaw, demo.goal_lanelet_id);
  ASSERT_NE(c.aoi.find(uc::kCrosswalk), nullptr);
  ASSERT_NE(c.aoi.find(uc::kWalkwaySouth), nullptr);
  std::vector<int8_t> data(1000000, 0);
  core::GridView g;
  g.resolution = 0.2;
  g.width = g.height = 1000;
  g.origin = Point2(-100.0, -100.0);
  g.data = data.data();
  // The ramp (x 0..4, y -9..-5) and a margin around it unknown.
  for (int iy = 0; iy < 1000; ++iy) {
    for (int ix = 0; ix < 1000; ++ix) {
      const double x = -100.0 + 0.2 * (ix + 0.5), y = -100.0 + 0.2 * (iy + 0.5);
      if (x > -0.5 && x < 4.5 && y > -9.5 && y < -5.0) data[static_cast<std::size_t>(iy) * 1000 + ix] = -1;
    }
  }
  core::Ring2 fov;
  for (int k = 0; k < 360; ++k) fov.emplace_back(-59.0 + 80 * std::cos(k * M_PI / 180), 80 * std::sin(k * M_PI / 180));
  auto arrival = [&](double pedestrian_speed) {
    core::CharacterizerParams p;
    p.hidden_space.pedestrian_speed_mps = pedestrian_speed;
    core::LaneGridCharacterizer ch(p);
    const core::LaneGridResult r = ch.characterize(c.map, c.aoi, g, fov, {});
    // The summary of the ramp (the crosswalk's upstream continuation, from the same interaction point): the
    // crosswalk itself is seen free up to the conflict.
    const core::GridLane* x = r.find(uc::kWalkwaySouth);
    EXPECT_NE(x, nullptr);
    return x != nullptr ? x->worst_case_arrival : -1.0;
  };
  const double jogger = arrival(3.0), walker = arrival(1.4);
  EXPECT_NEAR(jogger, 1.5 / 3.0, 0.5 / 3.0) << "1.5 m (within half a 1 m cell) at 3 m/s";
  EXPECT_NEAR(walker / jogger, 3.0 / 1.4, 1e-6) << "at the pedestrian's own speed";
  core::CharacterizerParams bad;
  bad.hidden_space.pedestrian_speed_mps = 0.0;
  EXPECT_THROW(core::LaneGridCharacterizer{bad}, core::InvalidArgument);
}
