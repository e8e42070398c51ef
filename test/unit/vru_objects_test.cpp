// Pedestrians and cyclists in clustering and tracking (issue 17): simulated VLP-32C scans of the simulator's person
// and bicycle shapes (core::roadUserParts), beside poles and one another.

#include <gtest/gtest.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <iostream>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "interaction_lane_grid/core/common/errors.hpp"
#include "interaction_lane_grid/core/perception/clustering.hpp"
#include "interaction_lane_grid/core/perception/tracking.hpp"
#include "interaction_lane_grid/core/sim/lidar_model.hpp"
#include "interaction_lane_grid/core/sim/lidar_world.hpp"

namespace ilg = interaction_lane_grid::core;
using ilg::Clusterer;
using ilg::ClusteringParams;
using ilg::Detection;
using ilg::ObjectClass;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int64_t kScanNs = 100000000;

struct Scan {
  std::vector<ilg::LidarPoint> points;  // road-user and static returns (the ground segmentation's non-ground)
  ilg::SweepPose pose;
  ilg::PointCloudView view() const {
    ilg::PointCloudView v = ilg::PointCloudView::of(points.data(), points.size());
    v.time_offset = static_cast<int>(offsetof(ilg::LidarPoint, time));
    return v;
  }
};

/// A static sensor (the ZOE roof mount on base_link at the origin) scanning @p world.
Scan scanOf(const ilg::LidarWorld& world, uint64_t seed) {
  const ilg::LidarSpec spec = ilg::LidarSpec::vlp32c();
  const ilg::LidarMount mount;
  const Eigen::Isometry3d sensor = mount.sensorInWorld(Eigen::Isometry3d::Identity());
  std::mt19937_64 rng(seed);
  std::vector<ilg::LidarPoint> all;
  ilg::scan(spec, ilg::linearSweep(sensor, sensor, spec.sweepPeriod()), world, rng, all);
  Scan s;
  for (const ilg::LidarPoint& p : all) {
    if (p.label == ilg::PointLabel::kRoadUser || p.label == ilg::PointLabel::kStatic) s.points.push_back(p);
  }
  s.pose.sensor_in_base = mount.baseToSensor();
  s.pose.sensor_in_fixed = sensor;
  return s;
}

ilg::BoxObstacle envelope(const Eigen::Vector2d& c, double yaw, ObjectClass cls, int32_t id) {
  ilg::BoxObstacle b;
  b.center_xy = c;
  b.yaw_rad = yaw;
  const Eigen::Vector3d size = cls == ObjectClass::TwoWheeler ? Eigen::Vector3d(1.8, 0.6, 1.8) : ilg::defaultSize(cls);
  b.length_m = size.x();
  b.width_m = size.y();
  b.height_m = size.z();
  b.object_id = id;
  return b;
}

void addPedestrian(ilg::LidarWorld& world, const Eigen::Vector2d& c, double yaw, int32_t id, double phase = 0.0) {
  for (const auto& part :
       ilg::roadUserParts(ilg::RoadUserShape::kPedestrian, envelope(c, yaw, ObjectClass::Pedestrian, id), phase)) {
    world.addBox(part);
  }
}

/// A street light: 0.2 m square, 6 m tall (static).
void addPole(ilg::LidarWorld& world, const Eigen::Vector2d& c, int32_t id) {
  ilg::BoxObstacle pole;
  pole.center_xy = c;
  pole.length_m = pole.width_m = 0.2;
  pole.height_m = 6.0;
  pole.label = ilg::PointLabel::kStatic;
  pole.object_id = id;
  world.addBox(pole);
}

/// Per detection (objects and statics), the count of its points from each object id.
std::vector<std::map<int32_t, std::size_t>> idsOf(const Scan& scan, const ilg::ClusteringResult& res) {
  std::vector<std::map<int32_t, std::size_t>> out;
  for (const auto* list : {&res.objects, &res.statics}) {
    for (const Detection& d : *list) {
      std::map<int32_t, std::size_t> count;
      for (uint32_t k = 0; k < d.num_points; ++k) ++count[scan.points[res.point_indices[d.first_point + k]].object_id];
      out.push_back(count);
    }
  }
  return out;
}

}  // namespace

