// Simulator with pedestrians and cyclists (issue 17): the person and bicycle shapes and their LiDAR returns, actors
// on crosswalks (both ways), on waypoints, with a start delay and a stop, the scenario format's checks, the truth
// seeing them, and the shipped vm03 group-crossing scenario (skipped without the shared data).

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "interaction_lane_grid/core/aoi/area_of_interest.hpp"
#include "interaction_lane_grid/core/case_study/map_source.hpp"
#include "interaction_lane_grid/core/common/errors.hpp"
#include "interaction_lane_grid/core/map/routing.hpp"
#include "interaction_lane_grid/core/sim/lidar_world.hpp"
#include "interaction_lane_grid/core/sim/scenario.hpp"
#include "interaction_lane_grid/core/sim/simulator.hpp"
#include "interaction_lane_grid/truth/lane_grid_truth.hpp"

namespace ilg = interaction_lane_grid::core;
namespace truth = interaction_lane_grid::truth;
namespace fs = std::filesystem;
using ilg::ObjectClass;
using ilg::RoadUserShape;

namespace {

std::string scenarioDir() {
#ifdef ILG_SOURCE_DIR
  return std::string(ILG_SOURCE_DIR) + "/scenarios";
#else
  return "scenarios";
#endif
}

const ilg::LaneMap& overtakingMap() {
  static const ilg::LaneMap map = ilg::loadMapSource("builtin:overtaking");
  return map;
}

ilg::Simulator overtaking(const std::string& body) {
  const ilg::Scenario s = ilg::parseScenario("map: builtin:overtaking\n" + body, ".", "vru.yaml");
  return ilg::Simulator(s, overtakingMap());
}

const char* kEgo =
    "duration: 4\n"
    "ego: {route: [2011, 2012], start_station: 80, speed: {profile: stopped}}\n";

void expectConfigError(const std::string& body, const std::string& needle) {
  try {
    overtaking(body);
    ADD_FAILURE() << "no ConfigError for:\n" << body;
  } catch (const ilg::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << "'" << e.what() << "' lacks '" << needle << "'";
  }
}

/// World points of the returns of object @p id in frame @p f, moved back along its true velocity to the scan start
/// (a cyclist at 5 m/s moves 0.5 m during a sweep).
std::vector<Eigen::Vector3d> returnsOf(const ilg::Simulator& sim, const ilg::Frame& f, int32_t id) {
  std::vector<Eigen::Vector3d> out;
  Eigen::Vector2d v = Eigen::Vector2d::Zero();
  for (const auto& o : f.truth)
    if (o.id == id) v = o.velocity;
  const ilg::SensorPoseAtTime pose = sim.sweepPose(f.index);
  for (const ilg::LidarPoint& p : f.points) {
    if (p.object_id == id && p.label == ilg::PointLabel::kRoadUser) {
      Eigen::Vector3d w = pose(p.time) * Eigen::Vector3d(p.x, p.y, p.z);
      w.head<2>() -= static_cast<double>(p.time) * v;
      out.push_back(w);
    }
  }
  return out;
}

/// Extents of points in a box's frame moved back by its velocity to the scan start: along, across, heights.
struct Extents {
  double along_lo = 1e9, along_hi = -1e9, across_lo = 1e9, across_hi = -1e9, z_lo = 1e9, z_hi = -1e9;
};
Extents extentsIn(const std::vector<Eigen::Vector3d>& pts, const ilg::TrackedObject& o) {
  Extents e;
  const Eigen::Vector2d f(std::cos(o.box.yaw), std::sin(o.box.yaw)), l(-f.y(), f.x());
  for (const auto& p : pts) {
    const Eigen::Vector2d d = p.head<2>() - o.box.centre;
    e.along_lo = std::min(e.along_lo, d.dot(f));
    e.along_hi = std::max(e.along_hi, d.dot(f));
    e.across_lo = std::min(e.across_lo, d.dot(l));
    e.across_hi = std::max(e.across_hi, d.dot(l));
    e.z_lo = std::min(e.z_lo, p.z());
    e.z_hi = std::max(e.z_hi, p.z());
  }
  return e;
}

const ilg::TrackedObject* truthOf(const ilg::Frame& f, int32_t id) {
  for (const auto& o : f.truth)
    if (o.id == id) return &o;
  return nullptr;
}

}  // namespace

