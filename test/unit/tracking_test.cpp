#include "interaction_lane_grid/core/perception/tracking.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <new>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Eigenvalues>

#include "interaction_lane_grid/core/perception/clustering.hpp"
#include "interaction_lane_grid/core/perception/deskew.hpp"
#include "interaction_lane_grid/core/common/errors.hpp"
#include "interaction_lane_grid/core/common/geometry.hpp"
#include "interaction_lane_grid/core/sim/lidar_model.hpp"
#include "interaction_lane_grid/core/sim/lidar_world.hpp"
#include "support/allocation_counter.hpp"

// Heap allocations are counted, to check that a steady-state update allocates nothing.
using interaction_lane_grid::test_support::g_allocations;

namespace ilg = interaction_lane_grid::core;
using ilg::Detection;
using ilg::TrackedObject;
using ilg::Tracker;
using ilg::TrackerStatus;
using ilg::TrackingParams;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
constexpr int64_t kScanNs = 100000000;  // 10 Hz

/// A car of the simulated scene moving at constant velocity; `occluded` marks cars another car hides for a while.
struct SimCar {
  Eigen::Vector2d centre;  // at t = 0 [m]
  double yaw;              // [rad]
  double speed;            // along yaw [m/s]
  bool occluded = false;

  Eigen::Vector2d velocity() const { return speed * Eigen::Vector2d(std::cos(yaw), std::sin(yaw)); }
  Eigen::Vector2d at(double t) const { return centre + t * velocity(); }
};

/// Ego base_link motion: straight along x at a constant speed.
struct Ego {
  Eigen::Vector2d start{0.0, 0.0};
  double speed = 0.0;
  Eigen::Isometry3d baseAt(double t) const { return ilg::planarPose(start.x() + speed * t, start.y(), 0.0, 0.0); }
};

ilg::PointCloudView viewOf(const std::vector<ilg::LidarPoint>& points) {
  ilg::PointCloudView view = ilg::PointCloudView::of(points.data(), points.size());
  view.time_offset = static_cast<int>(offsetof(ilg::LidarPoint, time));
  return view;
}

/// Simulates scan k (stamp k * 100 ms) and returns the truth-labelled non-ground points (walls included).
std::vector<ilg::LidarPoint> simulate(const std::vector<SimCar>& cars, const std::vector<ilg::PrismObstacle>& walls,
                                      const Ego& ego, int k, std::mt19937_64& rng, ilg::SweepPose* pose) {
  const ilg::LidarSpec spec = ilg::LidarSpec::vlp32c();
  const double t0 = 0.1 * k;
  ilg::LidarWorld world;
  for (std::size_t i = 0; i < cars.size(); ++i) {
    ilg::BoxObstacle box;
    box.center_xy = cars[i].at(t0);
    box.yaw_rad = cars[i].yaw;
    box.velocity_xy = cars[i].velocity();
    box.object_id = static_cast<int32_t>(i);
    world.addBox(box);
  }
  for (const ilg::PrismObstacle& w : walls) world.addPrism(w);
  const ilg::LidarMount mount;
  const Eigen::Isometry3d start = mount.sensorInWorld(ego.baseAt(t0));
  const Eigen::Isometry3d end = mount.sensorInWorld(ego.baseAt(t0 + spec.sweepPeriod()));
  std::vector<ilg::LidarPoint> all;
  ilg::scan(spec, ilg::linearSweep(start, end, spec.sweepPeriod()), world, rng, all);
  std::vector<ilg::LidarPoint> obstacles;
  for (const ilg::LidarPoint& p : all) {
    if (p.label == ilg::PointLabel::kRoadUser || p.label == ilg::PointLabel::kStatic) obstacles.push_back(p);
  }
  // Deskewed to the stamp (the sweep start) as the ground-segmentation nodelet does it upstream of the clusterer.
  const ilg::PointCloudView raw = viewOf(obstacles);
  std::vector<ilg::LidarPoint> deskewed = obstacles;
  ilg::Deskewer deskewer;
  deskewer.deskew(raw, ilg::measurePointTimes(raw), {{0.0, start}, {spec.sweepPeriod(), end}},
                  reinterpret_cast<uint8_t*>(deskewed.data()));
  pose->sensor_in_base = mount.baseToSensor();
  pose->sensor_in_fixed = start;
  return deskewed;
}

const TrackedObject* nearest(const std::vector<TrackedObject>& objects, const Eigen::Vector2d& p, double max_d) {
  const TrackedObject* best = nullptr;
  double best_d = max_d;
  for (const TrackedObject& o : objects) {
    const double d = (o.box.centre - p).norm();
    if (d < best_d) best_d = d, best = &o;
  }
  return best;
}