TEST(VruClustering, APedestrianBesideAPoleIsAClusterOfItsOwn) {
  // Gaps of 0.3 to 0.5 m between the torso's side and the pole, at several offsets against the 0.25 m grid and at
  // two ranges (the split's fine cell is 0.1 m up to 13 m): never one cluster. Without the split the grid joins
  // some of them (the check that this test can fail).
  int merged_without_split = 0, cases = 0;
  for (double gap : {0.3, 0.4, 0.5}) {
    for (double range : {7.0, 11.0}) {
      for (int k = 0; k < 5; ++k) {
        const Eigen::Vector2d ped(range + 0.053 * k, 0.31 * k - 0.6);
        // The pedestrian faces away from the sensor, its 0.48 m torso across the line of sight; the pole beside it.
        const double yaw = std::atan2(ped.y(), ped.x());
        const Eigen::Vector2d side(-std::sin(yaw), std::cos(yaw));
        ilg::LidarWorld world;
        addPedestrian(world, ped, yaw, 1);
        addPole(world, ped + (0.24 + gap + 0.1) * side, 1001);
        const Scan scan = scanOf(world, 11 + k);
        for (const bool split : {true, false}) {
          ClusteringParams p;
          p.vru_split = split;
          Clusterer clusterer(p);
          const ilg::ClusteringResult& res = clusterer.cluster(scan.view(), scan.pose);
          bool together = false;
          int pedestrians = 0;
          for (const auto& ids : idsOf(scan, res)) together |= ids.count(1) > 0 && ids.count(1001) > 0;
          for (const Detection& d : res.objects) pedestrians += d.cls == ObjectClass::Pedestrian ? 1 : 0;
          if (!split) {
            merged_without_split += together ? 1 : 0;
            continue;
          }
          ++cases;
          EXPECT_FALSE(together) << "gap " << gap << " range " << range << " offset " << k;
          EXPECT_EQ(pedestrians, 1) << "gap " << gap << " range " << range << " offset " << k;
          // The pole is not a pedestrian: thinner than one, and tall (above 4.2 m: structure).
          for (const Detection& d : res.objects) {
            if (d.cls != ObjectClass::Pedestrian) continue;
            EXPECT_NEAR(d.observed.centre.x(), ped.x(), 0.3);
            EXPECT_NEAR(d.observed.centre.y(), ped.y(), 0.3);
          }
        }
      }
    }
  }
  EXPECT_EQ(cases, 30);
  EXPECT_GT(merged_without_split, 0) << "the grid alone never joined them: this test proves nothing";
}

TEST(VruClustering, PedestriansSideBySideAndACyclistAreClassed) {
  ilg::LidarWorld world;
  addPedestrian(world, {8.0, 2.0}, 0.5 * kPi, 1, 1.0);
  addPedestrian(world, {8.0, 2.9}, 0.5 * kPi, 2, -1.0);  // 0.9 m apart: 0.42 m between their torsos
  for (const auto& part :
       ilg::roadUserParts(ilg::RoadUserShape::kCyclist, envelope({12.0, -4.0}, 0.0, ObjectClass::TwoWheeler, 3))) {
    world.addBox(part);  // side-on
  }
  const Scan scan = scanOf(world, 5);
  Clusterer clusterer;
  const ilg::ClusteringResult& res = clusterer.cluster(scan.view(), scan.pose);
  std::map<int32_t, ObjectClass> cls;
  std::map<int32_t, int> detections;
  for (std::size_t i = 0; i < res.objects.size(); ++i) {
    const auto ids = idsOf(scan, res)[i];
    ASSERT_EQ(ids.size(), 1u) << "detection " << i << " mixes road users";
    cls[ids.begin()->first] = res.objects[i].cls;
    ++detections[ids.begin()->first];
  }
  EXPECT_EQ(detections[1], 1);
  EXPECT_EQ(detections[2], 1);
  EXPECT_EQ(detections[3], 1);
  EXPECT_EQ(cls[1], ObjectClass::Pedestrian);
  EXPECT_EQ(cls[2], ObjectClass::Pedestrian);
  EXPECT_EQ(cls[3], ObjectClass::TwoWheeler);
  // A post of the height band's height is not a pedestrian (too thin), nor a truck.
  EXPECT_EQ(ilg::classifyBySize(0.2, 0.2, 2.3), ObjectClass::Unknown);
  EXPECT_EQ(ilg::classifyBySize(0.5, 0.4, 2.3), ObjectClass::Unknown);  // filling the band: taller than people
  EXPECT_EQ(ilg::classifyBySize(0.45, 0.25, 1.5), ObjectClass::Pedestrian);
}