TEST(VruShapes, PartsLieInsideTheEnvelopeAndReachItsHeight) {
  ilg::BoxObstacle e;
  e.center_xy = {3.0, -2.0};
  e.yaw_rad = 0.7;
  e.z_bottom_m = 0.1;
  e.object_id = 5;
  e.velocity_xy = {1.0, 0.5};
  for (const RoadUserShape shape : {RoadUserShape::kPedestrian, RoadUserShape::kCyclist}) {
    const bool ped = shape == RoadUserShape::kPedestrian;
    e.length_m = ped ? 0.6 : 1.8;
    e.width_m = 0.6;
    e.height_m = ped ? 1.75 : 1.8;
    for (double phase : {0.0, 1.0, 2.5, -1.2}) {
      const auto parts = ilg::roadUserParts(shape, e, phase);
      ASSERT_EQ(parts.size(), ped ? 4u : 9u);
      double top = 0.0, bottom = 1e9, along = 0.0, across = 0.0;
      const ilg::OrientedBox2 env{e.center_xy, e.yaw_rad, e.length_m, e.width_m};
      for (const auto& b : parts) {
        EXPECT_EQ(b.object_id, 5);
        EXPECT_EQ(b.label, ilg::PointLabel::kRoadUser);
        EXPECT_EQ(b.velocity_xy, e.velocity_xy);
        EXPECT_NEAR(b.yaw_rad, e.yaw_rad, 1e-12);
        for (const auto& c : ilg::OrientedBox2{b.center_xy, b.yaw_rad, b.length_m, b.width_m}.corners()) {
          EXPECT_TRUE(env.contains(c, 1e-9)) << "a part sticks out of the envelope";
          const Eigen::Vector2d d = c - e.center_xy;
          along = std::max(along, std::abs(d.dot(Eigen::Vector2d(std::cos(e.yaw_rad), std::sin(e.yaw_rad)))));
          across = std::max(across, std::abs(d.dot(Eigen::Vector2d(-std::sin(e.yaw_rad), std::cos(e.yaw_rad)))));
        }
        top = std::max(top, b.z_bottom_m + b.height_m);
        bottom = std::min(bottom, b.z_bottom_m);
      }
      EXPECT_NEAR(top, 0.1 + e.height_m, 1e-9);
      EXPECT_NEAR(bottom, 0.1, 1e-9);
      if (!ped) {
        EXPECT_NEAR(2.0 * along, 1.8, 1e-9) << "the wheels span the bicycle's length";
        EXPECT_NEAR(2.0 * across, 0.6, 1e-9) << "the handlebar spans its width";
      }
    }
  }
  // A box is itself; bad envelopes throw.
  EXPECT_EQ(ilg::roadUserParts(RoadUserShape::kBox, e).size(), 1u);
  e.height_m = 0.0;
  EXPECT_THROW(ilg::roadUserParts(RoadUserShape::kPedestrian, e), ilg::InvalidArgument);
}

