#include "interaction_lane_grid/core/sim/simulator.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "interaction_lane_grid/core/case_study/case_study_maps.hpp"
#include "interaction_lane_grid/core/common/errors.hpp"
#include "interaction_lane_grid/core/case_study/map_source.hpp"
#include "interaction_lane_grid/core/sim/scenario.hpp"

namespace ilg = interaction_lane_grid::core;
namespace fs = std::filesystem;
namespace ti = ilg::case_study::t_intersection;

namespace {

std::string scenarioDir() {
#ifdef ILG_SOURCE_DIR
  return std::string(ILG_SOURCE_DIR) + "/scenarios";
#else
  return "scenarios";
#endif
}

/// Builtin maps are generated once per test binary: building the lane graph is the slow part.
const ilg::LaneMap& builtinMap(const std::string& name) {
  static std::map<std::string, ilg::LaneMap> maps;
  auto it = maps.find(name);
  if (it == maps.end()) it = maps.emplace(name, ilg::loadMapSource("builtin:" + name)).first;
  return it->second;
}

/// A scenario on a builtin map from YAML text (the map line is prepended).
ilg::Simulator simulatorFromText(const std::string& map_name, const std::string& body) {
  const ilg::Scenario s = ilg::parseScenario("map: builtin:" + map_name + "\n" + body, ".", "test.yaml");
  return ilg::Simulator(s, builtinMap(map_name));
}

/// Simulator for a shipped scenario file; nullptr-like empty optional when its map file is absent.
struct Loaded {
  ilg::Scenario scenario;
  ilg::LaneMap map;
};

bool loadShipped(const std::string& path, Loaded* out) {
  out->scenario = ilg::loadScenario(path);
  const std::string& src = out->scenario.map_source;
  if (src.rfind("builtin:", 0) == 0) {
    out->map = builtinMap(src.substr(8));
  } else {
    if (!fs::exists(src)) return false;
    out->map = ilg::loadMapSource(src);
  }
  return true;
}

Eigen::Vector3d worldPoint(const ilg::SensorPoseAtTime& pose, const ilg::LidarPoint& p) {
  return pose(p.time) * Eigen::Vector3d(p.x, p.y, p.z);
}

const ilg::TrackedObject* findTruth(const std::vector<ilg::TrackedObject>& truth, std::int32_t id) {
  for (const auto& o : truth) {
    if (o.id == id) return &o;
  }
  return nullptr;
}

/// Every road-user return lies in the truth box of its object id (the box moved with its velocity to the firing time);
/// returns the number of road-user points per id.
std::map<std::int32_t, int> checkRoadUserPoints(const ilg::Simulator& sim, const ilg::Frame& f, double margin) {
  std::map<std::int32_t, int> count;
  const ilg::SensorPoseAtTime pose = sim.sweepPose(f.index);
  for (const ilg::LidarPoint& p : f.points) {
    if (p.label != ilg::PointLabel::kRoadUser) continue;
    const ilg::TrackedObject* o = findTruth(f.truth, p.object_id);
    EXPECT_NE(o, nullptr) << "road-user point with id " << p.object_id << " not in the truth";
    if (o == nullptr) continue;
    const Eigen::Vector3d w = worldPoint(pose, p);
    ilg::OrientedBox2 moved = o->box;
    moved.centre += o->velocity * static_cast<double>(p.time);
    EXPECT_TRUE(moved.contains(w.head<2>(), margin))
        << "point (" << w.transpose() << ") of object " << o->id << " outside its truth box, scan " << f.index;
    EXPECT_GE(w.z(), o->z_bottom - margin);
    EXPECT_LE(w.z(), o->z_bottom + o->height + margin);
    ++count[p.object_id];
  }
  return count;
}

std::vector<std::string> shippedScenarios() {
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(scenarioDir())) {
    if (e.path().extension() == ".yaml") files.push_back(e.path().string());
  }
  std::sort(files.begin(), files.end());
  return files;
}

bool sameBits(const ilg::LidarPoint& a, const ilg::LidarPoint& b) { return std::memcmp(&a, &b, sizeof a) == 0; }

/// Asserts that loading @p body on the T-intersection map throws ConfigError mentioning @p needle.
void expectConfigError(const std::string& body, const std::string& needle, const std::string& map = "t_intersection") {
  try {
    simulatorFromText(map, body);
    ADD_FAILURE() << "no ConfigError for:\n" << body;
  } catch (const ilg::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos)
        << "message '" << e.what() << "' does not name '" << needle << "'";
  }
}

const char* kEgoOk =
    "duration: 2\n"
    "ego: {route: [1004, 1031, 1013], start_station: 3, speed: {profile: constant, v: 2}}\n";

}  // namespace

// ---------------------------------------------------------------- shipped scenarios

TEST(SimulatorScenarios, EveryShippedScenarioLoadsAndSimulatesFirstAndLastFrames) {
  const std::vector<std::string> files = shippedScenarios();
  ASSERT_GE(files.size(), 7u) << "expected the 5 case-study scenarios and 2 ground scenarios in " << scenarioDir();
  for (const std::string& file : files) {
    SCOPED_TRACE(file);
    Loaded l;
    if (!loadShipped(file, &l)) {
      std::cout << "[ SKIPPED  ] " << file << ": map " << l.scenario.map_source << " not found\n";
      continue;
    }
    const ilg::Simulator sim(l.scenario, l.map);
    ASSERT_GT(sim.scanCount(), 0);
    for (std::int64_t k : {std::int64_t{0}, sim.scanCount() - 1}) {
      const ilg::Frame f = sim.frame(k);
      EXPECT_EQ(f.index, k);
      EXPECT_EQ(f.stamp_ns, l.scenario.start_stamp_ns + static_cast<std::int64_t>(std::llround(k * 1e8)));
      EXPECT_GT(f.points.size(), 10000u);
      EXPECT_LE(f.points.size(), sim.lidarSpec().raysPerScan());
      const auto& statics = l.scenario.static_obstacles;
      const auto parked = std::count_if(statics.begin(), statics.end(), [](const ilg::StaticObstacleSpec& o) {
        return o.type == ilg::StaticObstacleSpec::Type::kParkedCar;
      });
      EXPECT_EQ(f.truth.size(), l.scenario.actors.size() + static_cast<std::size_t>(parked));
      for (const ilg::LidarPoint& p : f.points) {
        const double r = std::sqrt(double(p.x) * p.x + double(p.y) * p.y + double(p.z) * p.z);
        ASSERT_LE(r, sim.lidarSpec().max_range_m + 1e-3);
        ASSERT_GE(r, sim.lidarSpec().min_range_m - 1e-3);
        ASSERT_LT(p.ring, sim.lidarSpec().rings());
      }
      checkRoadUserPoints(sim, f, 0.15);
    }
  }
}