TEST(VruClustering, BadSplitParametersThrowNamingThem) {
  for (const char* field : {"vru_split_max_extent", "vru_split_cell", "vru_split_cell_per_m", "vru_split_min_height"}) {
    ClusteringParams p;
    const std::string f = field;
    if (f == "vru_split_max_extent") p.vru_split_max_extent = 0.0;
    if (f == "vru_split_cell") p.vru_split_cell = -0.1;
    if (f == "vru_split_cell_per_m") p.vru_split_cell_per_m = std::nan("");
    if (f == "vru_split_min_height") p.vru_split_min_height = -1.0;
    try {
      Clusterer c(p);
      ADD_FAILURE() << field << " accepted";
    } catch (const ilg::InvalidArgument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  }
}

namespace {

/// Tracks simulated scans of walkers: each at @p starts[i] walking with @p velocities[i]; returns the tracker.
struct Walkers {
  std::vector<Eigen::Vector2d> starts, velocities;
};

void runWalkers(const Walkers& w, int scans, Clusterer& clusterer, ilg::Tracker& tracker) {
  for (int k = 0; k < scans; ++k) {
    const double t = 0.1 * k;
    ilg::LidarWorld world;
    for (std::size_t i = 0; i < w.starts.size(); ++i) {
      const Eigen::Vector2d v = w.velocities[i];
      const double yaw = v.norm() > 0.0 ? std::atan2(v.y(), v.x()) : 0.0;
      ilg::BoxObstacle e = envelope(w.starts[i] + t * v, yaw, ObjectClass::Pedestrian, static_cast<int32_t>(i + 1));
      e.velocity_xy = v;
      for (const auto& part : ilg::roadUserParts(ilg::RoadUserShape::kPedestrian, e, 2.0 * kPi * v.norm() * t / 1.4)) {
        world.addBox(part);
      }
    }
    const Scan scan = scanOf(world, 100 + static_cast<uint64_t>(k));
    tracker.update(k * kScanNs, clusterer.cluster(scan.view(), scan.pose).objects);
  }
}

}  // namespace

TEST(VruTracking, SlowWalkersSideBySideAreTwoConfirmedMovingTracks) {
  // Two people walking together at 0.8 m/s, 0.9 m apart, 12 m away: two tracks (not merged as one car's duplicate
  // would be at merge_distance 1 m), confirmed, moving (below the cars' 1 m/s moving speed), classed pedestrians.
  Walkers w;
  w.starts = {{12.0, -2.0}, {12.0, -1.1}};
  w.velocities = {{0.0, 0.8}, {0.0, 0.8}};
  Clusterer clusterer;
  ilg::Tracker tracker;
  runWalkers(w, 30, clusterer, tracker);
  ASSERT_EQ(tracker.objects().size(), 2u);
  for (const ilg::TrackedObject& o : tracker.objects()) {
    EXPECT_EQ(o.cls, ObjectClass::Pedestrian);
    EXPECT_TRUE(o.moving) << "track " << o.id << " at " << o.speed() << " m/s";
    EXPECT_NEAR(o.speed(), 0.8, 0.3);
    EXPECT_NEAR(o.box.length, 0.6, 0.15);
    EXPECT_NEAR(o.box.width, 0.6, 0.15);
  }
  // The cars' rules would merge them into one (the merge distance) or leave them stopped (the moving speed).
  ilg::TrackingParams car_rules;
  car_rules.vru_merge_distance = car_rules.merge_distance;
  car_rules.vru_moving_speed = car_rules.moving_speed;
  car_rules.vru_stopped_speed = car_rules.stopped_speed;
  Clusterer clusterer2;
  ilg::Tracker old(car_rules);
  runWalkers(w, 30, clusterer2, old);
  bool all_moving = true;
  for (const ilg::TrackedObject& o : old.objects()) all_moving &= o.moving;
  EXPECT_TRUE(old.objects().size() < 2 || !all_moving) << "the control: the car rules do not lose them";
}

TEST(VruTracking, APedestrianSizedTrackFasterThanARunnerIsATwoWheeler) {
  ilg::Tracker tracker;
  for (int k = 0; k < 25; ++k) {
    Detection d;
    d.viewpoint = {0.0, 0.0};
    d.observed = ilg::OrientedBox2{{20.0 + 0.7 * k, 0.0}, 0.0, 0.4, 0.6};  // a cyclist from behind at 7 m/s
    d.box = d.observed;
    d.box.length = d.box.width = 0.6;
    d.height = 1.6;
    d.cls = ObjectClass::Pedestrian;
    tracker.update(k * kScanNs, {d});
  }
  ASSERT_EQ(tracker.objects().size(), 1u);
  EXPECT_EQ(tracker.objects()[0].cls, ObjectClass::TwoWheeler);
  EXPECT_GE(tracker.objects()[0].box.length, 2.0 - 1e-9) << "grown to a two-wheeler's prior";
  // A walker stays a pedestrian.
  ilg::Tracker walker;
  for (int k = 0; k < 25; ++k) {
    Detection d;
    d.observed = ilg::OrientedBox2{{20.0 + 0.14 * k, 0.0}, 0.0, 0.4, 0.5};
    d.box = d.observed;
    d.height = 1.6;
    d.cls = ObjectClass::Pedestrian;
    walker.update(k * kScanNs, {d});
  }
  ASSERT_EQ(walker.objects().size(), 1u);
  EXPECT_EQ(walker.objects()[0].cls, ObjectClass::Pedestrian);
  ilg::TrackingParams bad;
  bad.vru_stopped_speed = 2.0;  // above vru_moving_speed
  try {
    ilg::Tracker t(bad);
    FAIL() << "accepted";
  } catch (const ilg::InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("vru_stopped_speed"), std::string::npos) << e.what();
  }
}