TEST(VruSimulator, PedestrianAndCyclistReturnsLookLikePeopleAndBicycles) {
  // The ego (base_link at x = -20) stopped in the middle lane; a pedestrian crossing the right lane 12 m ahead
  // (waypoints), a cyclist riding along it 22 m ahead (side-on), a car on the left lane.
  const ilg::Simulator sim =
      overtaking(std::string(kEgo) +
                 "actors:\n"
                 "  - {id: 1, type: pedestrian, waypoints: [[-8, -6], [-8, 1]],\n"
                 "     speed: {profile: constant, v: 1.4}}\n"
                 "  - {id: 2, type: cyclist, lanes: [2002], start_station: 0,\n"
                 "     speed: {profile: constant, v: 5.0}}\n"
                 "  - {id: 3, type: car, lanes: [2022], start_station: 10, speed: {profile: stopped}}\n");
  const ilg::Frame f = sim.frame(5);  // t = 0.5 s: the pedestrian at y = -5.3, the cyclist at x = 2.5
  const ilg::TrackedObject* ped = truthOf(f, 1);
  const ilg::TrackedObject* bike = truthOf(f, 2);
  ASSERT_NE(ped, nullptr);
  ASSERT_NE(bike, nullptr);
  EXPECT_EQ(ped->cls, ObjectClass::Pedestrian);
  EXPECT_EQ(bike->cls, ObjectClass::TwoWheeler);
  // True footprints: the pedestrian 0.6 x 0.6 x 1.75 m, the cyclist 1.8 x 0.6 x 1.8 m.
  EXPECT_DOUBLE_EQ(ped->box.length, 0.6);
  EXPECT_DOUBLE_EQ(ped->box.width, 0.6);
  EXPECT_DOUBLE_EQ(ped->height, 1.75);
  EXPECT_DOUBLE_EQ(bike->box.length, 1.8);
  EXPECT_DOUBLE_EQ(bike->box.width, 0.6);
  EXPECT_DOUBLE_EQ(bike->height, 1.8);
  EXPECT_NEAR(ped->box.centre.x(), -8.0, 1e-9);
  EXPECT_NEAR(ped->box.centre.y(), -6.0 + 0.7, 1e-9);
  EXPECT_NEAR(bike->box.centre.x(), 2.5, 1e-6);
  EXPECT_NEAR(bike->box.centre.y(), -3.5, 1e-6);

  const std::vector<Eigen::Vector3d> p = returnsOf(sim, f, 1), b = returnsOf(sim, f, 2);
  ASSERT_GT(p.size(), 30u);
  ASSERT_GT(b.size(), 30u);
  const Extents ep = extentsIn(p, *ped), eb = extentsIn(b, *bike);
  // Heights: a person's returns reach ~1.7 m (the head), not a car's 1.5 m box top nor its flat front.
  EXPECT_GT(ep.z_hi, 1.5);
  EXPECT_LE(ep.z_hi, 1.75 + 0.05);
  EXPECT_LE(ep.along_hi - ep.along_lo, 0.6 + 0.1);
  EXPECT_LE(ep.across_hi - ep.across_lo, 0.6 + 0.1);
  EXPECT_GT(ep.across_hi - ep.across_lo, 0.25) << "the torso and arms: wider than a post";
  EXPECT_GT(eb.z_hi, 1.5);
  EXPECT_LE(eb.z_hi, 1.8 + 0.05);
  EXPECT_GT(eb.along_hi - eb.along_lo, 1.4) << "seen from the side: both wheels";
  EXPECT_LE(eb.along_hi - eb.along_lo, 1.8 + 0.3);
  EXPECT_LE(eb.across_hi - eb.across_lo, 0.6 + 0.1);
  // Not boxes: the person's returns above the legs are wider than between them; the bicycle's between the wheels
  // and under the rider are few (the frame only).
  int legs = 0, torso = 0;
  for (const auto& q : p) {
    const double z = q.z() - ped->z_bottom;
    legs += z < 0.8 ? 1 : 0;
    torso += z > 0.9 && z < 1.45 ? 1 : 0;
  }
  EXPECT_GT(legs, 3);
  EXPECT_GT(torso, legs / 2);
  int low_middle = 0, low_wheels = 0;
  const Eigen::Vector2d fwd(std::cos(bike->box.yaw), std::sin(bike->box.yaw));
  for (const auto& q : b) {
    const double u = (q.head<2>() - bike->box.centre).dot(fwd), z = q.z() - bike->z_bottom;
    if (z > 0.5) continue;
    (std::abs(u) < 0.25 ? low_middle : low_wheels) += 1;
  }
  EXPECT_GT(low_wheels, 4 * low_middle) << "below the frame the bicycle is its wheels, not a wall";
}

