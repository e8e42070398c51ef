#include "interaction_lane_grid/core/sim/lidar_model.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <random>
#include <vector>

#include "interaction_lane_grid/core/common/errors.hpp"
#include "interaction_lane_grid/core/sim/lidar_world.hpp"

namespace ilg = interaction_lane_grid::core;
using ilg::BoxObstacle;
using ilg::GroundModel;
using ilg::LidarPoint;
using ilg::LidarSpec;
using ilg::LidarWorld;
using ilg::PointLabel;
using ilg::PrismObstacle;
using ilg::RoadProfile;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
constexpr double kHeight = 1.85;

Eigen::Vector3d worldPoint(const ilg::SensorPoseAtTime& pose, const LidarPoint& p) {
  return pose(p.time) * Eigen::Vector3d(p.x, p.y, p.z);
}

double rangeOf(const LidarPoint& p) { return std::sqrt(double(p.x) * p.x + double(p.y) * p.y + double(p.z) * p.z); }

LidarSpec noiseless(LidarSpec spec) {
  spec.range_noise_sigma_m = 0.0;
  spec.dropout_probability = 0.0;
  return spec;
}

std::vector<LidarPoint> runScan(const LidarSpec& spec, const ilg::SensorPoseAtTime& pose, const LidarWorld& world,
                                std::uint64_t seed, bool organized = false, ilg::ScanStats* stats = nullptr) {
  std::mt19937_64 rng(seed);
  std::vector<LidarPoint> out;
  ilg::ScanOptions options;
  options.organized = organized;
  const ilg::ScanStats s = ilg::scan(spec, pose, world, rng, out, options);
  if (stats != nullptr) *stats = s;
  return out;
}

/// Rings whose beam reaches flat ground within the spec's range from height h.
std::vector<bool> groundRings(const LidarSpec& spec, double h) {
  std::vector<bool> hits;
  for (double e : spec.elevations_rad) {
    const double range = e < 0.0 ? h / std::sin(-e) : 1e9;
    hits.push_back(range >= spec.min_range_m && range <= spec.max_range_m);
  }
  return hits;
}

bool sameBits(const LidarPoint& a, const LidarPoint& b) {
  return std::memcmp(&a.x, &b.x, 4) == 0 && std::memcmp(&a.y, &b.y, 4) == 0 && std::memcmp(&a.z, &b.z, 4) == 0 &&
         std::memcmp(&a.intensity, &b.intensity, 4) == 0 && a.ring == b.ring && std::memcmp(&a.time, &b.time, 4) == 0 &&
         a.label == b.label && a.object_id == b.object_id;
}

/// Checks an organised noiseless scan ray by ray against LidarWorld::castRay (no culling), every @p stride columns;
/// returns the number of hits compared.
std::size_t compareWithBruteForce(const LidarSpec& spec, const ilg::SensorPoseAtTime& pose, const LidarWorld& world,
                                  const std::vector<LidarPoint>& points, std::size_t stride) {
  EXPECT_EQ(points.size(), spec.raysPerScan());
  std::size_t compared_hits = 0;
  for (std::size_t c = 0; c < spec.columns(); c += stride) {
    const double t = spec.columnTime(c);
    const Eigen::Isometry3d sensor = pose(t);
    const double a = spec.columnAzimuth(c);
    for (std::size_t r = 0; r < spec.rings(); ++r) {
      const double e = spec.elevations_rad[r];
      const Eigen::Vector3d dir_s(std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e));
      const auto hit = world.castRay(sensor.translation(), sensor.linear() * dir_s, spec.max_range_m, t);
      const LidarPoint& p = points[c * spec.rings() + r];
      EXPECT_EQ(p.ring, r);
      const bool in_range = hit && hit->range_m >= spec.min_range_m;
      EXPECT_EQ(in_range, !std::isnan(p.x)) << "column " << c << " ring " << r;
      if (!in_range) {
        EXPECT_EQ(p.label, PointLabel::kNone);
        continue;
      }
      if (std::isnan(p.x)) continue;  // already reported
      ++compared_hits;
      EXPECT_NEAR(rangeOf(p), hit->range_m, 1e-4 * hit->range_m + 1e-4);
      EXPECT_EQ(p.label, hit->label);
      EXPECT_EQ(p.object_id, hit->object_id);
    }
    if (::testing::Test::HasFailure()) break;  // one bad column is enough to read
  }
  return compared_hits;
}

BoxObstacle truckAhead(std::int32_t id) {
  BoxObstacle b;  // front face at x = 10, taller than the sensor: no roof hits
  b.center_xy = {12.0, 0.0};
  b.length_m = 4.0;
  b.width_m = 2.0;
  b.height_m = 3.0;
  b.object_id = id;
  return b;
}

}  // namespace

// ---------------------------------------------------------------- specs

TEST(LidarSpec, Vlp32cTable) {
  const LidarSpec s = LidarSpec::vlp32c();
  ASSERT_EQ(s.rings(), 32u);
  EXPECT_EQ(s.columns(), 1800u);
  EXPECT_EQ(s.raysPerScan(), 57600u);
  EXPECT_NEAR(s.elevations_rad.front(), -25.0 * kDeg, 1e-12);
  EXPECT_NEAR(s.elevations_rad[1], -15.639 * kDeg, 1e-12);
  EXPECT_NEAR(s.elevations_rad[20], 0.0, 1e-12);
  EXPECT_NEAR(s.elevations_rad.back(), 15.0 * kDeg, 1e-12);
  EXPECT_TRUE(std::is_sorted(s.elevations_rad.begin(), s.elevations_rad.end()));
  EXPECT_DOUBLE_EQ(s.sweepPeriod(), 0.1);
  EXPECT_NEAR(s.columnTime(1), 0.1 / 1800.0, 1e-15);
  EXPECT_LT(s.columnTime(1799), 0.1);
  EXPECT_DOUBLE_EQ(s.max_range_m, 100.0);
  EXPECT_DOUBLE_EQ(s.range_noise_sigma_m, 0.02);
  // Clockwise from behind.
  EXPECT_NEAR(s.columnAzimuth(0), kPi, 1e-12);
  EXPECT_NEAR(s.columnAzimuth(900), 0.0, 1e-12);
  EXPECT_NO_THROW(s.validate());
}