namespace {

/// A wall (static): from @p a to @p b, 0.3 m thick, @p height tall.
void addWall(ilg::LidarWorld& world, const Eigen::Vector2d& a, const Eigen::Vector2d& b, double height, int32_t id) {
  ilg::BoxObstacle wall;
  wall.center_xy = 0.5 * (a + b);
  wall.yaw_rad = std::atan2(b.y() - a.y(), b.x() - a.x());
  wall.length_m = (b - a).norm();
  wall.width_m = 0.3;
  wall.height_m = height;
  wall.label = ilg::PointLabel::kStatic;
  wall.object_id = id;
  world.addBox(wall);
}

}  // namespace

TEST(VruClustering, APedestrianBesideAWallIsAClusterOfItsOwn) {
  // A person standing 0.3 to 0.7 m (the side of its 0.6 m envelope, arms included, to the wall's face) in front of
  // a 12 m wall along the street, 2 m and 3 m tall (a garden wall, a facade's ground floor), at two ranges and
  // several offsets against the grid. The grid parts them, but the wall, 12 m long, reads as a truck, and the
  // clusterer took the person in as a fragment of it (as it does a car's pieces either side of a pole's shadow):
  // before the fix every case was one "truck" and no pedestrian. Now the person is never absorbed (deep enough to
  // be a body, the gap to the wall in view) and is classed a pedestrian where it stands.
  int cases = 0;
  for (double gap : {0.3, 0.4, 0.5, 0.7}) {
    for (double range : {6.0, 10.0}) {
      for (double height : {2.0, 3.0}) {
        for (int k = 0; k < 3; ++k) {
          // The wall runs along x at y = wall_y (the kerb side of a street), the person in front of it.
          const double wall_y = -range;
          const Eigen::Vector2d ped(3.0 + 0.37 * k, wall_y + 0.15 + gap + 0.3 + 0.031 * k);
          ilg::LidarWorld world;
          addPedestrian(world, ped, 0.0, 1, 0.7 * k);  // walking along the wall, its torso's 0.48 m across it
          addWall(world, {ped.x() - 6.0, wall_y}, {ped.x() + 6.0, wall_y}, height, 1001);
          const Scan scan = scanOf(world, 31 + k);
          {
            Clusterer clusterer;
            const ilg::ClusteringResult& res = clusterer.cluster(scan.view(), scan.pose);
            bool together = false;
            for (const auto& ids : idsOf(scan, res)) together |= ids.count(1) > 0 && ids.count(1001) > 0;
            ++cases;
            const std::string where = "gap " + std::to_string(gap) + " range " + std::to_string(range) + " height " +
                                      std::to_string(height) + " offset " + std::to_string(k);
            EXPECT_FALSE(together) << where;
            int pedestrians = 0;
            for (const Detection& d : res.objects) {
              if (d.cls != ObjectClass::Pedestrian) continue;
              ++pedestrians;
              EXPECT_NEAR(d.observed.centre.x(), ped.x(), 0.3) << where;
              EXPECT_NEAR(d.observed.centre.y(), ped.y(), 0.3) << where;
            }
            EXPECT_EQ(pedestrians, 1) << where;
          }
        }
      }
    }
  }
  EXPECT_EQ(cases, 48);
}