TEST(VruSimulator, ActorsFollowTheirPathWithDelayStopAndReverse) {
  const ilg::Simulator sim =
      overtaking(std::string(kEgo) +
                 "actors:\n"
                 "  - {id: 1, type: pedestrian, lanes: [2002], start_station: 10,\n"
                 "     start_delay: 1.0, stops: [{station: 12, wait: 1.5}],\n"
                 "     speed: {profile: constant, v: 2.0}}\n"
                 "  - {id: 2, type: pedestrian, lanes: [2002], reverse: true, start_station: 5,\n"
                 "     speed: {profile: constant, v: 1.0}}\n"
                 "  - {id: 3, type: cyclist, waypoints: [[0, 10], [10, 10], [10, 20]],\n"
                 "     start_station: 2, speed: {profile: constant, v: 4.0}}\n");
  const ilg::Lane& lane = overtakingMap().lane(2002);
  auto at = [&](double t, std::size_t i) { return sim.actorsAt(t)[i]; };
  // 1: stands at station 10 until t = 1, walks 2 m to the stop (t = 2), waits 1.5 s, walks on from t = 3.5.
  EXPECT_NEAR(at(0.5, 0).path_s, 10.0, 1e-9);
  EXPECT_TRUE(at(0.5, 0).waiting);
  EXPECT_EQ(at(0.5, 0).speed, 0.0);
  EXPECT_NEAR(at(1.5, 0).path_s, 11.0, 1e-6);
  EXPECT_NEAR(at(1.5, 0).speed, 2.0, 1e-9);
  EXPECT_NEAR(at(3.0, 0).path_s, 12.0, 1e-6);
  EXPECT_TRUE(at(3.0, 0).waiting);
  EXPECT_NEAR(at(4.0, 0).path_s, 13.0, 1e-6);
  EXPECT_FALSE(at(4.0, 0).waiting);
  EXPECT_EQ(at(4.0, 0).lane, 2002);
  EXPECT_NEAR(at(4.0, 0).lane_s, 13.0, 1e-6);
  EXPECT_LT((at(4.0, 0).box.centre - lane.centerline.pointAt(13.0)).norm(), 1e-6) << "on the centerline";
  EXPECT_FALSE(sim.truthAt(3.0)[0].moving);
  EXPECT_TRUE(sim.truthAt(4.0)[0].moving);
  // 2: against the lane: station 5 from its end, heading west.
  const ilg::ActorState r = at(2.0, 1);
  EXPECT_NEAR(r.lane_s, lane.length() - 7.0, 1e-6);
  EXPECT_LT((r.box.centre - lane.centerline.pointAt(lane.length() - 7.0)).norm(), 1e-6);
  EXPECT_NEAR(std::cos(r.box.yaw), -1.0, 1e-6);
  EXPECT_LT(r.velocity.x(), 0.0);
  // 3: along the waypoints (lane 0), round the corner, then stopped at the end (20 m of path).
  EXPECT_EQ(at(1.0, 2).lane, 0);
  EXPECT_NEAR(at(1.0, 2).box.centre.x(), 6.0, 1e-6);
  EXPECT_NEAR(at(1.0, 2).box.centre.y(), 10.0, 1e-6);
  EXPECT_NEAR(at(3.0, 2).box.centre.x(), 10.0, 1e-6);
  EXPECT_NEAR(at(3.0, 2).box.centre.y(), 14.0, 1e-6);
  EXPECT_TRUE(at(5.0, 2).at_path_end);
  // Every return of every frame lies in its road user's envelope.
  for (std::int64_t k : {std::int64_t{0}, std::int64_t{20}, sim.scanCount() - 1}) {
    const ilg::Frame f = sim.frame(k);
    for (int id : {1, 2, 3}) {
      const ilg::TrackedObject* o = truthOf(f, id);
      ASSERT_NE(o, nullptr);
      for (const auto& q : returnsOf(sim, f, id)) {
        EXPECT_TRUE(o->box.contains(q.head<2>(), 0.1)) << "id " << id << " scan " << k;
        EXPECT_LE(q.z(), o->z_bottom + o->height + 0.05);
      }
    }
  }
}