TEST(SimulatorScenarios, TIntersectionStoppedCarsStandAcrossTheEastboundLaneAndHideIt) {
  Loaded l;
  ASSERT_TRUE(loadShipped(scenarioDir() + "/t_intersection.yaml", &l));
  const ilg::Simulator sim(l.scenario, l.map);
  EXPECT_EQ(sim.scanCount(), 80);  // 8 s at 10 Hz
  const ilg::Frame f = sim.frame(sim.scanCount() - 1);
  // Both left-turners stand in the connector 1032 where it crosses the eastbound lane 1012, and are stopped: the
  // connector crosses the lane too steeply for two car centres to fit in it, so each car straddles one of its edges
  // and the pair covers it.
  ilg::Point2 pair_middle(0.0, 0.0);
  for (std::int32_t id : {1, 2}) {
    const ilg::TrackedObject* o = findTruth(f.truth, id);
    ASSERT_NE(o, nullptr);
    EXPECT_FALSE(o->moving);
    pair_middle += 0.5 * o->box.centre;
    const auto lanes = l.map.lanesContaining(o->box.centre);
    EXPECT_NE(std::find(lanes.begin(), lanes.end(), ti::kLeftTurnConnector), lanes.end()) << "car " << id;
    int corners_on_eastbound = 0;
    for (const ilg::Point2& c : o->box.corners()) {
      corners_on_eastbound += ilg::pointInRing(l.map.lane(ti::kEastboundJunction).polygon, c) ? 1 : 0;
    }
    EXPECT_GE(corners_on_eastbound, 2) << "car " << id;
  }
  EXPECT_TRUE(ilg::pointInRing(l.map.lane(ti::kEastboundJunction).polygon, pair_middle));
  // The ego waits on the right-turn lane before the give-way line.
  EXPECT_EQ(f.ego.lane, ti::kRightTurnLane);
  EXPECT_NEAR(f.ego.speed, 0.0, 1e-9);
  // Shadow: rays from the sensor to the eastbound lane's centre line behind the cars are stopped by cars 1 and 2.
  const ilg::Lane& east = l.map.lane(ti::kEastboundJunction);
  const Eigen::Vector3d origin = f.sensor_start.translation();
  int hidden = 0;
  int samples = 0;
  for (double s = 0.0; s <= 12.0; s += 0.5, ++samples) {  // the junction's west half, x in [-12, 0]
    const ilg::Point2 q = east.centerline.pointAt(s);
    const Eigen::Vector3d target(q.x(), q.y(), f.world.groundHeight(q.x(), q.y()));
    const Eigen::Vector3d dir = (target - origin).normalized();
    const auto hit = f.world.castRay(origin, dir, (target - origin).norm() - 0.05);
    if (hit && hit->label == ilg::PointLabel::kRoadUser && (hit->object_id == 1 || hit->object_id == 2)) ++hidden;
  }
  EXPECT_GE(hidden, samples / 4) << hidden << " of " << samples << " eastbound centre-line samples hidden";
  // The returns confirm it: both cars are seen, and the eastbound car 3 approaches from the far left.
  const auto counts = checkRoadUserPoints(sim, f, 0.15);
  EXPECT_GT(counts.count(1) ? counts.at(1) : 0, 100);
  EXPECT_GT(counts.count(2) ? counts.at(2) : 0, 20);
  const auto truth0 = sim.truthAt(0.0);  // kept: findTruth points into it
  const ilg::TrackedObject* approaching = findTruth(truth0, 3);
  ASSERT_NE(approaching, nullptr);
  EXPECT_LT(approaching->box.centre.x(), -60.0);
  EXPECT_GT(approaching->velocity.x(), 8.0);
}

// ---------------------------------------------------------------- scan geometry, timing

TEST(Simulator, ScanGeometryOfTheVlp32c) {
  const ilg::Simulator sim = simulatorFromText("t_intersection", kEgoOk);
  EXPECT_EQ(sim.lidarSpec().rings(), 32u);
  const ilg::Frame f = sim.frame(0);
  std::set<int> rings;
  for (const auto& p : f.points) rings.insert(p.ring);
  EXPECT_LT(*rings.rbegin(), 32);
  EXPECT_GE(rings.size(), 15u);  // beams at and above the horizon find nothing within 100 m in an open junction
  // Noise is along the beam: every point keeps its ring's elevation and its column's azimuth grid.
  for (const auto& p : f.points) {
    const double elevation = std::atan2(double(p.z), std::hypot(double(p.x), double(p.y)));
    ASSERT_NEAR(elevation, sim.lidarSpec().elevations_rad[p.ring], 1e-4);
  }
  EXPECT_GT(f.points.size(), 20000u);
  EXPECT_LT(f.points.size(), 57600u);
  EXPECT_EQ(f.stats.rays, 57600u);
  EXPECT_EQ(f.stats.points, f.points.size());
  // Point times span one revolution.
  float t_max = 0.0f;
  for (const auto& p : f.points) t_max = std::max(t_max, p.time);
  EXPECT_GT(t_max, 0.099f);
  EXPECT_LT(t_max, 0.1f);
}