namespace {

/// A car built of parts (fixture in code): a body from 0.25 m to its belt line over the whole footprint and a cabin
/// (greenhouse) above it, narrower and shorter, to its roof. The simulator's cars are boxes; a real car's end face
/// is lower at its corners than at its middle, the nearest a car comes to a two-wheeler's profile.
void addShapedCar(ilg::LidarWorld& world, const Eigen::Vector2d& c, double yaw, double length, double width,
                  double belt, double roof, int32_t id) {
  ilg::BoxObstacle body;
  body.center_xy = c;
  body.yaw_rad = yaw;
  body.length_m = length;
  body.width_m = width;
  body.z_bottom_m = 0.25;
  body.height_m = belt - 0.25;
  body.object_id = id;
  world.addBox(body);
  ilg::BoxObstacle cabin = body;
  cabin.center_xy = c - 0.05 * length * Eigen::Vector2d(std::cos(yaw), std::sin(yaw));
  cabin.length_m = 0.55 * length;
  cabin.width_m = width - 0.3;  // the roof's edges 0.15 m in from the body's sides
  cabin.z_bottom_m = belt;
  cabin.height_m = roof - belt;
  world.addBox(cabin);
}

void addCyclist(ilg::LidarWorld& world, const Eigen::Vector2d& c, double yaw, int32_t id) {
  for (const auto& part :
       ilg::roadUserParts(ilg::RoadUserShape::kCyclist, envelope(c, yaw, ObjectClass::TwoWheeler, id)))
    world.addBox(part);
}

}  // namespace