TEST(VruSimulator, ScenarioErrorsNameTheField) {
  const std::string head = std::string(kEgo) + "actors:\n";
  expectConfigError(head +
                        "  - {type: pedestrian, lanes: [2002], waypoints: [[0, 0], [1, 0]],"
                        " speed: {profile: stopped}}\n",
                    "actors[0].waypoints: give either 'lanes' or 'waypoints', not both");
  expectConfigError(head + "  - {type: pedestrian, speed: {profile: stopped}}\n",
                    "actors[0]: missing required field 'lanes'");
  expectConfigError(head + "  - {type: pedestrian, waypoints: [[0, 0], [0, 0]], speed: {profile: stopped}}\n",
                    "actors[0].waypoints: needs at least two distinct points");
  expectConfigError(head + "  - {type: pedestrian, lanes: [2002, 2003], reverse: true, speed: {profile: stopped}}\n",
                    "actors[0].reverse: reverse needs exactly one lane");
  expectConfigError(head + "  - {type: pedestrian, lanes: [2002], reverse: maybe, speed: {profile: stopped}}\n",
                    "actors[0].reverse: expected true or false");
  expectConfigError(head + "  - {type: pedestrian, lanes: [2002], shape: blob, speed: {profile: stopped}}\n",
                    "actors[0].shape: unknown shape 'blob'");
  expectConfigError(head + "  - {type: unicycle, lanes: [2002], speed: {profile: stopped}}\n",
                    "actors[0].type: unknown road-user type 'unicycle' (allowed: car, truck, two_wheeler, "
                    "pedestrian, cyclist)");
  expectConfigError(head + "  - {type: pedestrian, lanes: [2002], start_delay: -1, speed: {profile: stopped}}\n",
                    "actors[0].start_delay: must be in [0, 600]");
  expectConfigError(head +
                        "  - {type: pedestrian, lanes: [2002], start_station: 5, stops: [{station: 4, wait: 1}],"
                        " speed: {profile: stopped}}\n",
                    "actors[0].stops[0].station: must be after the start station");
  expectConfigError(head +
                        "  - {type: pedestrian, lanes: [2002], stops: [{station: 4, wait: 0}],"
                        " speed: {profile: stopped}}\n",
                    "actors[0].stops[0].wait: must be > 0");
  expectConfigError(head +
                        "  - {type: pedestrian, lanes: [2002], stops: [{station: 4, wait: 1, at: 3}],"
                        " speed: {profile: stopped}}\n",
                    "actors[0].stops[0].at: unknown field");
  expectConfigError(head +
                        "  - {type: pedestrian, lanes: [2002], stops: [{station: 400, wait: 1}],"
                        " speed: {profile: stopped}}\n",
                    "actors[0].stops[0].station: 400");
  expectConfigError(head +
                        "  - {type: pedestrian, waypoints: [[0, 0], [5, 0]], start_station: 9,"
                        " speed: {profile: stopped}}\n",
                    "actors[0].start_station");
  // A shape may be chosen: a pedestrian drawn as one box, as before issue 17.
  const ilg::Simulator boxed = overtaking(head +
                                          "  - {type: pedestrian, lanes: [2002], start_station: 10, shape: box,"
                                          " speed: {profile: stopped}}\n");
  EXPECT_EQ(boxed.worldAt(0.0).boxes().size(), boxed.staticWorld().boxes().size() + 1);
  const ilg::Simulator person = overtaking(head +
                                           "  - {type: pedestrian, lanes: [2002], start_station: 10,"
                                           " speed: {profile: stopped}}\n");
  EXPECT_EQ(person.worldAt(0.0).boxes().size(), person.staticWorld().boxes().size() + 4);
}

TEST(VruSimulator, TheTruthKnowsPedestriansAndCyclistsByTheirTrueFootprints) {
  // The ego stopped in the middle lane; a pedestrian crossing the right lane 10 m ahead, a cyclist riding along the
  // right lane 20 m ahead at 6 m/s: both known (their own boxes do not hide them), their footprints Occupied, the
  // cyclist's Safety area its own (6^2 / (2 x 3) = 6 m), the pedestrian matched to no lane (walking across it).
  const ilg::Simulator sim = overtaking(std::string(kEgo) +
                                        "actors:\n"
                                        "  - {id: 1, type: pedestrian, waypoints: [[-10, -6], [-10, 1]],\n"
                                        "     speed: {profile: constant, v: 1.4}}\n"
                                        "  - {id: 2, type: cyclist, lanes: [2002], start_station: 0,\n"
                                        "     speed: {profile: constant, v: 6.0}}\n");
  const ilg::Frame f = sim.frame(10);  // t = 1 s: the pedestrian at (-10, -4.6), the cyclist at x = 6
  const ilg::LaneMap& map = overtakingMap();
  const auto m = map.matchPose(f.ego.position, f.ego.yaw);
  ASSERT_TRUE(m.has_value());
  const auto route = ilg::planRoute(map, m->lane, 2015, {}, m->s);
  ASSERT_TRUE(route.has_value());
  const ilg::AreaOfInterest aoi = ilg::computeAreaOfInterest(map, *route, f.ego.position, f.ego.yaw, 0.0);
  truth::TruthSensor sensor;
  sensor.position = f.sensor_start.translation().head<2>();
  sensor.yaw = f.ego.yaw;
  sensor.height = f.sensor_start.translation().z();
  sensor.elevations_rad = sim.lidarSpec().elevations_rad;
  sensor.max_range = sim.lidarSpec().max_range_m;
  sensor.min_range = sim.lidarSpec().min_range_m;
  truth::TruthParams bicycles;
  bicycles.two_wheeler_deceleration = -3.0;  // a bicycle's (the default is the vehicles' -6: motorcycles)
  truth::LaneGridTruth t(bicycles);
  const truth::TruthGrid g = t.compute(map, aoi, sensor, f.world, f.truth);
  ASSERT_EQ(g.objects.size(), 2u);
  for (const auto& o : g.objects) EXPECT_TRUE(o.known) << "road user " << o.id << " seen " << o.visible_outline;
  EXPECT_EQ(g.objects[0].lane, 0) << "walking across the lanes";
  EXPECT_EQ(g.objects[1].lane, 2002);
  EXPECT_NEAR(g.objects[1].safety_length, 6.0, 1e-9);
  int ped_cells = 0, bike_cells = 0;
  for (const auto& l : g.lanes) {
    for (const auto& c : l.cells) {
      if (c.state != truth::TruthState::Occupied) continue;
      ped_cells += c.occupying_object == 1 ? 1 : 0;
      bike_cells += c.occupying_object == 2 ? 1 : 0;
    }
  }
  EXPECT_GE(ped_cells, 1);
  EXPECT_LE(ped_cells, 2) << "a 0.6 m footprint, not a car's";
  EXPECT_GE(bike_cells, 2);
  EXPECT_LE(bike_cells, 3) << "1.8 m long";
  // A pedestrian's own parts do not hide it: the truth before issue 17 took the legs for another road user's boxes.
  truth::TruthParams bad;
  bad.pedestrian_deceleration = 0.0;
  EXPECT_THROW(truth::LaneGridTruth{bad}, ilg::InvalidArgument);
}