struct Accuracy {
  double speed_rms = 0.0, heading_rms_deg = 0.0, position_rms = 0.0;
  int evaluated = 0, missing = 0;
  double occluded_speed_max = 0.0;
  int occluded_missing = 0;
  bool stopped_ok = true;
};

/// Tracks @p scans scans of the scene and measures the last output against the truth.
Accuracy runScenario(const std::vector<SimCar>& cars, const std::vector<ilg::PrismObstacle>& walls, const Ego& ego,
                     int scans, const char* name) {
  std::mt19937_64 rng(42);
  ilg::Clusterer clusterer;
  Tracker tracker;
  for (int k = 0; k < scans; ++k) {
    ilg::SweepPose pose;
    const std::vector<ilg::LidarPoint> points = simulate(cars, walls, ego, k, rng, &pose);
    const ilg::ClusteringResult& clusters = clusterer.cluster(viewOf(points), pose);
    tracker.update(k * kScanNs, clusters.objects);
  }
  const double t = 0.1 * (scans - 1);
  Accuracy acc;
  double se2 = 0.0, he2 = 0.0, pe2 = 0.0;
  std::printf("[%s] after %d scans (%.1f s): %zu tracks\n", name, scans, t, tracker.objects().size());
  for (std::size_t i = 0; i < cars.size(); ++i) {
    const SimCar& car = cars[i];
    const Eigen::Vector2d truth = car.at(t);
    const TrackedObject* o = nearest(tracker.objects(), truth, 2.5);
    if (o == nullptr) {
      std::printf("  car %zu at (%.1f, %.1f) %.0f m/s: NOT TRACKED\n", i, truth.x(), truth.y(), car.speed);
      if (car.occluded) {
        ++acc.occluded_missing;
      } else {
        ++acc.missing;
      }
      continue;
    }
    const double speed_err = o->speed() - car.speed;
    // A stopped car's front cannot be told from its back: its heading is compared modulo 180 deg.
    double heading_err = ilg::wrapAngle(o->box.yaw - car.yaw);
    if (car.speed == 0.0) heading_err = std::remainder(heading_err, kPi);
    const double pos_err = (o->box.centre - truth).norm();
    const double range = (truth - ego.baseAt(t).translation().head<2>()).norm();
    std::printf("  car %zu range %4.1f m %s: speed %5.2f (truth %4.1f) heading err %6.2f deg pos err %.2f m %s%s\n", i,
                range, car.occluded ? "(occluded)" : "          ", o->speed(), car.speed, heading_err / kDeg, pos_err,
                o->moving ? "moving" : "stopped",
                car.speed == 0.0 && (o->moving || o->speed() >= 0.3) ? "  <-- stopped car not stopped" : "");
    if (car.speed == 0.0 && (o->moving || o->speed() >= 0.3)) acc.stopped_ok = false;
    if (car.speed > 0.0) {
      EXPECT_TRUE(o->moving) << name << " car " << i;
    }
    if (car.occluded) {
      acc.occluded_speed_max = std::max(acc.occluded_speed_max, std::abs(speed_err));
      continue;
    }
    se2 += speed_err * speed_err;
    he2 += heading_err * heading_err;
    pe2 += pos_err * pos_err;
    ++acc.evaluated;
  }
  if (acc.evaluated > 0) {
    acc.speed_rms = std::sqrt(se2 / acc.evaluated);
    acc.heading_rms_deg = std::sqrt(he2 / acc.evaluated) / kDeg;
    acc.position_rms = std::sqrt(pe2 / acc.evaluated);
  }
  std::printf("[%s] fully visible cars: %d, speed RMS %.3f m/s, heading RMS %.2f deg, position RMS %.3f m\n", name,
              acc.evaluated, acc.speed_rms, acc.heading_rms_deg, acc.position_rms);
  return acc;
}

/// Eight fully visible cars from 0 to 20 m/s at 5..40 m, headings all round, plus one that another car hides for a
/// while; a wall along the far side of the street.
std::vector<SimCar> streetCars() {
  return {
      {{12.0, -3.5}, 0.0, 10.0},         // same direction, overtaking lane
      {{30.0, 3.5}, kPi, 15.0},          // oncoming
      {{-10.0, -7.0}, 0.0, 20.0},        // fast, passing the ego
      {{8.0, 8.0}, 0.5 * kPi, 0.0},      // parked across
      {{-20.0, 3.5}, 0.0, 0.0},          // stopped behind
      {{20.0, 20.0}, -0.75 * kPi, 5.0},  // diagonal, approaching
      {{-35.0, -3.5}, 0.0, 8.0},         // far behind
      {{-5.0, 25.0}, -0.5 * kPi, 12.0},  // crossing from the left
      {{33.0, -7.0}, 0.0, 6.0, true},    // hidden by car 0 for a while
  };
}