TEST(Simulator, TimingScansAndTf) {
  const ilg::Simulator sim = simulatorFromText(
      "t_intersection",
      "duration: 8\ntf_rate: 100\nstart_stamp: 1000.5\nego: {route: [1004], speed: {profile: stopped}}\n");
  EXPECT_EQ(sim.scanCount(), 80);
  EXPECT_EQ(sim.tfCount(), 801);
  EXPECT_DOUBLE_EQ(sim.scanTime(3), 0.3);
  EXPECT_DOUBLE_EQ(sim.tfTime(5), 0.05);
  EXPECT_EQ(sim.stampAt(0.0), 1000500000000LL);
  EXPECT_EQ(sim.frame(10).stamp_ns, 1001500000000LL);
  EXPECT_THROW(sim.frame(80), ilg::InvalidArgument);
  EXPECT_THROW(sim.frame(-1), ilg::InvalidArgument);
  EXPECT_NE(sim.scanSeed(0), sim.scanSeed(1));
}

// ---------------------------------------------------------------- motion

TEST(SimulatorMotion, EgoFollowsTheRouteAtConstantSpeed) {
  const ilg::Simulator sim = simulatorFromText("t_intersection", kEgoOk);
  const ilg::LaneMap& map = builtinMap("t_intersection");
  const double lengths[] = {map.lane(1004).length(), map.lane(1031).length()};
  for (double t = 0.0; t <= 2.0; t += 0.1) {
    const ilg::EgoPose e = sim.egoAt(t);
    const double u = 3.0 + 2.0 * t;
    EXPECT_NEAR(e.route_s, u, 1e-9);
    EXPECT_NEAR(e.speed, 2.0, 1e-12);
    ASSERT_EQ(e.lane, 1004);
    EXPECT_NEAR(e.lane_s, u, 1e-6);
    const ilg::Point2 expected = map.lane(1004).centerline.pointAt(u);
    EXPECT_NEAR((e.position - expected).norm(), 0.0, 1e-6) << "t " << t;
    EXPECT_NEAR(e.yaw, M_PI / 2, 1e-6);
    EXPECT_NEAR(e.base_in_world.translation().z(), 0.0, 1e-12);
    EXPECT_NEAR(sim.sensorAt(t).translation().z(), 1.85, 1e-9);
    EXPECT_NEAR((sim.sensorAt(t).translation().head<2>() - (expected + ilg::Point2(0.0, 1.0))).norm(), 0.0, 1e-6);
  }
  // Further on (15 s at 2 m/s), the ego is on the connector's centre line, then on the eastbound lane.
  const ilg::Simulator longer = simulatorFromText(
      "t_intersection",
      "duration: 30\nego: {route: [1004, 1031, 1013], start_station: 3, speed: {profile: constant, v: 2}}\n");
  const ilg::EgoPose on_connector = longer.egoAt(10.0);  // u = 23: 8 m into 1031
  EXPECT_EQ(on_connector.lane, 1031);
  EXPECT_NEAR(on_connector.lane_s, 23.0 - lengths[0], 0.05);
  EXPECT_LT(map.lane(1031).centerline.project(on_connector.position).distance, 1e-6);
  EXPECT_NEAR(ilg::wrapAngle(on_connector.yaw - map.lane(1031).centerline.headingAt(on_connector.lane_s)), 0.0, 0.1);
  EXPECT_LT(on_connector.yaw_rate, 0.0);            // turning right: clockwise
  const ilg::EgoPose on_east = longer.egoAt(20.0);  // u = 43
  EXPECT_EQ(on_east.lane, 1013);
  EXPECT_NEAR(on_east.lane_s, 43.0 - lengths[0] - lengths[1], 0.05);
  EXPECT_NEAR(on_east.position.y(), -1.75, 1e-3);
  EXPECT_NEAR(on_east.yaw, 0.0, 1e-6);
}

TEST(SimulatorMotion, LateralOffsetShiftsLeftOfTheDirectionOfTravel) {
  const ilg::Simulator sim = simulatorFromText(
      "overtaking",
      "duration: 2\nego: {route: [2012], start_station: 10, lateral_offset: 0.5, speed: {profile: stopped}}\n");
  EXPECT_NEAR(sim.egoAt(1.0).position.x(), 10.0, 1e-6);
  EXPECT_NEAR(sim.egoAt(1.0).position.y(), 0.5, 1e-6);
}