TEST(VruClustering, SideOnAndEndOnCyclistsAndCarEndFacesOfTheirLength) {
  // A cyclist seen side-on shows a face 1.8 m long, a car's width: read as the end face of something whose length
  // runs along the line of sight, it was a car (before the profile test: 161 of the 192 side-on cases, every one from
  // 6 m on, the right hook's cyclist beside the ego). Swept over ranges, bearings and headings (side-on: across the
  // line of sight, up to 25 deg off), against cars' end faces of that length: a box car, a car built with a
  // narrower cabin (its corners lower than its middle) and a small car.
  const double deg = kPi / 180.0;
  struct Tally {
    int cases = 0, vru = 0, two_wheeler = 0, car = 0;
  };
  std::map<std::string, Tally> tally;
  int side_on_yaw_off = 0;  // side-on cases from 6 m whose box is more than 10 deg off the bicycle's axis
  for (double range : {4.0, 6.0, 9.0, 13.0, 18.0, 25.0}) {
    for (double bearing_deg : {0.0, 35.0, 90.0, 140.0, 180.0, 235.0, 270.0, 320.0}) {
      const double bearing = bearing_deg * deg;
      // The sensor is 1 m ahead of base_link's origin (the ZOE roof mount).
      const Eigen::Vector2d at =
          Eigen::Vector2d(1.0, 0.0) + range * Eigen::Vector2d(std::cos(bearing), std::sin(bearing));
      for (double off_deg : {-25.0, -10.0, 0.0, 15.0}) {
        for (const std::string kind :
             {"cyclist side-on", "cyclist end-on", "car end face", "shaped car end face", "small car end face"}) {
          ilg::LidarWorld world;
          double yaw = bearing + off_deg * deg;
          const Eigen::Vector2d ahead(std::cos(yaw), std::sin(yaw));
          if (kind == "cyclist side-on") {
            yaw += 0.5 * kPi;
            addCyclist(world, at, yaw, 1);
          } else if (kind == "cyclist end-on") {
            addCyclist(world, at, yaw, 1);
          } else if (kind == "car end face") {
            ilg::BoxObstacle car;
            car.center_xy = at + 2.25 * ahead;
            car.yaw_rad = yaw;
            car.length_m = 4.5;
            car.width_m = 1.8;
            car.height_m = 1.5;
            car.object_id = 1;
            world.addBox(car);
          } else if (kind == "shaped car end face") {
            addShapedCar(world, at + 2.25 * ahead, yaw, 4.5, 1.8, 0.95, 1.45, 1);
          } else {
            addShapedCar(world, at + 1.9 * ahead, yaw, 3.8, 1.6, 0.85, 1.4, 1);
          }
          const Scan scan = scanOf(world, 300 + static_cast<uint64_t>(range * 10 + bearing_deg));
          Clusterer clusterer;
          const ilg::ClusteringResult& res = clusterer.cluster(scan.view(), scan.pose);
          Tally& t = tally[kind];
          ++t.cases;
          const Detection* d = nullptr;
          for (const Detection& o : res.objects)
            if (d == nullptr || o.num_points > d->num_points) d = &o;
          const ObjectClass cls = d != nullptr ? d->cls : ObjectClass::Unknown;
          const bool vru = cls == ObjectClass::TwoWheeler || cls == ObjectClass::Pedestrian;
          t.vru += vru ? 1 : 0;
          t.two_wheeler += cls == ObjectClass::TwoWheeler ? 1 : 0;
          t.car += cls == ObjectClass::Car ? 1 : 0;
          const std::string where = kind + " at " + std::to_string(range) + " m, bearing " +
                                    std::to_string(bearing_deg) + " deg, heading off " + std::to_string(off_deg);
          if (kind.rfind("cyclist", 0) != 0) {
            EXPECT_FALSE(vru) << where;  // no car taken for a two-wheeler
            continue;
          }
          if (kind == "cyclist end-on") {
            EXPECT_TRUE(vru) << where;
            continue;
          }
          // Side-on from 6 m: a two-wheeler, its length along the bicycle, the box on it. At 4 m the wheels lie in
          // the VLP-32C's gap between its -25 and -15.6 deg beams: the rider alone is seen (a pedestrian mostly;
          // the tracker keeps the class seen before, its extents on the track's axes).
          if (range < 5.0) continue;
          ASSERT_NE(d, nullptr) << where;
          EXPECT_EQ(res.objects.size(), 1u) << where;
          EXPECT_EQ(cls, ObjectClass::TwoWheeler) << where;
          // The L-shape fit of a thin face with a rider on it: most within 10 deg, none beyond 22.
          const double yaw_error = std::abs(std::remainder(d->box.yaw - yaw, kPi));
          EXPECT_LT(yaw_error, 22.0 * deg) << where;
          side_on_yaw_off += yaw_error > 10.0 * deg ? 1 : 0;
          EXPECT_LT((d->box.centre - at).norm(), 0.5) << where;
        }
      }
    }
  }
  for (const auto& [kind, t] : tally)
    std::printf("[ report ] %s: %d cases, %d VRU (%d two-wheeler), %d car\n", kind.c_str(), t.cases, t.vru,
                t.two_wheeler, t.car);
  std::printf("[ report ] side-on from 6 m: %d of 160 boxes more than 10 deg off the bicycle's axis\n",
              side_on_yaw_off);
  EXPECT_LE(side_on_yaw_off, 16);
  EXPECT_GE(tally["cyclist side-on"].two_wheeler, 160);
  for (const char* car : {"car end face", "shaped car end face", "small car end face"})
    EXPECT_GE(tally[car].car, 185) << car;
}