std::vector<ilg::PrismObstacle> streetWalls() {
  return {ilg::PrismObstacle::wall({-60.0, -12.0}, {60.0, -12.0}, 0.5, 8.0, 0.0, 1001)};
}

}  // namespace

// ---------------------------------------------------------------- accuracy against the simulator's truth

TEST(TrackingAccuracy, StaticEgo) {
  const Accuracy acc = runScenario(streetCars(), streetWalls(), Ego{}, 10, "static ego");
  EXPECT_EQ(acc.missing, 0);
  EXPECT_EQ(acc.occluded_missing, 0);
  EXPECT_LE(acc.speed_rms, 0.5);
  EXPECT_LE(acc.heading_rms_deg, 5.0);
  EXPECT_LE(acc.occluded_speed_max, 1.5);
  EXPECT_TRUE(acc.stopped_ok);
}

TEST(TrackingAccuracy, MovingEgo) {
  Ego ego;
  ego.start = {-5.0, 0.0};
  ego.speed = 10.0;
  const Accuracy acc = runScenario(streetCars(), streetWalls(), ego, 10, "ego at 10 m/s");
  EXPECT_EQ(acc.missing, 0);
  EXPECT_LE(acc.speed_rms, 0.5);
  EXPECT_LE(acc.heading_rms_deg, 5.0);
  EXPECT_TRUE(acc.stopped_ok);
}

TEST(TrackingAccuracy, NoisySensorWithDropouts) {
  // Range noise 4 cm and 20 % of the returns lost: still within the accuracy budget.
  std::mt19937_64 rng(3);
  ilg::LidarSpec spec = ilg::LidarSpec::vlp32c();
  spec.range_noise_sigma_m = 0.04;
  spec.dropout_probability = 0.2;
  const std::vector<SimCar> cars = streetCars();
  ilg::Clusterer clusterer;
  Tracker tracker;
  const ilg::LidarMount mount;
  for (int k = 0; k < 10; ++k) {
    ilg::LidarWorld world;
    for (std::size_t i = 0; i < cars.size(); ++i) {
      ilg::BoxObstacle box;
      box.center_xy = cars[i].at(0.1 * k);
      box.yaw_rad = cars[i].yaw;
      box.velocity_xy = cars[i].velocity();
      box.object_id = static_cast<int32_t>(i);
      world.addBox(box);
    }
    const Eigen::Isometry3d sensor = mount.sensorInWorld(Eigen::Isometry3d::Identity());
    std::vector<ilg::LidarPoint> all, points;
    ilg::scan(spec, sensor, world, rng, all);
    for (const ilg::LidarPoint& p : all) {
      if (p.label == ilg::PointLabel::kRoadUser) points.push_back(p);
    }
    const ilg::SweepPose pose = ilg::SweepPose::fromBase(Eigen::Isometry3d::Identity(), mount.baseToSensor());
    tracker.update(k * kScanNs, clusterer.cluster(viewOf(points), pose).objects);
  }
  double se2 = 0.0, he2 = 0.0;
  int n = 0;
  for (const SimCar& car : cars) {
    if (car.occluded) continue;
    const TrackedObject* o = nearest(tracker.objects(), car.at(0.9), 2.5);
    ASSERT_NE(o, nullptr);
    double he = ilg::wrapAngle(o->box.yaw - car.yaw);
    if (car.speed == 0.0) {
      he = std::remainder(he, kPi);
      EXPECT_FALSE(o->moving);
      EXPECT_LT(o->speed(), 0.3);
    }
    std::printf("  car at (%5.1f, %5.1f): speed %5.2f (truth %4.1f), heading error %5.2f deg\n", car.at(0.9).x(),
                car.at(0.9).y(), o->speed(), car.speed, he / kDeg);
    se2 += (o->speed() - car.speed) * (o->speed() - car.speed);
    he2 += he * he;
    ++n;
  }
  const double speed_rms = std::sqrt(se2 / n), heading_rms = std::sqrt(he2 / n) / kDeg;
  std::printf("[noisy, 20%% dropouts] speed RMS %.3f m/s, heading RMS %.2f deg over %d cars\n", speed_rms, heading_rms,
              n);
  EXPECT_LE(speed_rms, 0.5);
  EXPECT_LE(heading_rms, 5.0);
}