TEST(SimulatorMotion, BrakingActorsStopAndNeverGoBackwards) {
  const ilg::Simulator sim = simulatorFromText("overtaking",
                                               "duration: 10\n"
                                               "ego: {route: [2011], speed: {profile: stopped}}\n"
                                               "actors:\n"
                                               "  - {type: car, lanes: [2002, 2003], start_station: 5,\n"
                                               "     speed: {profile: braking, v0: 10, deceleration: 4,\n"
                                               "             start_time: 1}}\n"
                                               "  - {type: pedestrian, lanes: [2001], start_station: 90,\n"
                                               "     speed: {profile: constant, v: 1.5}}\n");
  // Braking: 10 m/s for 1 s, then stops after 2.5 s more: total 10 + 12.5 m.
  double last_s = -1.0;
  ilg::Point2 last_p(0.0, 0.0);
  for (double t = 0.0; t <= 10.0; t += 0.05) {
    const ilg::ActorState a = sim.actorsAt(t)[0];
    EXPECT_GE(a.speed, 0.0);
    EXPECT_GE(a.path_s, last_s - 1e-12) << "went backwards at t " << t;
    if (last_s >= 0.0) {
      EXPECT_GE(a.box.centre.x() - last_p.x(), -1e-9);
    }
    const double expected_v = t <= 1.0 ? 10.0 : std::max(0.0, 10.0 - 4.0 * (t - 1.0));
    EXPECT_NEAR(a.speed, expected_v, 1e-9) << "t " << t;
    last_s = a.path_s;
    last_p = a.box.centre;
  }
  EXPECT_NEAR(sim.actorsAt(3.5)[0].path_s, 5.0 + 22.5, 1e-9);
  EXPECT_NEAR(sim.actorsAt(10.0)[0].path_s, 5.0 + 22.5, 1e-9);
  EXPECT_NEAR(sim.actorsAt(10.0)[0].box.centre.x(), 27.5, 1e-6);
  EXPECT_EQ(sim.actorsAt(0.0)[0].lane, 2002);
  // Truth: moving flag, velocity along the lane, stable ids, default class size.
  const auto truth0 = sim.truthAt(0.5);
  ASSERT_EQ(truth0.size(), 2u);
  EXPECT_EQ(truth0[0].id, 1);
  EXPECT_EQ(truth0[1].id, 2);
  EXPECT_TRUE(truth0[0].moving);
  EXPECT_NEAR(truth0[0].velocity.x(), 10.0, 1e-9);
  EXPECT_NEAR(truth0[0].velocity.y(), 0.0, 1e-5);
  EXPECT_DOUBLE_EQ(truth0[0].quality, 1.0);
  EXPECT_DOUBLE_EQ(truth0[0].age, 0.5);
  EXPECT_EQ(truth0[1].cls, ilg::ObjectClass::Pedestrian);
  EXPECT_DOUBLE_EQ(truth0[1].box.length, ilg::defaultSize(ilg::ObjectClass::Pedestrian).x());
  EXPECT_FALSE(sim.truthAt(9.0)[0].moving);
  // The pedestrian runs off the end of its only lane (10 m left at 1.5 m/s) and stops there.
  const ilg::ActorState ped = sim.actorsAt(9.0)[1];
  EXPECT_TRUE(ped.at_path_end);
  EXPECT_DOUBLE_EQ(ped.speed, 0.0);
  EXPECT_NEAR(ped.box.centre.x(), 0.0, 1e-6);
  EXPECT_FALSE(sim.actorsAt(6.0)[1].at_path_end);
}

// A road user starting before its first lane (beyond the map and the sensor's range) drives straight onto it.
TEST(SimulatorMotion, ActorStartingBeforeItsLaneDrivesOntoIt) {
  const ilg::Simulator sim = simulatorFromText("overtaking",
                                               "duration: 8\n"
                                               "ego: {route: [2012], start_station: 50, speed: {profile: stopped}}\n"
                                               "actors:\n"
                                               "  - {type: car, lanes: [2001, 2002], start_station: -120,\n"
                                               "     lateral_offset: 0.5, speed: {profile: constant, v: 20}}\n");
  // x = -100 is the road's start: at t = 0 the car is 120 m before it, at (-220, -3.5 + 0.5).
  const ilg::ActorState a0 = sim.actorsAt(0.0)[0];
  EXPECT_NEAR(a0.box.centre.x(), -220.0, 1e-6);
  EXPECT_NEAR(a0.box.centre.y(), -3.0, 1e-6);
  EXPECT_NEAR(a0.box.yaw, 0.0, 1e-6);
  EXPECT_NEAR(a0.speed, 20.0, 1e-12);
  EXPECT_NEAR(a0.velocity.x(), 20.0, 1e-9);
  EXPECT_DOUBLE_EQ(a0.yaw_rate, 0.0);
  EXPECT_EQ(a0.lane, 2001);
  EXPECT_NEAR(a0.lane_s, -120.0, 1e-6);
  EXPECT_FALSE(a0.at_path_end);
  // In the truth and the LiDAR world from the start (a sensor with a longer range would see it).
  ASSERT_EQ(sim.truthAt(0.0).size(), 1u);
  EXPECT_NEAR(sim.truthAt(0.0)[0].box.centre.x(), -220.0, 1e-6);
  EXPECT_TRUE(
      sim.worldAt(0.0).castRay(Eigen::Vector3d(-300.0, -3.0, 0.7), Eigen::Vector3d(1.0, 0.0, 0.0), 200.0).has_value());
  // Continuous through the lane's start, then on the lanes as usual.
  EXPECT_NEAR(sim.actorsAt(5.999)[0].box.centre.x(), -100.02, 1e-6);
  const ilg::ActorState a7 = sim.actorsAt(7.0)[0];
  EXPECT_NEAR(a7.box.centre.x(), -80.0, 1e-6);
  EXPECT_EQ(a7.lane, 2001);
  EXPECT_NEAR(a7.lane_s, 20.0, 1e-6);
  // 120 m before the map, 170 m from the ego at x = 50: no return from it in the first scan.
  const ilg::Frame f = sim.frame(0);
  for (const auto& p : f.points) EXPECT_NE(p.object_id, 1) << "a return from the car 270 m away";
}

TEST(SimulatorMotion, LaneChangeToANeighbourBlendsOntoIt) {
  const ilg::Simulator sim = simulatorFromText("overtaking",
                                               "duration: 10\n"
                                               "ego: {route: [2011], speed: {profile: stopped}}\n"
                                               "actors:\n"
                                               "  - {type: car, lanes: [2012, 2022, 2023], start_station: 0,\n"
                                               "     lane_change_length: 40, speed: {profile: constant, v: 10}}\n");
  const ilg::LanePath& path = sim.actorPath(0);
  EXPECT_NEAR(path.at(50.0).position.y(), 0.0, 1e-6);   // before the change (starts at x = 60)
  EXPECT_NEAR(path.at(80.0).position.y(), 1.75, 0.05);  // halfway
  EXPECT_NEAR(path.at(101.0).position.y(), 3.5, 1e-6);  // on the left lane
  EXPECT_EQ(path.at(50.0).lane, 2012);
  EXPECT_EQ(path.at(95.0).lane, 2022);
  EXPECT_EQ(path.at(150.0).lane, 2023);
  EXPECT_NEAR(path.at(150.0).lane_s, 50.0, 0.3);  // the blended curve is a little longer than the lane
  for (double u = 0.0; u < 190.0; u += 1.0) EXPECT_LT(std::abs(path.at(u).heading), 0.15);
}

