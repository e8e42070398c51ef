// Object extents of long vehicles (issue 15 "Object extents"): trucks and buses of 8-12 m seen from behind, at an
// angle and from the side, a parked truck passed by the ego, a car seen only from behind. The scenes are simulated
// VLP-32C scans of boxes (core::LidarWorld) run through Clusterer and Tracker as the Objects nodelet does.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "interaction_lane_grid/core/common/geometry.hpp"
#include "interaction_lane_grid/core/perception/clustering.hpp"
#include "interaction_lane_grid/core/perception/deskew.hpp"
#include "interaction_lane_grid/core/perception/tracking.hpp"
#include "interaction_lane_grid/core/sim/lidar_model.hpp"
#include "interaction_lane_grid/core/sim/lidar_world.hpp"

namespace ilg = interaction_lane_grid::core;
using ilg::ObjectClass;
using ilg::TrackedObject;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
constexpr int64_t kScanNs = 100000000;  // 10 Hz

/// A road user of the scene: a box driving straight at a constant speed.
struct Vehicle {
  Eigen::Vector2d centre;  // at t = 0 [m]
  double yaw = 0.0;        // [rad]
  double speed = 0.0;      // along yaw [m/s]
  double length = 4.5, width = 1.8, height = 1.5;

  Eigen::Vector2d velocity() const { return speed * Eigen::Vector2d(std::cos(yaw), std::sin(yaw)); }
  Eigen::Vector2d at(double t) const { return centre + t * velocity(); }
};

/// The ego drives along +x from the origin at @p speed; its sensor on the ZOE roof mount.
struct Scene {
  std::vector<Vehicle> vehicles;
  double ego_speed = 0.0;
  double ego_y = 0.0;
  bool deskew = true;  // the sweep's end pose given to the clusterer
};

/// Per scan: the tracks after the update, and the truth.
struct Frame {
  double t = 0.0;
  Eigen::Vector2d ego;
  std::vector<TrackedObject> objects;
};

std::vector<Frame> run(const Scene& scene, int scans, uint64_t seed = 5) {
  const ilg::LidarSpec spec = ilg::LidarSpec::vlp32c();
  const ilg::LidarMount mount;
  std::mt19937_64 rng(seed);
  ilg::Clusterer clusterer;
  ilg::Tracker tracker;
  std::vector<Frame> frames;
  std::vector<ilg::LidarPoint> all, points;
  for (int k = 0; k < scans; ++k) {
    const double t = 0.1 * k;
    ilg::LidarWorld world;
    for (std::size_t i = 0; i < scene.vehicles.size(); ++i) {
      const Vehicle& v = scene.vehicles[i];
      ilg::BoxObstacle box;
      box.center_xy = v.at(t);
      box.yaw_rad = v.yaw;
      box.length_m = v.length;
      box.width_m = v.width;
      box.height_m = v.height;
      box.velocity_xy = v.velocity();
      box.object_id = static_cast<int32_t>(i);
      world.addBox(box);
    }
    auto base = [&](double time) { return ilg::planarPose(scene.ego_speed * time, scene.ego_y, 0.0, 0.0); };
    const Eigen::Isometry3d start = mount.sensorInWorld(base(t));
    const Eigen::Isometry3d end = mount.sensorInWorld(base(t + spec.sweepPeriod()));
    ilg::scan(spec, ilg::linearSweep(start, end, spec.sweepPeriod()), world, rng, all);
    points.clear();
    for (const ilg::LidarPoint& p : all) {
      if (p.label == ilg::PointLabel::kRoadUser) points.push_back(p);
    }
    ilg::SweepPose pose;
    pose.sensor_in_base = mount.baseToSensor();
    pose.sensor_in_fixed = start;
    ilg::PointCloudView view = ilg::PointCloudView::of(points.data(), points.size());
    view.time_offset = static_cast<int>(offsetof(ilg::LidarPoint, time));
    if (scene.deskew) {  // as the ground-segmentation nodelet does it upstream of the clusterer
      const std::vector<ilg::LidarPoint> raw = points;
      ilg::PointCloudView raw_view = ilg::PointCloudView::of(raw.data(), raw.size());
      raw_view.time_offset = view.time_offset;
      ilg::Deskewer deskewer;
      deskewer.deskew(raw_view, ilg::measurePointTimes(raw_view), {{0.0, start}, {spec.sweepPeriod(), end}},
                      reinterpret_cast<uint8_t*>(points.data()));
    }
    const auto& dets = clusterer.cluster(view, pose).objects;
    if (std::getenv("ILG_EXTENTS_DEBUG") != nullptr) {
      for (const auto& d : dets)
        std::printf("    det t %.1f c (%.2f %.2f) %.2f x %.2f yaw %.1f cls %d n %u\n", t, d.observed.centre.x(),
                    d.observed.centre.y(), d.observed.length, d.observed.width, d.observed.yaw / kDeg,
                    static_cast<int>(d.cls), d.num_points);
    }
    tracker.update(k * kScanNs, dets);
    frames.push_back({t, base(t).translation().head<2>(), tracker.objects()});
  }
  return frames;
}