TEST(LidarSpec, Vlp16AndHdl64e) {
  const LidarSpec v = LidarSpec::vlp16();
  ASSERT_EQ(v.rings(), 16u);
  for (std::size_t r = 0; r < 16; ++r) EXPECT_NEAR(v.elevations_rad[r], (-15.0 + 2.0 * r) * kDeg, 1e-12);
  EXPECT_EQ(v.columns(), 1800u);
  // Ring 1 (-13 deg) is laser id 2, ring 8 (+1 deg) laser id 1.
  EXPECT_NEAR(v.firingTime(0, 1), 2 * 2.304e-6, 1e-12);
  EXPECT_NEAR(v.firingTime(0, 8), 2.304e-6, 1e-12);
  EXPECT_NEAR(v.firingTime(0, 0), 0.0, 1e-12);

  const LidarSpec h = LidarSpec::hdl64e();
  ASSERT_EQ(h.rings(), 64u);
  EXPECT_EQ(h.columns(), 2083u);
  EXPECT_NEAR(h.elevations_rad.front(), -24.9 * kDeg, 1e-9);
  EXPECT_NEAR(h.elevations_rad.back(), 2.0 * kDeg, 1e-9);
  EXPECT_TRUE(std::is_sorted(h.elevations_rad.begin(), h.elevations_rad.end()));
  EXPECT_GT(h.raysPerScan(), 130000u);
}

TEST(LidarSpec, FromDegreesSortsRingsAndOffsets) {
  const LidarSpec s = LidarSpec::fromDegrees("x", {5.0, -10.0, 0.0}, 1.0, 20.0, 0.1, 50.0, {1e-6, 2e-6, 3e-6});
  ASSERT_EQ(s.rings(), 3u);
  EXPECT_NEAR(s.elevations_rad[0], -10.0 * kDeg, 1e-12);
  EXPECT_NEAR(s.ring_time_offsets_s[0], 2e-6, 1e-15);
  EXPECT_NEAR(s.ring_time_offsets_s[2], 1e-6, 1e-15);
  EXPECT_EQ(s.columns(), 360u);
  EXPECT_NEAR(s.columnTime(180), 0.025, 1e-12);
}

TEST(LidarSpec, BadInputThrows) {
  LidarSpec s = LidarSpec::vlp32c();
  s.elevations_rad.clear();
  EXPECT_THROW(s.validate(), ilg::InvalidArgument);
  EXPECT_THROW(LidarSpec::fromDegrees("e", {}, 0.2, 10.0, 0.5, 100.0), ilg::InvalidArgument);
  for (double bad : {0.0, -5.0}) {
    s = LidarSpec::vlp32c();
    s.max_range_m = bad;
    EXPECT_THROW(s.validate(), ilg::InvalidArgument);
    s = LidarSpec::vlp32c();
    s.azimuth_step_rad = bad;
    EXPECT_THROW(s.validate(), ilg::InvalidArgument);
    s = LidarSpec::vlp32c();
    s.rotation_rate_hz = bad;
    EXPECT_THROW(s.validate(), ilg::InvalidArgument);
  }
  s = LidarSpec::vlp32c();
  std::swap(s.elevations_rad[0], s.elevations_rad[1]);
  EXPECT_THROW(s.validate(), ilg::InvalidArgument);
  s = LidarSpec::vlp32c();
  s.dropout_probability = 1.5;
  EXPECT_THROW(s.validate(), ilg::InvalidArgument);
  s = LidarSpec::vlp32c();
  s.range_noise_sigma_m = -0.1;
  EXPECT_THROW(s.validate(), ilg::InvalidArgument);
  s = LidarSpec::vlp32c();
  s.ring_time_offsets_s = {0.0};
  EXPECT_THROW(s.validate(), ilg::InvalidArgument);

  // scan() validates too.
  s = LidarSpec::vlp32c();
  s.azimuth_step_rad = 0.0;
  LidarWorld world;
  std::mt19937_64 rng(1);
  std::vector<LidarPoint> out;
  EXPECT_THROW(ilg::scan(s, ilg::planarPose(0, 0, kHeight, 0), world, rng, out), ilg::InvalidArgument);
  EXPECT_THROW(ilg::linearSweep(Eigen::Isometry3d::Identity(), Eigen::Isometry3d::Identity(), 0.0),
               ilg::InvalidArgument);

  BoxObstacle b;
  b.length_m = -1.0;
  EXPECT_THROW(world.addBox(b), ilg::InvalidArgument);
  b = BoxObstacle();
  b.height_m = 0.0;
  EXPECT_THROW(world.addBox(b), ilg::InvalidArgument);
  b = BoxObstacle();
  b.width_m = std::nan("");
  EXPECT_THROW(world.addBox(b), ilg::InvalidArgument);
  PrismObstacle p;
  p.ring = {{0, 0}, {1, 0}};
  EXPECT_THROW(world.addPrism(p), ilg::InvalidArgument);
  p.ring = {{0, 0}, {1, 0}, {2, 0}};  // zero area
  EXPECT_THROW(world.addPrism(p), ilg::InvalidArgument);
  p.ring = {{0, 0}, {1, 0}, {1, 1}};
  p.height_m = -1.0;
  EXPECT_THROW(world.addPrism(p), ilg::InvalidArgument);
  EXPECT_TRUE(world.boxes().empty());
  EXPECT_TRUE(world.prisms().empty());

  GroundModel g;
  RoadProfile road;
  road.centre_line = {{0, 0}};
  EXPECT_THROW(g.addRoad(road), ilg::InvalidArgument);
  road.centre_line = {{0, 0}, {10, 0}};
  road.half_width_m = 0.0;
  EXPECT_THROW(g.addRoad(road), ilg::InvalidArgument);
}