TEST(TrackingAccuracy, StoppedCarNeverFlickers) {
  // Parked cars seen for 5 s from a passing ego: never moving, speed always under 0.3 m/s.
  const std::vector<SimCar> cars = {{{15.0, 4.0}, 0.0, 0.0}, {{30.0, -4.5}, 0.3, 0.0}, {{8.0, 9.0}, 1.4, 0.0}};
  Ego ego;
  ego.speed = 5.0;
  std::mt19937_64 rng(9);
  ilg::Clusterer clusterer;
  Tracker tracker;
  int checked = 0;
  for (int k = 0; k < 50; ++k) {
    ilg::SweepPose pose;
    const std::vector<ilg::LidarPoint> points = simulate(cars, {}, ego, k, rng, &pose);
    tracker.update(k * kScanNs, clusterer.cluster(viewOf(points), pose).objects);
    for (const TrackedObject& o : tracker.objects()) {
      EXPECT_FALSE(o.moving) << "scan " << k << " track " << o.id;
      EXPECT_LT(o.speed(), 0.3) << "scan " << k << " track " << o.id;
      ++checked;
    }
  }
  EXPECT_GT(checked, 100);
}

// ---------------------------------------------------------------- tracker logic on synthetic detections

namespace {

/// A fully seen car at @p centre, heading @p yaw (the detection knows it modulo pi only).
Detection carDetection(const Eigen::Vector2d& centre, double yaw, double time_offset = 0.0) {
  Detection d;
  d.observed.centre = centre;
  d.observed.yaw = std::remainder(yaw, kPi);
  d.observed.length = 4.5;
  d.observed.width = 1.8;
  d.box = d.observed;
  d.viewpoint = centre + Eigen::Vector2d(-10.0, -10.0);
  d.height = 1.5;
  d.cls = ilg::ObjectClass::Car;
  d.time_offset = time_offset;
  d.num_points = 200;
  return d;
}

}  // namespace