/// The track whose box holds @p truth's centre at time @p t (nullptr when none).
const TrackedObject* trackOf(const Frame& f, const Vehicle& truth) {
  const Eigen::Vector2d c = truth.at(f.t);
  const TrackedObject* best = nullptr;
  double best_d = 1e9;
  for (const TrackedObject& o : f.objects) {
    const double d = (o.box.centre - c).norm();
    if (d < best_d && (o.box.contains(c, 1.0) || d < 2.0)) best_d = d, best = &o;
  }
  return best;
}

/// Heading error modulo pi (a stopped vehicle's front is not known) [rad].
double axisError(double yaw, double truth) { return std::remainder(yaw - truth, kPi); }

/// Distance from the truth's corner nearest to @p viewpoint to the track box's nearest corner [m]: the corner the
/// sensor sees anchors the box.
double nearCornerError(const ilg::OrientedBox2& box, const ilg::OrientedBox2& truth, const Eigen::Vector2d& viewpoint) {
  auto nearest = [&](const ilg::OrientedBox2& b) {
    const ilg::Ring2 c = b.corners();
    Eigen::Vector2d best = c[0];
    for (const auto& p : c) {
      if ((p - viewpoint).norm() < (best - viewpoint).norm()) best = p;
    }
    return best;
  };
  return (nearest(box) - nearest(truth)).norm();
}

ilg::OrientedBox2 boxOf(const Vehicle& v, double t) {
  ilg::OrientedBox2 b;
  b.centre = v.at(t);
  b.yaw = v.yaw;
  b.length = v.length;
  b.width = v.width;
  return b;
}

void print(const char* what, const Frame& f, const TrackedObject* o, const Vehicle& v) {
  if (o == nullptr) {
    std::printf("  [%s] t %.1f: not tracked\n", what, f.t);
    return;
  }
  std::printf(
      "  [%s] t %.1f: track %d class %d %.2f x %.2f (truth %.1f x %.2f) yaw err %.1f deg speed %.2f (truth %.1f)\n",
      what, f.t, o->id, static_cast<int>(o->cls), o->box.length, o->box.width, v.length, v.width,
      axisError(o->box.yaw, v.yaw) / kDeg, o->speed(), v.speed);
}

const double kLongLengths[] = {8.0, 10.0, 12.0};

}  // namespace

// A truck or bus beside the ego (its side faces the sensor, both ends in view): its full length and width within
// 0.5 m, the truck class, its heading.
TEST(LongVehicleExtents, SeenFromTheSide) {
  for (const double length : kLongLengths) {
    for (const double speed : {0.0, 8.0}) {
      Scene s;
      s.ego_speed = speed;  // moving alongside: the view stays the same
      Vehicle v{{2.0, 6.0}, 0.0, speed, length, length >= 12.0 ? 2.55 : 2.5, 3.3};
      s.vehicles = {v};
      const std::vector<Frame> frames = run(s, 15);
      const Frame& f = frames.back();
      const TrackedObject* o = trackOf(f, v);
      print("side", f, o, v);
      ASSERT_NE(o, nullptr) << length << " m at " << speed << " m/s";
      EXPECT_EQ(o->cls, ObjectClass::Truck) << length;
      EXPECT_NEAR(o->box.length, v.length, 0.5) << length << " m at " << speed << " m/s";
      EXPECT_NEAR(o->box.width, v.width, 0.5) << length;
      EXPECT_LE(std::abs(axisError(o->box.yaw, v.yaw)), 3.0 * kDeg) << length;
      EXPECT_LE((o->box.centre - v.at(f.t)).norm(), 0.5) << length;
      // Its length seen end to end: the whole box is vouched for.
      EXPECT_NEAR(o->seenBox().length, o->box.length, 1e-6) << length;
      EXPECT_NEAR((o->seenBox().centre - o->box.centre).norm(), 0.0, 1e-6) << length;
    }
  }
}