// ---------------------------------------------------------------- flat ground geometry

TEST(LidarScan, FlatGroundEveryDownwardRingHits) {
  const LidarSpec spec = LidarSpec::vlp32c();
  const LidarWorld world;
  ilg::ScanStats stats;
  const auto points = runScan(spec, ilg::staticPose(ilg::planarPose(3, -2, kHeight, 0.4)), world, 7, false, &stats);
  const std::vector<bool> hitting = groundRings(spec, kHeight);
  const std::size_t n_hitting = std::count(hitting.begin(), hitting.end(), true);
  EXPECT_EQ(n_hitting, 17u);  // -25 .. -1.333 deg; -1 deg reaches the ground at 106 m
  EXPECT_EQ(points.size(), spec.columns() * n_hitting);
  EXPECT_EQ(stats.rays, spec.raysPerScan());
  EXPECT_EQ(stats.points, points.size());
  EXPECT_EQ(stats.dropouts, 0u);
  EXPECT_EQ(stats.points + stats.misses + stats.dropouts, stats.rays);
  std::vector<std::size_t> per_ring(spec.rings(), 0);
  for (const LidarPoint& p : points) {
    ASSERT_LT(p.ring, spec.rings());
    ++per_ring[p.ring];
    EXPECT_EQ(p.label, PointLabel::kGround);
    EXPECT_EQ(p.object_id, -1);
  }
  for (std::size_t r = 0; r < spec.rings(); ++r) EXPECT_EQ(per_ring[r], hitting[r] ? spec.columns() : 0u) << r;
}

TEST(LidarScan, GroundRangesMatchElevationWithinNoise) {
  const LidarSpec spec = LidarSpec::vlp32c();
  const double sigma = spec.range_noise_sigma_m;
  const auto points = runScan(spec, ilg::staticPose(ilg::planarPose(0, 0, kHeight, 0)), LidarWorld(), 11);
  ASSERT_FALSE(points.empty());
  std::size_t within_3_sigma = 0;
  double sum_error = 0.0;
  for (const LidarPoint& p : points) {
    const double e = spec.elevations_rad[p.ring];
    const double expected_horizontal = kHeight / std::tan(-e);
    const double horizontal = std::hypot(p.x, p.y);
    // Noise is along the beam: its horizontal share is cos(e).
    const double err = (horizontal - expected_horizontal) / std::cos(e);
    EXPECT_LT(std::fabs(err), 6.0 * sigma + 1e-3) << "ring " << p.ring;
    within_3_sigma += std::fabs(err) < 3.0 * sigma + 1e-4;
    sum_error += err;
    EXPECT_NEAR(p.z, rangeOf(p) * std::sin(e), 1e-3);  // the point lies on its beam
  }
  EXPECT_GT(double(within_3_sigma) / points.size(), 0.99);
  EXPECT_LT(std::fabs(sum_error / points.size()), 0.002);  // unbiased
}

TEST(LidarScan, ZeroNoiseGivesExactRanges) {
  const LidarSpec spec = noiseless(LidarSpec::vlp32c());
  const auto points = runScan(spec, ilg::staticPose(ilg::planarPose(0, 0, kHeight, 1.0)), LidarWorld(), 3);
  ASSERT_EQ(points.size(), 17u * 1800u);
  for (const LidarPoint& p : points) {
    const double expected = kHeight / std::sin(-spec.elevations_rad[p.ring]);
    ASSERT_NEAR(rangeOf(p), expected, 2e-6 * expected + 1e-6);
    ASSERT_NEAR(p.z, -kHeight, 1e-5);
  }
}

TEST(LidarScan, DropoutsRemoveTheExpectedShare) {
  LidarSpec spec = LidarSpec::vlp32c();
  spec.dropout_probability = 0.2;
  ilg::ScanStats stats;
  const auto points = runScan(spec, ilg::staticPose(ilg::planarPose(0, 0, kHeight, 0)), LidarWorld(), 5, false, &stats);
  const std::size_t hitting = spec.columns() * 17u;
  EXPECT_EQ(points.size(), hitting - stats.dropouts);
  EXPECT_EQ(stats.points + stats.misses + stats.dropouts, stats.rays);
  EXPECT_NEAR(double(stats.dropouts) / hitting, 0.2, 0.012);  // ~5 sigma of the binomial
}

// ---------------------------------------------------------------- obstacles