TEST(SimulatorMotion, EgoOnASlopeStandsOnTheGroundAndPitches) {
  Loaded l;
  ASSERT_TRUE(loadShipped(scenarioDir() + "/ground_slope.yaml", &l));
  const ilg::Simulator sim(l.scenario, l.map);
  const ilg::EgoPose e = sim.egoAt(1.0);
  EXPECT_NEAR(e.base_in_world.translation().z(), 0.06 * e.position.x(), 1e-9);
  const Eigen::Vector3d forward = e.base_in_world.linear().col(0);
  EXPECT_NEAR(forward.z() / forward.head<2>().norm(), 0.06, 1e-9);
  // Ground returns lie on the sloped plane.
  const ilg::Frame f = sim.frame(5);
  const ilg::SensorPoseAtTime pose = sim.sweepPose(5);
  int ground = 0;
  for (const auto& p : f.points) {
    if (p.label != ilg::PointLabel::kGround) continue;
    const Eigen::Vector3d w = worldPoint(pose, p);
    ASSERT_NEAR(w.z(), 0.06 * w.x(), 0.12);
    ++ground;
  }
  EXPECT_GT(ground, 10000);
}

// ---------------------------------------------------------------- truth and labels

TEST(SimulatorTruth, LabelsAreConsistentWithTheWorld) {
  for (const char* name : {"overtaking_moving.yaml", "ground_camber_kerbs.yaml", "roundabout.yaml"}) {
    SCOPED_TRACE(name);
    Loaded l;
    ASSERT_TRUE(loadShipped(scenarioDir() + "/" + name, &l));
    const ilg::Simulator sim(l.scenario, l.map);
    std::set<std::int32_t> static_ids;
    for (const auto& o : l.scenario.static_obstacles) {
      if (o.type != ilg::StaticObstacleSpec::Type::kParkedCar) static_ids.insert(o.id);
    }
    for (std::int64_t k : {std::int64_t{0}, sim.scanCount() / 2}) {
      const ilg::Frame f = sim.frame(k);
      const ilg::SensorPoseAtTime pose = sim.sweepPose(k);
      std::map<ilg::PointLabel, int> by_label;
      for (const auto& p : f.points) {
        ++by_label[p.label];
        const Eigen::Vector3d w = worldPoint(pose, p);
        switch (p.label) {
          case ilg::PointLabel::kGround:
            ASSERT_EQ(p.object_id, -1);
            // On the surface, or on a kerb face (between the road and the sidewalk heights).
            ASSERT_NEAR(w.z(), f.world.groundHeight(w.x(), w.y()), 0.2);
            break;
          case ilg::PointLabel::kStatic:
            ASSERT_TRUE(static_ids.count(p.object_id)) << p.object_id;
            break;
          case ilg::PointLabel::kRoadUser:
            ASSERT_NE(findTruth(f.truth, p.object_id), nullptr);
            break;
          case ilg::PointLabel::kNone:
            ADD_FAILURE() << "dense scan with a miss";
            break;
        }
      }
      EXPECT_GT(by_label[ilg::PointLabel::kGround], 10000);
      EXPECT_GT(by_label[ilg::PointLabel::kRoadUser], 50);
      const auto counts = checkRoadUserPoints(sim, f, 0.15);
      EXPECT_GE(counts.size(), 1u);
      if (!static_ids.empty()) {
        EXPECT_GT(by_label[ilg::PointLabel::kStatic], 100);
      }
    }
  }
}

TEST(SimulatorTruth, MovingBoxesContainTheirPointsDuringTheSweep) {
  // A fast car crossing right in front of the sensor: 20 m/s moves it 2 m during the sweep.
  const ilg::Simulator sim = simulatorFromText("overtaking",
                                               "duration: 2\n"
                                               "sensor: {range_noise_sigma: 0}\n"
                                               "ego: {route: [2012], start_station: 20,\n"
                                               "      speed: {profile: constant, v: 10}}\n"
                                               "actors:\n"
                                               "  - {type: car, lanes: [2002], start_station: 20,\n"
                                               "     speed: {profile: constant, v: 20}}\n"
                                               "  - {type: truck, lanes: [2022], start_station: 40,\n"
                                               "     speed: {profile: stopped}}\n");
  const ilg::Frame f = sim.frame(3);
  const auto counts = checkRoadUserPoints(sim, f, 0.02);
  EXPECT_GT(counts.at(1), 200);
  EXPECT_GT(counts.at(2), 200);
  // The static box at the scan start does not contain them all: the motion matters.
  int outside_static = 0;
  const ilg::SensorPoseAtTime pose = sim.sweepPose(3);
  for (const auto& p : f.points) {
    if (p.object_id != 1) continue;
    if (!f.truth[0].box.contains(worldPoint(pose, p).head<2>(), 0.02)) ++outside_static;
  }
  EXPECT_GT(outside_static, 10);
}