TEST(TrackingParams, ValidateNamesTheField) {
  EXPECT_NO_THROW(TrackingParams().validate());
  auto expectField = [](TrackingParams p, const std::string& field) {
    try {
      p.validate();
      ADD_FAILURE() << "no throw for " << field;
    } catch (const ilg::InvalidArgument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  TrackingParams p;
  p.accel_sigma = 0.0;
  expectField(p, "accel_sigma");
  p = TrackingParams();
  p.birth_hits = 0;
  expectField(p, "birth_hits");
  p = TrackingParams();
  p.max_misses = 0;
  expectField(p, "max_misses");
  p = TrackingParams();
  p.stopped_speed = 2.0 * p.moving_speed;
  expectField(p, "stopped_speed");
  p = TrackingParams();
  p.max_time_gap_ns = 0;
  expectField(p, "max_time_gap_ns");
  p = TrackingParams();
  p.gate_chi2 = std::numeric_limits<double>::quiet_NaN();
  expectField(p, "gate_chi2");
  p = TrackingParams();
  p.size_grow_gain = 1.5;
  expectField(p, "size_grow_gain");
  p = TrackingParams();
  p.truck_length = 0.0;
  expectField(p, "truck_length");
  p = TrackingParams();
  p.car_width = 6.0;
  expectField(p, "car_width");
  p = TrackingParams();
  p.closing_view_angle = std::numeric_limits<double>::infinity();
  expectField(p, "closing_view_angle");
  p = TrackingParams();
  p.position_sigma = -1.0;
  EXPECT_THROW(Tracker{p}, ilg::InvalidArgument);
}

TEST(Tracking, BirthAfterNHitsThenStableId) {
  TrackingParams params;
  params.birth_hits = 3;
  Tracker tracker(params);
  int32_t id = 0;
  for (int k = 0; k < 10; ++k) {
    const ilg::TrackerReport r = tracker.update(k * kScanNs, {carDetection({10.0 + 0.5 * k, 2.0}, 0.0)});
    if (k < 2) {
      EXPECT_TRUE(tracker.objects().empty()) << k;
      continue;
    }
    ASSERT_EQ(tracker.objects().size(), 1u) << k;
    if (k == 2) {
      EXPECT_EQ(r.confirmed, 1u);
      id = tracker.objects()[0].id;
      EXPECT_GT(id, 0);
    }
    EXPECT_EQ(tracker.objects()[0].id, id);
    EXPECT_EQ(tracker.objects()[0].hits, static_cast<uint32_t>(k + 1));
    EXPECT_NEAR(tracker.objects()[0].age, 0.1 * k, 1e-9);
  }
  const TrackedObject& o = tracker.objects()[0];
  EXPECT_NEAR(o.velocity.x(), 5.0, 0.05);
  EXPECT_NEAR(o.velocity.y(), 0.0, 0.05);
  EXPECT_EQ(o.cls, ilg::ObjectClass::Car);
  EXPECT_DOUBLE_EQ(o.quality, 1.0);
  EXPECT_TRUE(o.moving);
  // The covariance is a proper one.
  EXPECT_TRUE(o.covariance.isApprox(o.covariance.transpose()));
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d>(o.covariance).eigenvalues().minCoeff(), 0.0);
}

TEST(Tracking, EmptyScansAgeThenKillTracks) {
  TrackingParams params;
  params.max_misses = 4;
  Tracker tracker(params);
  int k = 0;
  for (; k < 5; ++k) tracker.update(k * kScanNs, {carDetection({10.0 + k, 0.0}, 0.0)});
  ASSERT_EQ(tracker.objects().size(), 1u);
  double last_quality = tracker.objects()[0].quality;
  // Coasting: predicted forward at its speed, quality falling, until the 4th miss deletes it.
  for (int miss = 1; miss <= 4; ++miss, ++k) {
    ilg::TrackerReport r;
    EXPECT_NO_THROW(r = tracker.update(k * kScanNs, {}));
    if (miss < 4) {
      ASSERT_EQ(tracker.objects().size(), 1u) << miss;
      EXPECT_LT(tracker.objects()[0].quality, last_quality);
      last_quality = tracker.objects()[0].quality;
      EXPECT_NEAR(tracker.objects()[0].box.centre.x(), 10.0 + k, 0.1);
    } else {
      EXPECT_TRUE(tracker.objects().empty());
      EXPECT_EQ(r.deleted, 1u);
    }
  }
  // A tentative track dies sooner.
  tracker.update(k++ * kScanNs, {carDetection({0.0, 0.0}, 0.0)});
  EXPECT_EQ(tracker.numTracks(), 1u);
  tracker.update(k++ * kScanNs, {});
  tracker.update(k++ * kScanNs, {});
  EXPECT_EQ(tracker.numTracks(), 0u);
}

TEST(Tracking, TimeGoingBackwardsResets) {
  Tracker tracker;
  EXPECT_EQ(tracker.update(1000 * kScanNs, {carDetection({5.0, 5.0}, 0.0)}).status, TrackerStatus::FirstUpdate);
  for (int k = 1; k < 5; ++k) {
    EXPECT_EQ(tracker.update((1000 + k) * kScanNs, {carDetection({5.0, 5.0}, 0.0)}).status, TrackerStatus::Ok);
  }
  ASSERT_EQ(tracker.objects().size(), 1u);
  const int32_t old_id = tracker.objects()[0].id;
  const ilg::TrackerReport r = tracker.update(999 * kScanNs, {carDetection({5.0, 5.0}, 0.0)});  // bag looped
  EXPECT_EQ(r.status, TrackerStatus::ResetTimeBackwards);
  EXPECT_STREQ(ilg::toString(r.status), "reset: time went backwards");
  EXPECT_EQ(r.cleared_tracks, 1u);
  EXPECT_TRUE(tracker.objects().empty());  // the detection starts a new, tentative track
  EXPECT_EQ(tracker.numTracks(), 1u);
  for (int k = 1; k < 3; ++k) tracker.update((999 + k) * kScanNs, {carDetection({5.0, 5.0}, 0.0)});
  ASSERT_EQ(tracker.objects().size(), 1u);
  EXPECT_GT(tracker.objects()[0].id, old_id);  // ids are never reused
}

TEST(Tracking, TimeGapResetsAndEqualStampIsAccepted) {
  TrackingParams params;
  params.max_time_gap_ns = 500000000;
  Tracker tracker(params);
  for (int k = 0; k < 4; ++k) tracker.update(k * kScanNs, {carDetection({5.0, 5.0}, 0.0)});
  ASSERT_EQ(tracker.objects().size(), 1u);
  const ilg::TrackerReport same = tracker.update(3 * kScanNs, {carDetection({5.0, 5.0}, 0.0)});
  EXPECT_EQ(same.status, TrackerStatus::Ok);
  EXPECT_EQ(same.dt, 0.0);
  EXPECT_EQ(tracker.objects().size(), 1u);
  const ilg::TrackerReport r = tracker.update(3 * kScanNs + 600000000, {});
  EXPECT_EQ(r.status, TrackerStatus::ResetTimeGap);
  EXPECT_EQ(r.cleared_tracks, 1u);
  EXPECT_EQ(tracker.numTracks(), 0u);
}

TEST(Tracking, MovingFlagHasHysteresis) {
  // 3 m/s, then 0.75 m/s (between the thresholds: still moving), then 0.2 m/s (stopped), then 0.75 again (still
  // stopped: it must exceed 1 m/s to move again).
  Tracker tracker;
  double x = 0.0;
  int k = 0;
  auto run = [&](double speed, int scans) {
    for (int i = 0; i < scans; ++i, ++k) {
      x += 0.1 * speed;
      tracker.update(k * kScanNs, {carDetection({x, 0.0}, 0.0)});
    }
    return tracker.objects().at(0);
  };
  EXPECT_TRUE(run(3.0, 30).moving);
  EXPECT_TRUE(run(0.75, 40).moving);
  EXPECT_FALSE(run(0.2, 40).moving);
  const TrackedObject o = run(0.75, 40);
  EXPECT_FALSE(o.moving);
  EXPECT_NEAR(o.speed(), 0.75, 0.1);
  EXPECT_TRUE(run(2.0, 30).moving);
}

TEST(Tracking, VelocityResolvesTheFrontOfTheBox) {
  // Driving towards -x: the L-shape says "heading 0 or 180 deg", the velocity says 180.
  Tracker tracker;
  for (int k = 0; k < 10; ++k) tracker.update(k * kScanNs, {carDetection({30.0 - 1.2 * k, -3.0}, 0.0)});
  ASSERT_EQ(tracker.objects().size(), 1u);
  const TrackedObject& o = tracker.objects()[0];
  EXPECT_NEAR(std::abs(ilg::wrapAngle(o.box.yaw - kPi)), 0.0, 1.0 * kDeg);
  EXPECT_NEAR(o.velocity.x(), -12.0, 0.1);
  // And the front is where it drives to.
  EXPECT_LT(o.box.front().x(), o.box.centre.x());
}

TEST(Tracking, HeadingFromVelocityFixesSwappedAxes) {
  // A cluster whose axes the clusterer got wrong by 90 deg (length across the motion): once it moves fast the
  // velocity turns the box and swaps its sides.
  Tracker tracker;
  for (int k = 0; k < 15; ++k) {
    Detection d = carDetection({0.8 * k, 10.0}, 0.5 * kPi);
    std::swap(d.observed.length, d.observed.width);
    d.box = d.observed;
    tracker.update(k * kScanNs, {d});
  }
  ASSERT_EQ(tracker.objects().size(), 1u);
  const TrackedObject& o = tracker.objects()[0];
  EXPECT_NEAR(std::abs(ilg::wrapAngle(o.box.yaw)), 0.0, 2.0 * kDeg);
  EXPECT_NEAR(o.box.length, 4.5, 0.1);
  EXPECT_NEAR(o.box.width, 1.8, 0.1);
}

TEST(Tracking, PointTimesWithinTheSweepAreAccountedFor) {
  // The car is seen 80 ms into each sweep: its measured position is 80 ms ahead of the stamp's.
  Tracker tracker;
  const double v = 15.0, tau = 0.08;
  for (int k = 0; k < 10; ++k) {
    const double t = 0.1 * k;
    tracker.update(k * kScanNs, {carDetection({v * (t + tau), 0.0}, 0.0, tau)});
  }
  ASSERT_EQ(tracker.objects().size(), 1u);
  EXPECT_NEAR(tracker.objects()[0].velocity.x(), v, 0.05);
  EXPECT_NEAR(tracker.objects()[0].box.centre.x(), v * 0.9, 0.05);  // the position at the stamp
}

TEST(Tracking, GateKeepsNearbyCarsApart) {
  // Two cars 3 m apart in adjacent lanes at different speeds: two tracks, each with its own speed.
  Tracker tracker;
  for (int k = 0; k < 15; ++k) {
    const double t = 0.1 * k;
    tracker.update(k * kScanNs, {carDetection({10.0 * t, 0.0}, 0.0), carDetection({2.0 + 14.0 * t, 3.0}, 0.0)});
  }
  ASSERT_EQ(tracker.objects().size(), 2u);
  for (const TrackedObject& o : tracker.objects()) {
    EXPECT_NEAR(o.speed(), o.box.centre.y() > 1.5 ? 14.0 : 10.0, 0.1);
  }
}

TEST(Tracking, NoAllocationOnceWarm) {
  Tracker tracker;
  std::vector<Detection> dets;
  for (int i = 0; i < 20; ++i) dets.push_back(carDetection({10.0 * i, 0.0}, 0.0));
  for (int k = 0; k < 5; ++k) {
    for (Detection& d : dets) d.observed.centre.y() += 0.5, d.box.centre.y() += 0.5;
    tracker.update(k * kScanNs, dets);
  }
  const std::size_t before = g_allocations.load();
  for (int k = 5; k < 10; ++k) {
    for (Detection& d : dets) d.observed.centre.y() += 0.5, d.box.centre.y() += 0.5;
    tracker.update(k * kScanNs, dets);
  }
  EXPECT_EQ(g_allocations.load() - before, 0u);
  EXPECT_EQ(tracker.objects().size(), 20u);
}

TEST(Tracking, NonFiniteDetectionsAreIgnored) {
  Tracker tracker;
  for (int k = 0; k < 5; ++k) {
    Detection bad = carDetection({5.0, 5.0}, 0.0);
    bad.observed.centre.x() = std::numeric_limits<double>::quiet_NaN();
    Detection bad_time = carDetection({-5.0, 5.0}, 0.0, std::numeric_limits<double>::infinity());
    const ilg::TrackerReport r = tracker.update(k * kScanNs, {bad, carDetection({20.0 + 0.5 * k, 0.0}, 0.0), bad_time});
    EXPECT_EQ(r.ignored, 2u);
  }
  ASSERT_EQ(tracker.objects().size(), 1u);
  EXPECT_TRUE(tracker.objects()[0].box.centre.allFinite());
  EXPECT_TRUE(tracker.objects()[0].covariance.allFinite());
}

TEST(Tracking, WalkingPedestrianHeadsWhereItWalks) {
  // A 0.6 m cluster has no usable shape: its box turns to its motion once it is moving.
  Tracker tracker;
  for (int k = 0; k < 20; ++k) {
    Detection d = carDetection({5.0, 0.15 * k}, 0.0);  // 1.5 m/s along +y
    d.observed.length = d.observed.width = 0.5;
    d.height = 1.7;
    d.cls = ilg::ObjectClass::Pedestrian;
    d.box = d.observed;
    d.box.length = d.box.width = 0.6;
    tracker.update(k * kScanNs, {d});
  }
  ASSERT_EQ(tracker.objects().size(), 1u);
  const TrackedObject& o = tracker.objects()[0];
  EXPECT_EQ(o.cls, ilg::ObjectClass::Pedestrian);
  EXPECT_TRUE(o.moving);
  EXPECT_NEAR(o.speed(), 1.5, 0.1);
  EXPECT_NEAR(ilg::wrapAngle(o.box.yaw - 0.5 * kPi), 0.0, 5.0 * kDeg);
}

namespace {

/// The rear face of a car 95 m ahead of an ego closing at 10 m/s, as a VLP-32C sees it there (returns 0.33 m apart):
/// a 0.1 m deep face whose seen part slides across the line of sight as returns come and go (issue 15's
/// parked_half_off: 0.6 to 1.2 m wide, its centre 0.45 m to the right in 0.4 s), or moving across it at @p speed.
std::vector<Detection> farFace(int scans, double speed, bool jitter) {
  const double slide[] = {0.19, 0.11, 0.02, -0.17, -0.25, -0.1, 0.05, 0.15, -0.05, -0.2};
  std::vector<Detection> out;
  for (int k = 0; k < scans; ++k) {
    Detection d;
    d.observed.centre = {25.0, 1.4 + (jitter ? slide[k % 10] : 0.0) + 0.1 * speed * k};
    d.observed.yaw = 0.0;
    d.observed.length = 0.1;
    d.observed.width = 1.0 + 0.02 * (k % 10);
    d.box = d.observed;
    d.viewpoint = {-70.0 + k, 3.5};
    d.height = 1.4;
    d.cls = ilg::ObjectClass::Unknown;
    d.num_points = 12;
    out.push_back(d);
  }
  return out;
}

}  // namespace

TEST(Tracking, AFarFaceWhoseReturnsComeAndGoIsNotMovingSideways) {
  // The centre of a face 95 m away is known across the line of sight only to the returns' spacing (range x azimuth
  // step): with that noise (azimuth_sigma, 0.2 deg) the slide is no motion; without it (azimuth_sigma 0, the tracker
  // before issue 15's fix) the parked car's track was flagged moving sideways and drifted out of its lane.
  auto run = [](const TrackingParams& p, double speed, bool jitter, int* first_moving) {
    Tracker tracker(p);
    const std::vector<Detection> faces = farFace(20, speed, jitter);
    double top = 0.0;
    *first_moving = -1;
    for (int k = 0; k < 20; ++k) {
      tracker.update(k * kScanNs, {faces[static_cast<std::size_t>(k)]});
      for (const TrackedObject& o : tracker.objects()) {
        if (o.moving && *first_moving < 0) *first_moving = k;
        top = std::max(top, o.speed());
      }
    }
    return top;
  };
  int first = -1;
  TrackingParams before;
  before.azimuth_sigma = 0.0;
  run(before, 0.0, true, &first);
  EXPECT_GE(first, 0) << "the cause: without cross-range noise the slide is motion";
  const double top = run(TrackingParams(), 0.0, true, &first);
  EXPECT_EQ(first, -1) << "flagged moving at scan " << first << " (top speed " << top << " m/s)";
  // A car really crossing the line of sight there at 5 m/s still becomes moving, within a second.
  run(TrackingParams(), 5.0, true, &first);
  EXPECT_GE(first, 0);
  EXPECT_LE(first, 10);
  TrackingParams bad;
  bad.azimuth_sigma = -0.1;
  EXPECT_THROW(bad.validate(), ilg::InvalidArgument);
}

TEST(Tracking, ACarSeenOnlyFromBehindIsMovingFromItsConfirmation) {
  // Issue 15 (ground_slope): a car 25 m ahead on the next lane at 6 m/s, the ego following at 8 m/s, seen from
  // behind: its rear face (1.8 m) and 0.3 m of its side, the 4.2 m rest of its length guessed from the car prior.
  // While the box grows from the same corner, the guess is an offset that stays, not noise: the speed is known from
  // the rear face's motion. Before the fix the guess counted as 1.05 m of centre noise in every scan, the velocity
  // sigma was 7.6 m/s when the track was confirmed and it was flagged moving only at its sixth scan (k = 5).
  Tracker tracker;
  const double jitter[] = {0.03, -0.04, 0.02, 0.0, -0.03, 0.04, -0.01, 0.02, -0.02, 0.01};
  int first_moving = -1, confirmed = -1;
  for (int k = 0; k < 12; ++k) {
    const double t = 0.1 * k;
    const double rear = 25.0 + 6.0 * t + jitter[k % 10];
    Detection d;
    d.observed.centre = {rear + 0.15, -3.5};
    d.observed.yaw = 0.0;
    d.observed.length = 0.3;
    d.observed.width = 1.8;
    d.box = d.observed;
    d.viewpoint = {8.0 * t, 0.0};
    d.height = 1.5;
    d.cls = ilg::ObjectClass::Car;
    d.num_points = 150;
    tracker.update(k * kScanNs, {d});
    if (tracker.objects().empty()) continue;
    const TrackedObject& o = tracker.objects().at(0);
    if (confirmed < 0) confirmed = k;
    if (o.moving && first_moving < 0) first_moving = k;
    EXPECT_NEAR(o.box.centre.x(), 25.0 + 6.0 * t + 2.25, 0.35) << "scan " << k;  // the box on the rear face
  }
  EXPECT_EQ(confirmed, 2);
  EXPECT_GE(first_moving, 0);
  EXPECT_LE(first_moving, 3) << "flagged moving only at scan " << first_moving;
  EXPECT_NEAR(tracker.objects().at(0).speed(), 6.0, 0.3);
}

TEST(Tracking, ABoxGrownFromAnotherCornerEachScanKeepsItsGuessAsNoise) {
  // The same car with the sensor alternately behind and ahead of it (the box grown from its rear, then its front):
  // there the guessed length is an error of the centre that changes from scan to scan, and it must not read as
  // motion (the track of a parked car stays stopped).
  Tracker tracker;
  bool moved = false;
  for (int k = 0; k < 20; ++k) {
    Detection d;
    const bool behind = k % 2 == 0;
    // A 4.0 m car (the prior says 4.5): the seen end face, 0.3 m of the side.
    d.observed.centre = {behind ? 25.0 + 0.15 : 29.0 - 0.15, -3.5};
    d.observed.yaw = 0.0;
    d.observed.length = 0.3;
    d.observed.width = 1.8;
    d.box = d.observed;
    d.viewpoint = {behind ? 0.0 : 54.0, 0.0};
    d.height = 1.5;
    d.cls = ilg::ObjectClass::Car;
    d.num_points = 150;
    tracker.update(k * kScanNs, {d});
    for (const TrackedObject& o : tracker.objects()) moved = moved || o.moving;
  }
  EXPECT_FALSE(moved);
}