TEST(LidarScan, BoxFaceAtExpectedDistance) {
  const LidarSpec spec = LidarSpec::vlp32c();
  const double sigma = spec.range_noise_sigma_m;
  LidarWorld world;
  world.addBox(truckAhead(7));
  const auto points = runScan(spec, ilg::staticPose(ilg::planarPose(0, 0, kHeight, 0)), world, 9);
  std::size_t n = 0;
  std::size_t within_3_sigma = 0;
  for (const LidarPoint& p : points) {
    if (p.object_id != 7) continue;
    ++n;
    EXPECT_EQ(p.label, PointLabel::kRoadUser);
    EXPECT_LT(std::fabs(p.x - 10.0), 5.0 * sigma);
    within_3_sigma += std::fabs(p.x - 10.0) < 3.0 * sigma;
    EXPECT_LT(std::fabs(p.y), 1.0 + 5.0 * sigma);
    EXPECT_GT(p.z, -kHeight - 5.0 * sigma);
    EXPECT_LT(p.z, 3.0 - kHeight + 5.0 * sigma);
  }
  // ~11.4 deg wide (57 columns) x rings from -10.5 to +6.3 deg.
  EXPECT_GT(n, 800u);
  EXPECT_GT(double(within_3_sigma) / n, 0.99);
}

TEST(LidarScan, BoxHidesTheGroundBehindIt) {
  const LidarSpec spec = LidarSpec::vlp32c();
  const auto pose = ilg::staticPose(ilg::planarPose(0, 0, kHeight, 0));
  auto in_shadow = [](const LidarPoint& p) {
    return p.label == PointLabel::kGround && p.x > 10.2 && std::fabs(p.y) < 0.095 * p.x;
  };
  const auto open = runScan(spec, pose, LidarWorld(), 2);
  EXPECT_GT(std::count_if(open.begin(), open.end(), in_shadow), 300);  // control: the region has ground returns
  LidarWorld world;
  world.addBox(truckAhead(1));
  const auto hidden = runScan(spec, pose, world, 2);
  EXPECT_EQ(std::count_if(hidden.begin(), hidden.end(), in_shadow), 0);
}

TEST(LidarScan, OverhangLetsTheGroundBeSeenBelow) {
  const LidarSpec spec = noiseless(LidarSpec::vlp32c());
  LidarWorld world;
  BoxObstacle bridge;
  bridge.center_xy = {25.0, 0.0};
  bridge.length_m = 6.0;
  bridge.width_m = 40.0;
  bridge.height_m = 1.0;
  bridge.z_bottom_m = 4.5;
  bridge.label = PointLabel::kStatic;
  bridge.object_id = 50;
  world.addBox(bridge);
  const auto pose = ilg::staticPose(ilg::planarPose(0, 0, kHeight, 0));
  const auto points = runScan(spec, pose, world, 4);
  std::size_t deck = 0;
  std::size_t ground_below = 0;
  for (const LidarPoint& p : points) {
    const Eigen::Vector3d w = worldPoint(pose, p);
    if (p.object_id == 50) {
      ++deck;
      EXPECT_GE(w.z(), 4.5 - 1e-3);
      EXPECT_TRUE(bridge.contains(w, 0.0, 1e-3));
    }
    ground_below += p.label == PointLabel::kGround && w.x() > 22.0 && w.x() < 28.0 && std::fabs(w.y()) < 5.0;
  }
  EXPECT_GT(deck, 50u);
  EXPECT_GT(ground_below, 20u);
}

TEST(LidarScan, LabelsConsistentWithGeometry) {
  const LidarSpec spec = LidarSpec::vlp32c();
  const double tol = 5.0 * spec.range_noise_sigma_m;
  LidarWorld world(GroundModel::slope(0.03, 0.3));
  std::map<std::int32_t, BoxObstacle> boxes;
  std::mt19937_64 layout(123);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 25; ++i) {
    BoxObstacle b;
    b.center_xy = {40.0 * u(layout), 40.0 * u(layout)};
    if (b.center_xy.norm() < 6.0) continue;
    b.yaw_rad = kPi * u(layout);
    b.z_bottom_m = world.groundHeight(b.center_xy.x(), b.center_xy.y()) - 0.2;
    b.velocity_xy =
        i % 3 == 0 ? Eigen::Vector2d(15.0 * std::cos(b.yaw_rad), 15.0 * std::sin(b.yaw_rad)) : Eigen::Vector2d::Zero();
    b.object_id = 100 + i;
    world.addBox(b);
    boxes[b.object_id] = b;
  }
  PrismObstacle wall = PrismObstacle::wall({-30.0, 45.0}, {30.0, 45.0}, 0.3, 10.0, -3.0, 900);  // top above the sensor
  world.addPrism(wall);
  // Sensor driving at 10 m/s while turning.
  const auto pose = ilg::linearSweep(ilg::planarPose(0, 0, kHeight, 0.0), ilg::planarPose(1.0, 0.05, kHeight, 0.1),
                                     spec.sweepPeriod());
  const auto points = runScan(spec, pose, world, 17);
  std::map<PointLabel, std::size_t> counts;
  for (const LidarPoint& p : points) {
    const Eigen::Vector3d w = worldPoint(pose, p);
    ++counts[p.label];
    if (p.label == PointLabel::kGround) {
      ASSERT_NEAR(w.z(), world.groundHeight(w.x(), w.y()), tol);
      ASSERT_EQ(p.object_id, -1);
    } else if (p.label == PointLabel::kRoadUser) {
      ASSERT_EQ(boxes.count(p.object_id), 1u);
      ASSERT_TRUE(boxes[p.object_id].contains(w, p.time, tol)) << p.object_id;
    } else {
      ASSERT_EQ(p.label, PointLabel::kStatic);
      ASSERT_EQ(p.object_id, 900);
      ASSERT_NEAR(w.y(), 44.85, tol);  // the wall's near face
      ASSERT_LT(std::fabs(w.x()), 30.0 + tol);
    }
  }
  EXPECT_GT(counts[PointLabel::kGround], 10000u);
  EXPECT_GT(counts[PointLabel::kRoadUser], 500u);
  EXPECT_GT(counts[PointLabel::kStatic], 100u);
}