namespace {

/// Per person id, the detections holding most of its points, and their classes.
struct GroupOutcome {
  bool mixed = false;    // a detection with most points of two people
  int people_apart = 0;  // people who are the main id of a detection of their own, classed a pedestrian
};

GroupOutcome groupOutcome(const Scan& scan, const ilg::ClusteringResult& res, int people) {
  GroupOutcome g;
  const auto ids = idsOf(scan, res);
  std::map<int32_t, int> own;
  for (std::size_t i = 0; i < res.objects.size(); ++i) {
    std::size_t total = 0, best = 0, second = 0;
    int32_t main = 0;
    for (const auto& [id, n] : ids[i]) {
      total += n;
      if (n > best)
        second = best, best = n, main = id;
      else if (n > second)
        second = n;
    }
    if (second >= 4 && second * 4 >= total) g.mixed = true;  // a quarter of its points from another person
    if (main >= 1 && main <= people && res.objects[i].cls == ObjectClass::Pedestrian) ++own[main];
  }
  for (const auto& [id, n] : own) g.people_apart += n == 1 ? 1 : 0;
  return g;
}

}  // namespace

TEST(VruClustering, PeopleShoulderToShoulderArePeopleNotOneObject) {
  // Two or three people side by side, 0.5 m apart (centres; 0.02 m between their 0.48 m torsos with the arms):
  // closer than the fine split parts, one cluster of about 1 or 1.5 m across that was one object of no class (wider
  // than a person) before the cut between heads. At ranges 5-20 m, bearings all round, the row across the line of
  // sight or turned 30 deg; facing the sensor or walking across it.
  const double deg = kPi / 180.0;
  int cases = 0, apart = 0, merged_without = 0;
  for (int people : {2, 3}) {
    for (double range : {5.0, 8.0, 12.0, 16.0, 20.0}) {
      for (double bearing_deg : {0.0, 60.0, 150.0, 210.0, 300.0}) {
        for (double turn_deg : {0.0, 30.0}) {
          const double bearing = bearing_deg * deg;
          const Eigen::Vector2d centre =
              Eigen::Vector2d(1.0, 0.0) + range * Eigen::Vector2d(std::cos(bearing), std::sin(bearing));
          const double row = bearing + 0.5 * kPi + turn_deg * deg;  // the row's direction
          const Eigen::Vector2d along(std::cos(row), std::sin(row));
          ilg::LidarWorld world;
          for (int k = 0; k < people; ++k) {
            const double facing = k % 2 == 0 ? row - 0.5 * kPi : row;  // towards the sensor, or along the row
            addPedestrian(world, centre + (k - 0.5 * (people - 1)) * 0.5 * along, facing, k + 1, 0.8 * k);
          }
          const Scan scan = scanOf(world, 700 + static_cast<uint64_t>(cases));
          const std::string where = std::to_string(people) + " people at " + std::to_string(range) + " m, bearing " +
                                    std::to_string(bearing_deg) + ", turned " + std::to_string(turn_deg);
          Clusterer clusterer;
          const GroupOutcome g = groupOutcome(scan, clusterer.cluster(scan.view(), scan.pose), people);
          ++cases;
          apart += g.people_apart == people ? 1 : 0;
          EXPECT_FALSE(g.mixed) << where;
          EXPECT_EQ(g.people_apart, people) << where;
          ClusteringParams off;
          off.vru_split = false;
          Clusterer unsplit(off);
          merged_without += groupOutcome(scan, unsplit.cluster(scan.view(), scan.pose), people).mixed ? 1 : 0;
        }
      }
    }
  }
  std::printf("[ report ] people shoulder to shoulder: %d of %d cases parted into people (%d one object unsplit)\n",
              apart, cases, merged_without);
  EXPECT_EQ(cases, 100);
  EXPECT_GT(merged_without, 90) << "the grid alone parts them: this test proves nothing";
}