TEST(VruScenarios, Vm03GroupCrossesTheCrosswalkInFrontOfTheStoppedEgo) {
  const std::string file = scenarioDir() + "/vm03_crosswalk_group.yaml";
  const ilg::Scenario s = ilg::loadScenario(file);
  if (!fs::exists(s.map_source)) {
    GTEST_SKIP() << "the shared vm03 map " << s.map_source << " is absent (../shared/data): scenario not run";
  }
  const ilg::LaneMap map = ilg::loadMapSource(s.map_source);
  const ilg::Simulator sim(s, map);
  ASSERT_EQ(sim.scanCount(), 100);
  const ilg::Lane& crosswalk = map.lane(2292);
  EXPECT_FALSE(crosswalk.vehicle);
  EXPECT_EQ(crosswalk.subtype, ilg::LaneSubtype::Crosswalk);
  // Everyone on 2292 walks along it (within their lateral offset) the way they were sent.
  for (double t : {0.0, 3.0, 6.0, 9.9}) {
    const auto actors = sim.actorsAt(t);
    for (std::size_t i = 0; i < 6; ++i) {
      const ilg::ActorState& a = actors[i];
      EXPECT_EQ(a.lane, 2292);
      const ilg::PolylineProjection pr = crosswalk.centerline.project(a.box.centre);
      EXPECT_LT(std::abs(pr.lateral), 1.2) << "actor " << a.id << " t " << t;
      EXPECT_NEAR(pr.s, a.lane_s, 1e-3);
      const bool reversed = i < 4;
      const double heading = crosswalk.centerline.headingAt(pr.s) + (reversed ? M_PI : 0.0);
      EXPECT_NEAR(std::cos(a.box.yaw - heading), 1.0, 1e-3);
    }
    // The ego stops before the crosswalk: its front 2.9 m... well before y = 514.
    EXPECT_LT(sim.egoAt(t).position.y(), 505.0);
  }
  // Person 7 waits at the kerb of 2291 from t = 0.29 to 3.29 s, then crosses; the cyclist rides 2305.
  EXPECT_TRUE(sim.actorsAt(2.0)[6].waiting);
  EXPECT_FALSE(sim.actorsAt(4.0)[6].waiting);
  EXPECT_EQ(sim.actorsAt(4.0)[6].lane, 2291);
  EXPECT_EQ(sim.actorsAt(4.0)[8].lane, 2305);
  // The group is in view: every person in front of the ego has returns in the scan when it is near the ego's lane,
  // and the truth knows them.
  const ilg::Frame f = sim.frame(60);
  int seen = 0;
  for (int id = 1; id <= 6; ++id) seen += returnsOf(sim, f, id).size() > 10 ? 1 : 0;
  EXPECT_GE(seen, 4) << "of the six people on the crosswalk 28 m ahead (a few may stand behind one another)";
  EXPECT_GT(returnsOf(sim, f, 9).size(), 10u) << "the cyclist";
}