TEST(LidarScan, MovingBoxIsSeenWhereItIsAtFiringTime) {
  const LidarSpec spec = noiseless(LidarSpec::vlp32c());
  LidarWorld world;
  BoxObstacle car;
  car.center_xy = {15.0, -1.0};
  car.velocity_xy = {0.0, 20.0};  // crossing; seen around t = 0.05 s, i.e. 1 m further
  car.object_id = 3;
  world.addBox(car);
  const auto pose = ilg::staticPose(ilg::planarPose(0, 0, kHeight, 0));
  const auto points = runScan(spec, pose, world, 1);
  std::size_t n = 0;
  std::size_t outside_at_start = 0;
  for (const LidarPoint& p : points) {
    if (p.object_id != 3) continue;
    ++n;
    const Eigen::Vector3d w = worldPoint(pose, p);
    EXPECT_TRUE(car.contains(w, p.time, 1e-3));
    outside_at_start += !car.contains(w, 0.0, 0.05);
  }
  EXPECT_GT(n, 100u);
  EXPECT_GT(outside_at_start, n / 4);
}

// ---------------------------------------------------------------- ground models

TEST(GroundModel, SlopeAndKerbHeights) {
  const GroundModel flat = GroundModel::flat(0.4);
  EXPECT_DOUBLE_EQ(flat.height(12.0, -3.0), 0.4);
  EXPECT_TRUE(flat.isPlanar());

  const GroundModel east = GroundModel::slope(0.05, 0.0);
  EXPECT_NEAR(east.height(10.0, 3.0), 0.5, 1e-12);
  EXPECT_NEAR(east.height(-4.0, 99.0), -0.2, 1e-12);
  const GroundModel north = GroundModel::slope(0.05, kPi / 2, 1.0, {2.0, 2.0});
  EXPECT_NEAR(north.height(50.0, 12.0), 1.5, 1e-12);
  EXPECT_NEAR(north.planeNormal().dot(Eigen::Vector3d(0, 1, 0.05)), 0.0, 1e-12);

  GroundModel road_ground;
  RoadProfile road;
  road.centre_line = {{0.0, 0.0}, {50.0, 0.0}, {50.0, 50.0}};  // an L-shaped road
  road.half_width_m = 3.5;
  road.cross_slope = 0.02;
  road.kerb_height_m = 0.15;
  road_ground.addRoad(road);
  EXPECT_FALSE(road_ground.isPlanar());
  EXPECT_NEAR(road_ground.height(20.0, 0.0), 0.0, 1e-12);    // crown
  EXPECT_NEAR(road_ground.height(20.0, 2.0), -0.04, 1e-12);  // camber
  EXPECT_NEAR(road_ground.height(20.0, -3.49), -0.0698, 1e-12);
  EXPECT_NEAR(road_ground.height(20.0, 3.51), -0.07 + 0.15, 1e-12);  // sidewalk beyond the kerb
  EXPECT_NEAR(road_ground.height(20.0, -30.0), 0.08, 1e-12);
  EXPECT_NEAR(road_ground.height(52.0, 10.0), -0.04, 1e-12);  // second leg
  EXPECT_NEAR(road_ground.height(55.0, -5.0), 0.08, 1e-12);   // outside the corner (7.07 m away)

  // Two roads: the junction takes the lower surface, sidewalks elsewhere.
  RoadProfile cross = road;
  cross.centre_line = {{20.0, -30.0}, {20.0, 30.0}};
  road_ground.addRoad(cross);
  EXPECT_NEAR(road_ground.height(21.0, 10.0), -0.02, 1e-12);
  EXPECT_NEAR(road_ground.height(21.0, 2.0), -0.04, 1e-12);
  EXPECT_NEAR(road_ground.height(30.0, 20.0), 0.08, 1e-12);
}

TEST(GroundModel, CamberMarchMatchesTheEquivalentPlane) {
  // On one side of a straight crowned road the surface is the plane z = -s y: the robust march on the road model
  // must find the same hits as the closed form on that plane.
  const double s = 0.03;
  GroundModel road_ground;
  RoadProfile road;
  road.centre_line = {{-200.0, 0.0}, {200.0, 0.0}};
  road.half_width_m = 25.0;
  road.cross_slope = s;
  road.kerb_height_m = 0.15;
  road_ground.addRoad(road);
  const LidarWorld cambered(road_ground);
  const LidarWorld plane(GroundModel::slope(s, -kPi / 2));
  const Eigen::Vector3d origin(0.0, 1.0, kHeight);
  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> ux(-90.0, 90.0);
  std::uniform_real_distribution<double> uy(1.0, 20.0);
  for (int i = 0; i < 2000; ++i) {
    const Eigen::Vector3d target(ux(rng), uy(rng), 0.0);
    const Eigen::Vector3d dir = (Eigen::Vector3d(target.x(), target.y(), -s * target.y()) - origin).normalized();
    const auto a = cambered.castRay(origin, dir, 200.0);
    const auto b = plane.castRay(origin, dir, 200.0);
    ASSERT_TRUE(a && b);
    ASSERT_NEAR(a->range_m, b->range_m, 1e-3) << i;
    ASSERT_EQ(a->label, PointLabel::kGround);
  }
}