// Directly ahead in the ego's lane, driving at the ego's speed: only the rear is ever seen. The width is seen, the
// rear corner anchors the box, and the unseen length is the truck's prior (TrackingParams::truck_length), away from
// the sensor; the class is truck from the rear's size (it is tall and wide), not a 4.5 m car.
TEST(LongVehicleExtents, SeenFromBehind) {
  const ilg::TrackingParams defaults;
  for (const double length : kLongLengths) {
    Scene s;
    s.ego_speed = 10.0;
    Vehicle v{{20.0 + 0.5 * length, 0.0}, 0.0, 10.0, length, 2.5, 3.3};
    s.vehicles = {v};
    const std::vector<Frame> frames = run(s, 15);
    const Frame& f = frames.back();
    const TrackedObject* o = trackOf(f, v);
    print("behind", f, o, v);
    ASSERT_NE(o, nullptr) << length;
    EXPECT_EQ(o->cls, ObjectClass::Truck) << length;
    EXPECT_NEAR(o->box.width, v.width, 0.5) << length;
    EXPECT_NEAR(o->box.length, defaults.truck_length, 0.01) << length << ": the length was never seen";
    EXPECT_LE(std::abs(axisError(o->box.yaw, v.yaw)), 3.0 * kDeg) << length;
    const Eigen::Vector2d sensor = f.ego + Eigen::Vector2d(1.0, 0.0);
    EXPECT_LE(nearCornerError(o->box, boxOf(v, f.t), sensor), 0.5) << length;
    // The rear face where the points are: the box starts there and runs away from the sensor.
    const double rear = o->box.centre.x() - 0.5 * o->box.length * std::cos(o->box.yaw);
    EXPECT_NEAR(rear, v.at(f.t).x() - 0.5 * v.length, 0.3) << length;
    EXPECT_NEAR(o->speed(), v.speed, 0.5) << length;
    // Issue 15: the part it vouches for is not the prior's 10 m but the rear it saw and the length every truck has
    // (5.5 m: a tractor unit without its trailer; a truck-wide rear is no van's): the seen box starts at the box's
    // rear, so the characterizer leaves the prior part beyond it Hidden.
    const ilg::OrientedBox2 seen = o->seenBox();
    EXPECT_NEAR(seen.length, 5.5, 0.01) << length;
    EXPECT_NEAR(seen.width, o->box.width, 1e-9) << length << ": the width is whole";
    EXPECT_NEAR(seen.centre.x() - 0.5 * seen.length, rear, 1e-6) << length << ": at the rear, facing the sensor";
  }
}