TEST(SimulatorTruth, ParkedCarsAreRoadUsersInTheTruth) {
  const ilg::Simulator sim = simulatorFromText("overtaking",
                                               "duration: 1\n"
                                               "ego: {route: [2012], start_station: 10, speed: {profile: stopped}}\n"
                                               "static_obstacles:\n"
                                               "  - {type: parked_car, id: 77, lane: 2002, station: 20,\n"
                                               "     lateral_offset: -1}\n"
                                               "  - {type: wall, from: [0, 8], to: [50, 8], height: 2}\n");
  const auto truth = sim.truthAt(0.0);
  ASSERT_EQ(truth.size(), 1u);
  EXPECT_EQ(truth[0].id, 77);
  EXPECT_EQ(truth[0].cls, ilg::ObjectClass::Car);
  EXPECT_FALSE(truth[0].moving);
  EXPECT_NEAR(truth[0].box.centre.x(), 20.0, 1e-6);
  EXPECT_NEAR(truth[0].box.centre.y(), -4.5, 1e-6);
  const ilg::Frame f = sim.frame(0);
  EXPECT_GT(checkRoadUserPoints(sim, f, 0.15).at(77), 100);
  EXPECT_EQ(sim.staticWorld().prisms().size(), 1u);
  EXPECT_EQ(sim.staticWorld().prisms()[0].object_id, 1002);  // default static id: 1001 + index
}

// ---------------------------------------------------------------- determinism

TEST(SimulatorDeterminism, FramesDependOnlyOnSeedAndIndex) {
  Loaded l;
  ASSERT_TRUE(loadShipped(scenarioDir() + "/t_intersection.yaml", &l));
  l.scenario.sensor.spec.dropout_probability = 0.05;  // exercise every random draw
  const ilg::Simulator a(l.scenario, l.map);
  const ilg::Simulator b(l.scenario, l.map);
  const std::int64_t k = 6;
  const ilg::Frame alone = a.frame(k);
  const ilg::Frame again = a.frame(k);
  for (std::int64_t i = 0; i < k; ++i) b.frame(i);
  const ilg::Frame after = b.frame(k);
  for (const ilg::Frame* other : {&again, &after}) {
    ASSERT_EQ(alone.points.size(), other->points.size());
    for (std::size_t i = 0; i < alone.points.size(); ++i) ASSERT_TRUE(sameBits(alone.points[i], other->points[i])) << i;
    ASSERT_EQ(alone.truth.size(), other->truth.size());
    for (std::size_t i = 0; i < alone.truth.size(); ++i) {
      EXPECT_EQ(alone.truth[i].box.centre, other->truth[i].box.centre);
    }
    EXPECT_TRUE(alone.ego.base_in_world.isApprox(other->ego.base_in_world, 0.0));
  }
  // Another seed changes the noise.
  l.scenario.seed += 1;
  const ilg::Frame reseeded = ilg::Simulator(l.scenario, l.map).frame(k);
  bool differs = reseeded.points.size() != alone.points.size();
  for (std::size_t i = 0; !differs && i < alone.points.size(); ++i) {
    differs = !sameBits(alone.points[i], reseeded.points[i]);
  }
  EXPECT_TRUE(differs);
}

// ---------------------------------------------------------------- bad input

TEST(ScenarioErrors, LaneProblemsNameTheField) {
  const std::string actors =
      "actors:\n"
      "  - {type: car, lanes: [1032], start_station: 5, speed: {profile: stopped}}\n"
      "  - {type: car, lanes: [1011, 1012], speed: {profile: stopped}}\n";
  expectConfigError(std::string(kEgoOk) + actors + "  - {type: car, lanes: [1011, 9999], speed: {profile: stopped}}\n",
                    "actors[2].lanes[1]: lane 9999 does not exist in map builtin:t_intersection");
  expectConfigError(
      std::string(kEgoOk) + actors + "  - {type: car, lanes: [1004], start_station: 50, speed: {profile: stopped}}\n",
      "actors[2].start_station");
  // A road user may start up to 1000 m before its first lane, not more; the ego starts on its route.
  expectConfigError(
      std::string(kEgoOk) + actors +
          "  - {type: car, lanes: [1004], start_station: -1000.5, speed: {profile: stopped}}\n",
      "actors[2].start_station: station -1000.5 m is off lane 1004 (length 15 m, or at most 1000 m before its start)");
  EXPECT_NO_THROW(simulatorFromText("t_intersection", std::string(kEgoOk) + actors +
                                                          "  - {type: car, lanes: [1004], start_station: -1000, "
                                                          "speed: {profile: stopped}}\n"));
  expectConfigError(
      "map: builtin:t_intersection\nduration: 2\nego: {route: [1004], start_station: -1, speed: "
      "{profile: stopped}}\n",
      "ego.start_station");
  expectConfigError(std::string(kEgoOk) + actors + "  - {type: car, lanes: [1004, 1013], speed: {profile: stopped}}\n",
                    "actors[2].lanes[1]: lane 1013 is neither a successor");
}

TEST(ScenarioErrors, NeighbourStepIsAllowed) {
  EXPECT_NO_THROW(simulatorFromText("t_intersection",
                                    "duration: 2\nego: {route: [1004, 1005, 1032], speed: {profile: stopped}}\n"));
}