TEST(LidarScan, KerbScanPointsLieOnRoadSidewalkOrKerbFace) {
  const LidarSpec spec = noiseless(LidarSpec::vlp32c());
  GroundModel ground = GroundModel::slope(0.02, 0.0);
  RoadProfile road;
  road.centre_line = {{-120.0, 0.0}, {0.0, 0.0}, {120.0, 30.0}};
  road.half_width_m = 3.5;
  road.cross_slope = 0.025;
  road.kerb_height_m = 0.15;
  ground.addRoad(road);
  const LidarWorld world(ground);
  const auto pose = ilg::staticPose(ilg::planarPose(0.0, 1.5, kHeight, 0.0));
  ilg::ScanStats stats;
  const auto points = runScan(spec, pose, world, 8, false, &stats);
  std::size_t road_pts = 0;
  std::size_t sidewalk_pts = 0;
  std::size_t face_pts = 0;
  for (const LidarPoint& p : points) {
    ASSERT_EQ(p.label, PointLabel::kGround);
    const Eigen::Vector3d w = worldPoint(pose, p);
    const double d = ilg::distanceToPolyline(road.centre_line, w.head<2>());
    const double g = world.groundHeight(w.x(), w.y());
    if (std::fabs(w.z() - g) < 2e-3) {
      (d < road.half_width_m ? road_pts : sidewalk_pts)++;
    } else {
      // A kerb face: on the kerb line, between the road edge and the sidewalk top.
      const double base = ground.planeHeight(w.x(), w.y()) - road.cross_slope * road.half_width_m;
      ASSERT_NEAR(d, road.half_width_m, 2e-3) << w.transpose();
      ASSERT_GT(w.z(), base - 2e-3);
      ASSERT_LT(w.z(), base + road.kerb_height_m + 2e-3);
      ++face_pts;
    }
  }
  EXPECT_GT(road_pts, 3000u);
  EXPECT_GT(sidewalk_pts, 10000u);
  EXPECT_GT(face_pts, 50u);
}

TEST(LidarScan, CullingMatchesBruteForce) {
  // Tilted, moving, turning sensor; moving boxes; prisms (one concave); roads on a slope; an overhang.
  const LidarSpec spec = noiseless(LidarSpec::vlp32c());
  GroundModel ground = GroundModel::slope(0.01, 1.0);
  RoadProfile road;
  road.centre_line = {{-80.0, -2.0}, {10.0, 0.0}, {60.0, 40.0}};
  ground.addRoad(road);
  road.centre_line = {{5.0, -80.0}, {5.0, 80.0}};
  road.kerb_height_m = 0.12;
  ground.addRoad(road);
  LidarWorld world(ground);
  std::mt19937_64 layout(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 30; ++i) {
    BoxObstacle b;
    b.center_xy = {35.0 * u(layout), 35.0 * u(layout)};
    if (b.center_xy.norm() < 5.0) continue;
    b.yaw_rad = kPi * u(layout);
    b.z_bottom_m = -0.3;
    b.velocity_xy = {10.0 * u(layout), 10.0 * u(layout)};
    b.object_id = i;
    world.addBox(b);
  }
  BoxObstacle fast;  // behind, where the sweep starts and ends: 1.5 m from its mid-sweep position
  fast.center_xy = {-7.8, -1.6};
  fast.yaw_rad = 1.77;
  fast.velocity_xy = {-5.9, 29.4};
  fast.object_id = 60;
  world.addBox(fast);
  BoxObstacle branch;
  branch.center_xy = {-8.0, 6.0};
  branch.z_bottom_m = 3.0;
  branch.height_m = 0.5;
  branch.label = PointLabel::kStatic;
  branch.object_id = 77;
  world.addBox(branch);
  PrismObstacle building;
  building.ring = {{20, 20}, {40, 20}, {40, 40}, {35, 40}, {35, 25}, {20, 25}};  // L shape
  building.height_m = 12.0;
  building.z_bottom_m = -1.0;
  building.object_id = 200;
  world.addPrism(building);
  world.addPrism(PrismObstacle::wall({-50.0, -15.0}, {50.0, -15.0}, 0.3, 3.0, -2.0, 201));
  Eigen::Isometry3d start = ilg::planarPose(0.0, 0.0, kHeight, 0.2);
  start.linear() = start.linear() * Eigen::AngleAxisd(0.03, Eigen::Vector3d::UnitX()).toRotationMatrix() *
                   Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitY()).toRotationMatrix();
  Eigen::Isometry3d end = start;
  end.translation() += Eigen::Vector3d(1.5, 0.4, 0.02);
  end.linear() = Eigen::AngleAxisd(0.15, Eigen::Vector3d::UnitZ()).toRotationMatrix() * start.linear();
  const auto pose = ilg::linearSweep(start, end, spec.sweepPeriod());
  const auto points = runScan(spec, pose, world, 12, true);
  EXPECT_GT(compareWithBruteForce(spec, pose, world, points, 2), 15000u);
  std::map<std::int32_t, int> seen;
  for (const LidarPoint& p : points) ++seen[p.object_id];
  EXPECT_GT(seen.size(), 10u);  // many obstacles visible: the comparison is not vacuous
  EXPECT_GT(seen[200], 100);
  EXPECT_GT(seen[201], 100);
  EXPECT_GT(seen[60], 100);
}