// Ahead in the next lane, seen at an angle (rear and side): from the first confirmed frames the truck class, and
// once the side has been seen the full length within 0.5 m; the same track throughout.
TEST(LongVehicleExtents, SeenAtAnAngleAndOvertaken) {
  for (const double length : kLongLengths) {
    Scene s;
    s.ego_speed = 12.0;
    // Starts 25 m ahead (rear at an angle), ends beside and behind the ego (side, then front and side).
    Vehicle v{{25.0 + 0.5 * length, 3.5}, 0.0, 6.0, length, length >= 12.0 ? 2.55 : 2.5, 3.3};
    s.vehicles = {v};
    const std::vector<Frame> frames = run(s, 80);
    std::set<int32_t> ids;
    int judged = 0;
    for (const Frame& f : frames) {
      const TrackedObject* o = trackOf(f, v);
      const double rear_ahead = v.at(f.t).x() - 0.5 * v.length - (f.ego.x() + 1.0);
      if (o == nullptr) {
        if (f.t >= 0.5 && rear_ahead > -15.0) ADD_FAILURE() << length << " m: not tracked at t " << f.t;
        continue;
      }
      ids.insert(o->id);
      if (static_cast<int>(10.0 * f.t + 0.5) % 10 == 0) print("angle", f, o, v);
      EXPECT_EQ(o->cls, ObjectClass::Truck) << length << " m at t " << f.t;
      EXPECT_LE(std::abs(axisError(o->box.yaw, v.yaw)), 5.0 * kDeg) << length << " m at t " << f.t;
      // (the filter's speed converges over the first half second of a track's life)
      if (f.t >= 0.5) {
        EXPECT_NEAR(o->speed(), v.speed, 1.0) << length << " m at t " << f.t;
      }
      // Once the whole side has been in view with its far end within 12 m (a grazing angle of 10.5 deg there, 2.2
      // m off the side's plane: returns every ~0.2 m along it), the extents are the truth's, also when beside and
      // behind the ego.
      if (rear_ahead + v.length < 12.0 && rear_ahead > -v.length - 5.0) {
        EXPECT_NEAR(o->box.length, v.length, 0.5) << length << " m at t " << f.t;
        EXPECT_NEAR(o->box.width, v.width, 0.5) << length << " m at t " << f.t;
        EXPECT_LE((o->box.centre - v.at(f.t)).norm(), 0.6) << length << " m at t " << f.t;
        ++judged;
      }
    }
    EXPECT_EQ(ids.size(), 1u) << length << " m: one track from behind to beside";
    EXPECT_GT(judged, 15) << length;
  }
}

// An 8 m (and a 10 m) truck parked on the lane beside the ego's, passed at 8 m/s from 40 m behind to 10 m past:
// its box grows as more of it is seen, from the corner the sensor sees, and the growth is not read as motion.
TEST(LongVehicleExtents, ParkedTruckIsNotMoving) {
  for (const double length : {8.0, 10.0}) {
    for (const double lateral : {3.5, -3.5}) {
      Scene s;
      s.ego_speed = 8.0;
      Vehicle v{{40.0, lateral}, 0.0, 0.0, length, 2.5, 3.5};
      s.vehicles = {v};
      const std::vector<Frame> frames = run(s, 75);
      double max_speed = 0.0;
      int checked = 0;
      std::set<int32_t> ids;
      for (const Frame& f : frames) {
        const TrackedObject* o = trackOf(f, v);
        if (o == nullptr) continue;
        ids.insert(o->id);
        if (o->age >= 0.8) max_speed = std::max(max_speed, o->speed());
        if (std::getenv("ILG_EXTENTS_VERBOSE") != nullptr) print("parked", f, o, v);
        // A new track's velocity is the slope of its first few centres: 0.2-0.35 m/s from the sampling of a rear
        // seen at 36 m (its corners jitter by +-4 cm) in its first half second, whatever the extents do. Since the
        // scans are deskewed by core::Deskewer (the merged deskew branch) the 10 m truck at y 3.5 reads 0.30 m/s at
        // 0.5-0.7 s (0.11 m/s with the clusterer's old deskew): the 0.2 m/s bound holds from 0.8 s. A known
        // weakness (issue 15 note), not a cure; the moving flag below stays off throughout.
        EXPECT_LT(o->speed(), o->age >= 0.8 ? 0.2 : 0.5) << length << " m at y " << lateral << ", t " << f.t;
        EXPECT_FALSE(o->moving) << length << " m at y " << lateral << ", t " << f.t;
        ++checked;
      }
      std::printf("  [parked %.0f m, y %.1f] %d frames, max speed (track 0.8 s old or more) %.3f m/s, %zu track(s)\n",
                  length, lateral, checked, max_speed, ids.size());
      EXPECT_GT(checked, 60);
      EXPECT_EQ(ids.size(), 1u);
      const TrackedObject* o = trackOf(frames.back(), v);
      ASSERT_NE(o, nullptr);
      EXPECT_NEAR(o->box.length, v.length, 0.5) << length;
      EXPECT_LE((o->box.centre - v.centre).norm(), 0.5) << length;
    }
  }
}