TEST(ScenarioErrors, ValuesAndFieldsNameTheField) {
  const std::string ego = kEgoOk;
  expectConfigError(ego + "actors:\n  - {type: car, lanes: [1011], speed: {profile: constant, v: -3}}\n",
                    "actors[0].speed.v: must be in [0, 100] (got -3)");
  expectConfigError("duration: 2\nego: {route: [1004], speed: {profile: braking, v0: -1, deceleration: 1}}\n",
                    "ego.speed.v0");
  expectConfigError("duration: 2\nego: {route: [1004], speed: {profile: braking, v0: 3, deceleration: 0}}\n",
                    "ego.speed.deceleration");
  expectConfigError(
      "duration: 2\nego: {route: [1004], speed: {profile: braking, v0: 3, deceleration: 1, "
      "start_time: -2}}\n",
      "ego.speed.start_time");
  expectConfigError("duration: 2\nego: {route: [1004], speed: {profile: reversing}}\n", "ego.speed.profile");
  expectConfigError(ego + "actors:\n  - {type: bus, lanes: [1011], speed: {profile: stopped}}\n",
                    "actors[0].type: unknown road-user type 'bus'");
  expectConfigError(ego + "actors:\n  - {type: car, speed: {profile: stopped}}\n",
                    "actors[0]: missing required field 'lanes'");
  expectConfigError(ego + "actors:\n  - {type: car, lanes: [1011]}\n", "actors[0]: missing required field 'speed'");
  expectConfigError(ego + "actors:\n  - {lanes: [1011], speed: {profile: stopped}}\n",
                    "actors[0]: missing required field 'type'");
  expectConfigError(ego + "actors:\n  - {type: car, lanes: [1011], speed: {profile: stopped}, colour: red}\n",
                    "actors[0].colour: unknown field");
  expectConfigError(ego + "actors:\n  - {type: car, lanes: [abc], speed: {profile: stopped}}\n",
                    "actors[0].lanes[0]: expected an integer");
  expectConfigError(ego + "actors:\n  - {type: car, lanes: [1011], size: {length: 0}, speed: {profile: stopped}}\n",
                    "actors[0].size.length: must be > 0");
  expectConfigError(ego +
                        "actors:\n  - {id: 3, type: car, lanes: [1011], speed: {profile: stopped}}\n"
                        "  - {id: 3, type: car, lanes: [1021], speed: {profile: stopped}}\n",
                    "actors[1].id: duplicate object id 3");
  expectConfigError("duration: 2\n", "missing required field 'ego'");
  expectConfigError("ego: {route: [1004], speed: {profile: stopped}}\n", "missing required field 'duration'");
  expectConfigError("duration: -1\nego: {route: [1004], speed: {profile: stopped}}\n", "duration: must be > 0");
  expectConfigError("duration: 2\nego: {speed: {profile: stopped}}\n", "ego: missing required field 'route'");
  expectConfigError("duration: 2\nego: {route: [1004], sped: 3, speed: {profile: stopped}}\n", "ego.sped: unknown");
  expectConfigError(ego + "tf_rate: 20\n", "tf_rate: must be in [50, 1000]");
  // Every number has a documented range (scenarios/README.md): out of it, the field is named and nothing is built.
  expectConfigError(ego + "tf_rate: 1e7\n", "tf_rate: must be in [50, 1000]");
  expectConfigError("duration: 1e9\nego: {route: [1004], speed: {profile: stopped}}\n", "duration: must be <= 600");
  expectConfigError(ego + "sensor: {rotation_rate: 1e5}\n", "sensor.rotation_rate: must be in [1, 20]");
  expectConfigError(ego + "sensor: {max_range: 4e8}\n", "sensor.max_range: must be <= 1000");
  expectConfigError(ego + "sensor: {range_noise_sigma: 1e6}\n", "sensor.range_noise_sigma: must be in [0, 10]");
  expectConfigError(ego + "sensor: {mount: {z: 1e12}}\n", "sensor.mount.z: must be in [-20, 20]");
  expectConfigError(ego + "start_stamp: 5e9\n", "start_stamp: must be in [0, ");
  expectConfigError("duration: 2\nego: {route: [1004], lateral_offset: 1e9, speed: {profile: stopped}}\n",
                    "ego.lateral_offset: must be in [-50, 50]");
  expectConfigError("duration: 2\nego: {route: [1004], speed: {profile: constant, v: 1e6}}\n",
                    "ego.speed.v: must be in [0, 100]");
  expectConfigError("duration: 2\nego: {route: [1004], speed: {profile: braking, v0: 5, deceleration: 1e4}}\n",
                    "ego.speed.deceleration: must be <= 20");
  expectConfigError(ego + "actors:\n  - {type: car, lanes: [1011], size: {length: 1e6}, speed: {profile: stopped}}\n",
                    "actors[0].size.length: must be <= 1000");
  expectConfigError(ego +
                        "static_obstacles:\n  - {type: box, position: [1e300, 0], size: {length: 2, width: 2, "
                        "height: 2}}\n",
                    "static_obstacles[0].position[0]: must be in [-1e+07, 1e+07]");
  expectConfigError(ego + "static_obstacles:\n  - {type: wall, from: [0, 0], to: [5, 0], height: 2, z_bottom: 1e9}\n",
                    "static_obstacles[0].z_bottom: must be in");
  expectConfigError(ego + "ground: {z: -1e9}\n", "ground.z: must be in");
  expectConfigError(ego + "seed: -4\n", "seed: expected a non-negative integer");
  expectConfigError(ego + "sensor: {model: ouster}\n", "sensor.model: unknown sensor model 'ouster'");
  expectConfigError(ego + "sensor: {dropout_probability: 1.5}\n", "sensor.dropout_probability");
  expectConfigError(ego + "sensor: {max_range: 0.2}\n", "sensor:");
  expectConfigError(ego + "ground: {type: hilly}\n", "ground.type: unknown ground type 'hilly'");
  expectConfigError(ego + "ground: {type: flat, grade: 0.1}\n", "ground.grade: unknown field");
  expectConfigError(ego + "ground: {road_profile: {lanes: [4242]}}\n", "ground.road_profile.lanes[0]: lane 4242");
  expectConfigError(ego + "ground: {roads: [{centre_line: [[0, 0]]}]}\n", "ground.roads[0]");
  expectConfigError(ego + "static_obstacles:\n  - {type: tree, position: [0, 0]}\n",
                    "static_obstacles[0].type: unknown static obstacle type 'tree'");
  expectConfigError(ego + "static_obstacles:\n  - {type: wall, from: [0, 0], to: [0, 0], height: 2}\n",
                    "static_obstacles[0].to");
  expectConfigError(ego + "static_obstacles:\n  - {type: box, position: [0, 0], size: {length: 2, width: 2}}\n",
                    "static_obstacles[0].size: missing required field 'height'");
  expectConfigError(ego + "static_obstacles:\n  - {type: parked_car, lane: 77, station: 1}\n",
                    "static_obstacles[0].lane: lane 77 does not exist");
  expectConfigError(ego + "static_obstacles:\n  - {type: polygon, points: [[0, 0], [1, 0]], height: 3}\n",
                    "static_obstacles[0].points");
  expectConfigError("duration: 2\nego: {route: [1004], speed: {profile: stopped}\n", "YAML syntax error");
  try {
    ilg::parseScenario("- just\n- a list\n", ".", "list.yaml");
    ADD_FAILURE() << "no ConfigError";
  } catch (const ilg::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("a scenario file is a mapping"), std::string::npos) << e.what();
  }
}