TEST(LidarScan, CullingFollowsFastBoxesDuringTheSweep) {
  // Static sensor; boxes crossing at 30 m/s next to the seam (behind), where the sweep's first and last columns are
  // 0.1 s apart: the broad phase must cover each box's whole travel.
  const LidarSpec spec = noiseless(LidarSpec::vlp32c());
  LidarWorld world;
  for (int i = 0; i < 8; ++i) {
    BoxObstacle b;
    const double bearing = kPi + (i - 3.5) * 0.12;
    b.center_xy = (5.0 + i) * Eigen::Vector2d(std::cos(bearing), std::sin(bearing));
    b.velocity_xy = (i % 2 == 0 ? 30.0 : -30.0) * Eigen::Vector2d(-std::sin(bearing), std::cos(bearing));
    b.yaw_rad = bearing + kPi / 2;
    b.object_id = i;
    world.addBox(b);
  }
  const auto pose = ilg::staticPose(ilg::planarPose(0, 0, kHeight, 0));
  const auto points = runScan(spec, pose, world, 3, true);
  EXPECT_GT(compareWithBruteForce(spec, pose, world, points, 1), 20000u);
}

// ---------------------------------------------------------------- layout, determinism, motion

TEST(LidarScan, OrganizedLayoutMatchesDense) {
  LidarSpec spec = LidarSpec::vlp16();
  spec.dropout_probability = 0.1;
  LidarWorld world;
  world.addBox(truckAhead(4));
  const auto pose = ilg::staticPose(ilg::planarPose(0, 0, kHeight, 0));
  ilg::ScanStats s_org;
  ilg::ScanStats s_dense;
  const auto organized = runScan(spec, pose, world, 21, true, &s_org);
  const auto dense = runScan(spec, pose, world, 21, false, &s_dense);
  ASSERT_EQ(organized.size(), spec.raysPerScan());
  EXPECT_EQ(s_org.points, dense.size());
  EXPECT_EQ(s_org.dropouts, s_dense.dropouts);
  std::size_t k = 0;
  for (std::size_t i = 0; i < organized.size(); ++i) {
    const LidarPoint& p = organized[i];
    const std::size_t c = i / spec.rings();
    ASSERT_EQ(p.ring, i % spec.rings());
    ASSERT_NEAR(p.time, spec.firingTime(c, p.ring), 1e-7);
    if (std::isnan(p.x)) {
      ASSERT_TRUE(std::isnan(p.y) && std::isnan(p.z));
      ASSERT_EQ(p.label, PointLabel::kNone);
      ASSERT_EQ(p.object_id, -1);
      continue;
    }
    ASSERT_LT(k, dense.size());
    ASSERT_TRUE(sameBits(p, dense[k++]));
  }
  EXPECT_EQ(k, dense.size());
  // Dense points are column by column: time never decreases.
  for (std::size_t i = 1; i < dense.size(); ++i) {
    if (dense[i].ring > dense[i - 1].ring) continue;
    ASSERT_GT(dense[i].time, dense[i - 1].time - 1e-4f);
  }
}

TEST(LidarScan, SameSeedIsByteIdenticalOtherSeedDiffers) {
  LidarSpec spec = LidarSpec::vlp32c();
  spec.dropout_probability = 0.05;
  LidarWorld world(GroundModel::slope(0.02, 0.5));
  world.addBox(truckAhead(1));
  world.addPrism(PrismObstacle::wall({-20.0, -20.0}, {-20.0, 20.0}, 0.3, 3.0));
  const auto pose = ilg::linearSweep(ilg::planarPose(0, 0, kHeight, 0), ilg::planarPose(1, 0, kHeight, 0.02), 0.1);
  const auto a = runScan(spec, pose, world, 42);
  const auto b = runScan(spec, pose, world, 42);
  const auto c = runScan(spec, pose, world, 43);
  ASSERT_EQ(a.size(), b.size());
  ASSERT_FALSE(a.empty());
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(LidarPoint)), 0);
  for (std::size_t i = 0; i < a.size(); ++i) ASSERT_TRUE(sameBits(a[i], b[i])) << i;
  bool differs = a.size() != c.size();
  for (std::size_t i = 0; !differs && i < a.size(); ++i) differs = !sameBits(a[i], c[i]);
  EXPECT_TRUE(differs);

  // The generator advances by exactly 3 draws per ray.
  std::mt19937_64 used(42);
  std::mt19937_64 reference(42);
  std::vector<LidarPoint> out;
  ilg::scan(spec, pose, world, used, out);
  reference.discard(3 * spec.raysPerScan());
  EXPECT_EQ(used(), reference());
}

TEST(LidarScan, SweepMotionDisplacesLateColumns) {
  // Sensor driving +x at 20 m/s, wall 20 m behind: the scan starts and ends looking backwards, so the last column
  // sees the wall ~2 m farther than a static sensor would.
  const LidarSpec spec = noiseless(LidarSpec::vlp32c());
  LidarWorld world;
  world.addPrism(PrismObstacle::wall({-20.0, -40.0}, {-20.0, 40.0}, 0.3, 5.0, 0.0, 1));
  const auto still = ilg::staticPose(ilg::planarPose(0, 0, kHeight, 0));
  const auto moving = [](double t) { return ilg::planarPose(20.0 * t, 0, kHeight, 0); };
  const auto a = runScan(spec, still, world, 1, true);
  const auto b = runScan(spec, moving, world, 1, true);
  const std::size_t ring = 20;  // 0 deg
  ASSERT_NEAR(spec.elevations_rad[ring], 0.0, 1e-12);
  const std::size_t last = spec.columns() - 1;
  const LidarPoint& a0 = a[ring];
  const LidarPoint& b0 = b[ring];
  const LidarPoint& a_last = a[last * spec.rings() + ring];
  const LidarPoint& b_last = b[last * spec.rings() + ring];
  ASSERT_EQ(a_last.object_id, 1);
  ASSERT_EQ(b_last.object_id, 1);
  EXPECT_NEAR(a0.x, b0.x, 1e-4);  // column 0 fires at t = 0
  EXPECT_NEAR(a_last.x - b_last.x, 20.0 * spec.columnTime(last), 0.01);
  EXPECT_NEAR(a_last.x - b_last.x, 2.0, 0.01);
  // With the pose at the firing time the moving scan lands back on the wall.
  for (const LidarPoint& p : b) {
    if (p.object_id != 1) continue;
    ASSERT_NEAR(worldPoint(moving, p).x(), -19.85, 1e-3);
  }
}