namespace {

/// The truth of frame @p f of a scenario on @p map, with the AOI of the scenario's route at the exact ego pose.
truth::TruthGrid truthGrid(const ilg::Simulator& sim, const ilg::LaneMap& map, const ilg::Frame& f,
                           truth::LaneGridTruth& t) {
  const auto& route_lanes = sim.scenario().ego.route;
  const auto m = map.matchPose(f.ego.position, f.ego.yaw);
  EXPECT_TRUE(m.has_value());
  const auto route = ilg::planRoute(map, f.ego.lane, route_lanes.back(), {}, f.ego.lane_s);
  EXPECT_TRUE(route.has_value());
  const ilg::AreaOfInterest aoi = ilg::computeAreaOfInterest(map, *route, f.ego.position, f.ego.yaw, 0.0);
  truth::TruthSensor sensor;
  sensor.position = f.sensor_start.translation().head<2>();
  sensor.yaw = f.ego.yaw;
  sensor.height = f.sensor_start.translation().z() - f.world.groundHeight(sensor.position.x(), sensor.position.y());
  sensor.elevations_rad = sim.lidarSpec().elevations_rad;
  sensor.max_range = sim.lidarSpec().max_range_m;
  sensor.min_range = sim.lidarSpec().min_range_m;
  return t.compute(map, aoi, sensor, f.world, f.truth);
}

bool known(const truth::TruthGrid& g, int32_t id) {
  for (const auto& o : g.objects)
    if (o.id == id) return o.known;
  return false;
}

}  // namespace

TEST(VruScenarios, Vm03RightHookTheEgoTurnsAcrossTheCyclistBesideIt) {
  const ilg::Scenario s = ilg::loadScenario(scenarioDir() + "/vm03_right_hook.yaml");
  if (!fs::exists(s.map_source)) GTEST_SKIP() << "the shared vm03 map " << s.map_source << " is absent";
  const ilg::LaneMap map = ilg::loadMapSource(s.map_source);
  const ilg::Simulator sim(s, map);
  // When the ego starts its turn (enters 2270), the cyclist rides beside it on its right; 3 s later the ego's
  // path has crossed the cyclist's line.
  double turn = -1.0;
  for (double t = 0.0; t < s.duration_s && turn < 0.0; t += 0.05) {
    if (sim.egoAt(t).lane == 2270) turn = t;
  }
  ASSERT_GT(turn, 0.0);
  const ilg::EgoPose ego = sim.egoAt(turn);
  const ilg::ActorState bike = sim.actorsAt(turn)[0];
  const Eigen::Vector2d d = bike.box.centre - ego.position;
  const Eigen::Vector2d fwd(std::cos(ego.yaw), std::sin(ego.yaw));
  EXPECT_LT(d.norm(), 8.0) << "the cyclist is beside the ego as it turns";
  EXPECT_LT(fwd.x() * d.y() - fwd.y() * d.x(), 0.0) << "on its right";
  EXPECT_GT(sim.egoAt(turn + 3.0).position.x(), sim.actorsAt(turn + 3.0)[0].box.centre.x())
      << "the ego has turned across the cyclist's line";
  truth::LaneGridTruth t;
  const ilg::Frame f = sim.frame(static_cast<std::int64_t>(turn * 10.0));
  EXPECT_TRUE(known(truthGrid(sim, map, f, t), 1)) << "the truth sees the cyclist beside the ego";
}

TEST(VruScenarios, Vm03PedestrianStepsOutFromBehindTheParkedVan) {
  const ilg::Scenario s = ilg::loadScenario(scenarioDir() + "/vm03_van_crosswalk.yaml");
  if (!fs::exists(s.map_source)) GTEST_SKIP() << "the shared vm03 map " << s.map_source << " is absent";
  const ilg::LaneMap map = ilg::loadMapSource(s.map_source);
  const ilg::Simulator sim(s, map);
  truth::LaneGridTruth t;
  // Waiting behind the van: unseen (no return, not known); on the crosswalk in front of the ego: seen.
  const ilg::Frame before = sim.frame(15);
  EXPECT_LT(returnsOf(sim, before, 1).size(), 3u);
  EXPECT_FALSE(known(truthGrid(sim, map, before, t), 1));
  const ilg::Frame after = sim.frame(55);
  EXPECT_GT(returnsOf(sim, after, 1).size(), 10u);
  EXPECT_TRUE(known(truthGrid(sim, map, after, t), 1));
  EXPECT_EQ(sim.actorsAt(5.5)[0].lane, 2295);
}