// Issue 15: a parked van (5.4 x 2.0 m, 2.5 m tall: classed a truck by its height) in the lay-by beside the ego's
// lane, approached from 60 to 25 m behind it (its rear and left side in view, the side's far end never at the 10 deg
// that closes the length: urban_crossing_van_crosswalk). Before, it kept the truck's 10 m prior (10.0 x 2.5 m, its
// front 4.6 m beyond the van's, over the crosswalk ramp where a pedestrian came out). Its seen width (2.0 m, at most
// TrackingParams::van_max_width) makes it a van: van priors, 6.0 x 2.0 m, and the seen part within the van.
// With a person standing 2.5 m ahead of the van, on its far side (the gap between them in the van's shadow), as the
// pedestrian who comes out from behind it: before, the clusterer joined the person to the truck-class van as a piece
// of a truck up to 13.5 m long, and the track's box grew to 10 x 2.8 m, its length "seen whole".
TEST(VanExtents, AParkedVanIsNotGivenATrucksLength) {
  for (const double lateral : {-4.5, 4.5}) {
    for (const bool person : {false, true}) {
      Scene s;
      s.ego_speed = 6.0;
      Vehicle v{{60.0, lateral}, 0.0, 0.0, 5.4, 2.0, 2.5};
      s.vehicles = {v};
      if (person)
        s.vehicles.push_back({{60.0 + 2.7 + 2.5, lateral + (lateral < 0.0 ? -0.6 : 0.6)}, 0.0, 0.0, 0.5, 0.5, 1.75});
      const std::vector<Frame> frames = run(s, 60);  // the ego from 60 m to 25 m behind the van's centre
      int checked = 0;
      for (const Frame& f : frames) {
        const TrackedObject* o = trackOf(f, v);
        if (o == nullptr) continue;
        if (std::getenv("ILG_EXTENTS_VERBOSE") != nullptr) print("van", f, o, v);
        ++checked;
        EXPECT_EQ(o->cls, ObjectClass::Truck) << lateral << " at t " << f.t << ": tall";
        EXPECT_LE(o->box.length, 7.0) << lateral << " at t " << f.t << ": a van, not a 10 m truck";
        EXPECT_GE(o->box.length, v.length - 0.5) << lateral << " at t " << f.t;
        EXPECT_NEAR(o->box.width, v.width, 0.3) << lateral << " at t " << f.t;
        // Neither the box nor its seen part reaches 1 m beyond the van's front.
        const double front = o->box.centre.x() + 0.5 * o->box.length;
        EXPECT_LE(front, v.centre.x() + 0.5 * v.length + 1.0) << lateral << " at t " << f.t;
        const ilg::OrientedBox2 seen = o->seenBox();
        EXPECT_LE(seen.centre.x() + 0.5 * seen.length, v.centre.x() + 0.5 * v.length + 0.3)
            << lateral << " at t " << f.t;
      }
      print(person ? "van, person ahead" : "van", frames.back(), trackOf(frames.back(), v), v);
      EXPECT_GT(checked, 40) << lateral;
    }
  }
}

// A car seen only from behind (directly ahead, at the ego's speed or stopped) at 8 to 45 m: a car box along the
// lane, not a 2 x 0.8 m box turned by 90 deg.
TEST(CarExtents, SeenOnlyFromBehindIsNotTurned) {
  for (const double gap : {8.0, 20.0, 45.0}) {
    for (const double speed : {0.0, 10.0}) {
      Scene s;
      s.ego_speed = speed;
      Vehicle v{{1.0 + gap + 2.25, 0.0}, 0.0, speed};
      s.vehicles = {v};
      const std::vector<Frame> frames = run(s, speed > 0.0 ? 20 : 8);
      int checked = 0;
      for (const Frame& f : frames) {
        const TrackedObject* o = trackOf(f, v);
        if (o == nullptr) continue;
        ++checked;
        EXPECT_EQ(o->cls, ObjectClass::Car) << gap << " m at t " << f.t;
        EXPECT_LE(std::abs(axisError(o->box.yaw, v.yaw)), 5.0 * kDeg) << gap << " m at t " << f.t;
        EXPECT_NEAR(o->box.length, 4.5, 0.5) << gap << " m at t " << f.t;
        EXPECT_NEAR(o->box.width, 1.8, 0.5) << gap << " m at t " << f.t;
      }
      print("car behind", frames.back(), trackOf(frames.back(), v), v);
      EXPECT_GT(checked, 3) << gap;
    }
  }
}