TEST(LidarScan, IntensityPlausible) {
  const LidarSpec spec = LidarSpec::vlp32c();
  LidarWorld world;
  world.addBox(truckAhead(1));
  const auto points = runScan(spec, ilg::staticPose(ilg::planarPose(0, 0, kHeight, 0)), world, 6);
  std::vector<double> ground_sum(spec.rings(), 0.0);
  std::vector<double> ground_n(spec.rings(), 0.0);
  double user_sum = 0.0;
  double user_n = 0.0;
  for (const LidarPoint& p : points) {
    ASSERT_GE(p.intensity, 0.0f);
    ASSERT_LE(p.intensity, 255.0f);
    if (p.label == PointLabel::kRoadUser) {
      user_sum += p.intensity;
      ++user_n;
    } else if (p.label == PointLabel::kGround) {
      ground_sum[p.ring] += p.intensity;
      ++ground_n[p.ring];
    }
  }
  double all_ground = 0.0;
  double all_n = 0.0;
  for (std::size_t r = 0; r < spec.rings(); ++r) {
    all_ground += ground_sum[r];
    all_n += ground_n[r];
  }
  ASSERT_GT(user_n, 0.0);
  EXPECT_GT(user_sum / user_n, 3.0 * all_ground / all_n);
  // Higher rings reach farther: dimmer ground.
  for (std::size_t r = 1; r < 17; ++r) EXPECT_LT(ground_sum[r] / ground_n[r], ground_sum[r - 1] / ground_n[r - 1]);
  EXPECT_GT(ilg::lidarIntensity(0.5f, 1.0, 5.0), ilg::lidarIntensity(0.5f, 1.0, 50.0));
}

// ---------------------------------------------------------------- mount and poses

TEST(LidarMount, ZoeRoofDefaults) {
  const ilg::LidarMount m = ilg::LidarMount::renaultZoeRoof();
  EXPECT_DOUBLE_EQ(m.x_m, 1.0);
  EXPECT_DOUBLE_EQ(m.z_m, 1.85);
  EXPECT_DOUBLE_EQ(m.pitch_rad, 0.0);
  const Eigen::Isometry3d s = m.sensorInWorld(ilg::planarPose(10.0, 5.0, 0.0, kPi / 2));
  EXPECT_TRUE(s.translation().isApprox(Eigen::Vector3d(10.0, 6.0, 1.85), 1e-12));
  EXPECT_TRUE((s.linear() * Eigen::Vector3d::UnitX()).isApprox(Eigen::Vector3d::UnitY(), 1e-12));
  ilg::LidarMount tilted;
  tilted.pitch_rad = 0.1;  // nose down
  EXPECT_NEAR((tilted.baseToSensor().linear() * Eigen::Vector3d::UnitX()).z(), -std::sin(0.1), 1e-12);
}

TEST(LidarPoses, LinearSweepInterpolatesAndClamps) {
  const auto pose = ilg::linearSweep(ilg::planarPose(0, 0, 1, 0), ilg::planarPose(2, 0, 1, 0.2), 0.1);
  EXPECT_TRUE(pose(0.05).translation().isApprox(Eigen::Vector3d(1, 0, 1), 1e-12));
  EXPECT_NEAR(Eigen::AngleAxisd(pose(0.05).linear()).angle(), 0.1, 1e-12);
  EXPECT_TRUE(pose(0.5).translation().isApprox(Eigen::Vector3d(2, 0, 1), 1e-12));
  EXPECT_TRUE(pose(-1.0).translation().isApprox(Eigen::Vector3d(0, 0, 1), 1e-12));
}

TEST(LidarWorld, CastRayBasics) {
  LidarWorld world;
  world.addBox(truckAhead(9));
  const Eigen::Vector3d o(0, 0, 1.0);
  auto hit = world.castRay(o, Eigen::Vector3d::UnitX(), 100.0);
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->range_m, 10.0, 1e-12);
  EXPECT_TRUE(hit->normal.isApprox(-Eigen::Vector3d::UnitX(), 1e-12));
  EXPECT_EQ(hit->object_id, 9);
  EXPECT_FALSE(world.castRay(o, Eigen::Vector3d::UnitX(), 9.9));           // beyond max range
  EXPECT_FALSE(world.castRay(o, -Eigen::Vector3d::UnitX(), 100.0));        // nothing behind (ground is below)
  EXPECT_FALSE(world.castRay({12, 0, 1}, Eigen::Vector3d::UnitX(), 1.0));  // from inside the box
  hit = world.castRay(o, Eigen::Vector3d(0, 0.6, -0.8), 100.0);
  ASSERT_TRUE(hit);
  EXPECT_EQ(hit->label, PointLabel::kGround);
  EXPECT_NEAR(hit->range_m, 1.25, 1e-12);
  EXPECT_THROW(world.castRay(o, Eigen::Vector3d(1, 1, 0), 10.0), ilg::InvalidArgument);
}