TEST(ScenarioErrors, FilesAndMaps) {
  const fs::path dir = fs::path(testing::TempDir()) / "ilg_simulator_test";
  fs::create_directories(dir / "sub");
  EXPECT_THROW(ilg::loadScenario((dir / "missing.yaml").string()), ilg::ConfigError);
  {
    std::ofstream out(dir / "sub" / "bad_map.yaml");
    out << "map: ../maps/nowhere.osm\nduration: 1\nego: {route: [1], speed: {profile: stopped}}\n";
  }
  const ilg::Scenario s = ilg::loadScenario((dir / "sub" / "bad_map.yaml").string());
  EXPECT_EQ(s.map, "../maps/nowhere.osm");
  EXPECT_EQ(fs::path(s.map_source), (dir / "maps" / "nowhere.osm").lexically_normal());
  EXPECT_EQ(s.name, "bad_map");
  EXPECT_THROW(ilg::loadScenarioWithMap((dir / "sub" / "bad_map.yaml").string()), ilg::MapLoadError);
  {
    std::ofstream out(dir / "builtin_bad.yaml");
    out << "map: builtin:nowhere\nduration: 1\nego: {route: [1], speed: {profile: stopped}}\n";
  }
  EXPECT_THROW(ilg::loadScenarioWithMap((dir / "builtin_bad.yaml").string()), ilg::MapLoadError);
  // The error message names the file.
  {
    std::ofstream out(dir / "bad_lane.yaml");
    out << "map: builtin:t_intersection\nduration: 1\nego: {route: [1004, 7], speed: {profile: stopped}}\n";
  }
  try {
    ilg::loadScenarioWithMap((dir / "bad_lane.yaml").string());
    ADD_FAILURE() << "no ConfigError";
  } catch (const ilg::ConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("bad_lane.yaml: ego.route[1]: lane 7 does not exist"), std::string::npos) << what;
  }
  fs::remove_all(dir);
}

TEST(ScenarioParsing, DefaultsAndOverrides) {
  const ilg::Scenario s = ilg::parseScenario(
      "map: builtin:t_intersection\nduration: 3\n"
      "ego: {route: [1004], speed: {profile: braking, v0: 4, deceleration: 2}}\n"
      "actors:\n  - {type: truck, lanes: [1011], size: {width: 2.8}, speed: {profile: stopped}}\n"
      "sensor: {model: vlp16, range_noise_sigma: 0.05, mount: {z: 2.0, pitch_deg: 2}}\n",
      ".", "x.yaml");
  EXPECT_EQ(s.seed, 1u);
  EXPECT_DOUBLE_EQ(s.tf_rate_hz, 50.0);
  EXPECT_EQ(s.start_stamp_ns, 1609459200LL * 1000000000LL);
  EXPECT_EQ(s.name, "x");
  EXPECT_EQ(s.ego.speed.type, ilg::SpeedProfile::Type::kBraking);
  EXPECT_DOUBLE_EQ(s.ego.speed.start_time_s, 0.0);
  ASSERT_EQ(s.actors.size(), 1u);
  EXPECT_EQ(s.actors[0].id, 1);
  EXPECT_DOUBLE_EQ(s.actors[0].length_m, 10.0);
  EXPECT_DOUBLE_EQ(s.actors[0].width_m, 2.8);
  EXPECT_EQ(s.sensor.spec.rings(), 16u);
  EXPECT_DOUBLE_EQ(s.sensor.spec.range_noise_sigma_m, 0.05);
  EXPECT_DOUBLE_EQ(s.sensor.mount.x_m, 1.0);
  EXPECT_DOUBLE_EQ(s.sensor.mount.z_m, 2.0);
  EXPECT_NEAR(s.sensor.mount.pitch_rad, 2.0 * M_PI / 180.0, 1e-12);
  EXPECT_EQ(s.ground.type, ilg::GroundSpec::Type::kFlat);
  EXPECT_EQ(s.map_source, "builtin:t_intersection");
  // Speed profile arithmetic.
  EXPECT_DOUBLE_EQ(s.ego.speed.distanceAt(10.0), 4.0);  // v0^2 / 2a
  EXPECT_DOUBLE_EQ(s.ego.speed.speedAt(1.0), 2.0);
  EXPECT_DOUBLE_EQ(s.ego.speed.speedAt(5.0), 0.0);
  EXPECT_DOUBLE_EQ(s.ego.speed.distanceAt(-1.0), 0.0);
}

TEST(ScenarioParsing, TheReadmeExampleRuns) {
  std::ifstream in(scenarioDir() + "/README.md");
  ASSERT_TRUE(in.good());
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::size_t begin = text.find("```yaml\n");
  ASSERT_NE(begin, std::string::npos);
  const std::size_t end = text.find("```", begin + 8);
  ASSERT_NE(end, std::string::npos);
  const ilg::Scenario s = ilg::parseScenario(text.substr(begin + 8, end - begin - 8), ".", "README.md");
  const ilg::Simulator sim(s, builtinMap("overtaking"));
  EXPECT_EQ(sim.truthAt(0.0).size(), 3u);
  EXPECT_GT(sim.frame(sim.scanCount() - 1).points.size(), 10000u);
}
