#include "interaction_lane_grid/core/perception/free_space.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "interaction_lane_grid/core/common/errors.hpp"
#include "interaction_lane_grid/core/common/geometry.hpp"
#include "interaction_lane_grid/core/common/geos.hpp"
#include "interaction_lane_grid/core/sim/lidar_model.hpp"
#include "interaction_lane_grid/core/sim/lidar_world.hpp"

namespace ilg = interaction_lane_grid::core;
using ilg::FreeSpaceEstimator;
using ilg::FreeSpaceParams;
using ilg::LidarPoint;
using ilg::LocalOccupancyGrid;
using ilg::Point2;
using ilg::PointCloudView;
using ilg::pointInRing;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
constexpr std::int8_t kFree = LocalOccupancyGrid::kFree;
constexpr std::int8_t kOccupied = LocalOccupancyGrid::kOccupied;
constexpr std::int8_t kUnknown = LocalOccupancyGrid::kUnknown;

/// One scan split by the ground-truth label, standing in for the ground segmentation.
struct SegmentedScan {
  std::vector<LidarPoint> obstacles;
  std::vector<LidarPoint> ground;
  Eigen::Isometry3d sensor_in_map = Eigen::Isometry3d::Identity();
  PointCloudView obstacleView() const { return PointCloudView::of(obstacles.data(), obstacles.size()); }
  PointCloudView groundView() const { return PointCloudView::of(ground.data(), ground.size()); }
};

ilg::LidarSpec noiseless() {
  ilg::LidarSpec spec = ilg::LidarSpec::vlp32c();
  spec.range_noise_sigma_m = 0.0;
  spec.dropout_probability = 0.0;
  return spec;
}

/// Scan from a ZOE roof mount with base_link at (x, y) heading yaw.
SegmentedScan simulate(const ilg::LidarWorld& world, double x, double y, double yaw,
                       const ilg::LidarSpec& spec = noiseless(), std::uint64_t seed = 1) {
  SegmentedScan s;
  const double base_z = world.groundHeight(x, y);
  s.sensor_in_map = ilg::LidarMount().sensorInWorld(ilg::planarPose(x, y, base_z, yaw));
  std::mt19937_64 rng(seed);
  std::vector<LidarPoint> points;
  ilg::scan(spec, s.sensor_in_map, world, rng, points);
  for (const LidarPoint& p : points) (p.label == ilg::PointLabel::kGround ? s.ground : s.obstacles).push_back(p);
  return s;
}

void run(FreeSpaceEstimator& fs, const SegmentedScan& s, std::int64_t stamp_ns = 0) {
  fs.update(s.obstacleView(), s.groundView(), s.sensor_in_map, stamp_ns);
}

void runEmpty(FreeSpaceEstimator& fs, const Eigen::Isometry3d& sensor_in_map, std::int64_t stamp_ns) {
  fs.update(PointCloudView(), PointCloudView(), sensor_in_map, stamp_ns);
}

FreeSpaceParams smallWindow() {
  FreeSpaceParams p;
  p.window_size_x_m = 100.0;
  p.window_size_y_m = 100.0;
  return p;
}

/// A box 4 m long, 2 m wide, 1.5 m high whose front face is at x = 13 (sensor at x = 0 when base_link is at -1).
ilg::BoxObstacle carAhead(double z_bottom = 0.0) {
  ilg::BoxObstacle box;
  box.center_xy = {15.0, 0.0};
  box.length_m = 4.0;
  box.width_m = 2.0;
  box.height_m = 1.5;
  box.z_bottom_m = z_bottom;
  return box;
}

std::size_t countInBox(const LocalOccupancyGrid& g, std::int8_t value, double x0, double x1, double y0, double y1) {
  std::size_t n = 0;
  for (std::uint32_t r = 0; r < g.height; ++r) {
    for (std::uint32_t c = 0; c < g.width; ++c) {
      const Point2 p = g.cellCenter(c, r);
      if (p.x() >= x0 && p.x() <= x1 && p.y() >= y0 && p.y() <= y1 && g.at(c, r) == value) ++n;
    }
  }
  return n;
}

std::size_t countValue(const LocalOccupancyGrid& g, std::int8_t value) {
  std::size_t n = 0;
  for (const std::int8_t c : g.cells) n += c == value ? 1 : 0;
  return n;
}

double ringArea(const ilg::Ring2& r) { return std::fabs(ilg::signedArea(r)); }

/// GEOS validity of the free polygon and its containment in the FOV's outer ring; the published one-ring FOV has
/// the area of the outer ring minus the near disc.
void expectValidAndInFov(const FreeSpaceEstimator& fs) {
  ilg::geos::Context ctx;
  ASSERT_GE(fs.freeSpacePolygon().size(), 3u);
  ASSERT_GE(fs.fieldOfViewOuter().size(), 3u);
  const ilg::geos::Geometry free_poly = ilg::geos::makePolygon(ctx, fs.freeSpacePolygon());
  const ilg::geos::Geometry fov = ilg::geos::makePolygon(ctx, fs.fieldOfViewOuter());
  std::string reason;
  EXPECT_TRUE(ilg::geos::isValid(ctx, free_poly, &reason)) << reason;
  EXPECT_TRUE(ilg::geos::isValid(ctx, fov, &reason)) << reason;
  EXPECT_EQ(GEOSCovers_r(ctx.handle(), fov.get(), free_poly.get()), 1);
  EXPECT_GT(ilg::signedArea(fs.freeSpacePolygon()), 0.0) << "counter-clockwise";
  EXPECT_GT(ilg::signedArea(fs.fieldOfViewOuter()), 0.0) << "counter-clockwise";
  EXPECT_LE(fs.freeSpacePolygon().size(), fs.params().free_polygon_max_vertices);
  const double expected = ringArea(fs.fieldOfViewOuter()) - ringArea(fs.fieldOfViewHole());
  EXPECT_NEAR(ilg::signedArea(fs.fieldOfView()), expected, 1e-3 * expected + 0.5) << "one ring: outer minus hole";
}

/// Street: cars on both sides, parked cars, two facades 10 m either side (as in the LiDAR benchmark).
ilg::LidarWorld street() {
  ilg::LidarWorld world;
  std::mt19937_64 layout(2024);
  std::uniform_real_distribution<double> jitter(-1.5, 1.5);
  for (int i = 0; i < 20; ++i) {
    ilg::BoxObstacle car;
    const double x = -60.0 + 6.0 * i + jitter(layout);
    car.center_xy = {x, i % 2 == 1 ? 1.75 : -1.75};
    if (i % 5 == 0) car.center_xy.y() = i % 2 == 1 ? 4.6 : -4.6;
    if (std::abs(car.center_xy.x()) < 5.0 && std::abs(car.center_xy.y()) < 3.0) continue;
    world.addBox(car);
  }
  world.addPrism(ilg::PrismObstacle::wall({-100.0, 10.0}, {100.0, 10.0}, 0.5, 15.0, -1.0));
  world.addPrism(ilg::PrismObstacle::wall({-100.0, -10.0}, {100.0, -10.0}, 0.5, 15.0, -1.0));
  return world;
}

// ------------------------------------------------------------------------------------------------ ray casting

TEST(FreeSpace, BoxFreeBeforeOccupiedFaceShadowBehindFreeBeside) {
  ilg::LidarWorld world;
  world.addBox(carAhead());
  const SegmentedScan s = simulate(world, -1.0, 0.0, 0.0);  // sensor at (0, 0, 1.85)
  FreeSpaceEstimator fs(smallWindow());
  run(fs, s);
  const LocalOccupancyGrid& g = fs.grid();

  // From the near limit (~2.9 m: closer, a 0.5 m road user is under every beam) to the box.
  for (double x = 3.0; x <= 12.5; x += 0.5) EXPECT_EQ(g.valueAt(x, 0.0), kFree) << "before the box, x = " << x;
  EXPECT_EQ(g.valueAt(1.5, 0.0), kUnknown) << "under the ego: out of the field of view";
  // The 2 m front face at x = 13: about 10 cells in a row (cell boundaries fall on x = 13).
  EXPECT_GE(countInBox(g, kOccupied, 12.8, 13.2, -1.0, 1.0), 9u);
  for (double y = -0.7; y <= 0.7; y += 0.35) {
    EXPECT_TRUE(g.valueAt(12.9, y) == kOccupied || g.valueAt(13.1, y) == kOccupied) << "front face, y = " << y;
  }
  for (const Point2& p : {Point2(20.0, 0.0), Point2(30.0, 0.5), Point2(45.0, -1.0), Point2(17.5, 0.2)}) {
    EXPECT_EQ(g.valueAt(p.x(), p.y()), kUnknown) << "shadow " << p.transpose();
    EXPECT_TRUE(fs.inFieldOfView(p)) << "the shadow is hidden space: unknown inside the FOV";
  }
  for (const Point2& p : {Point2(15.0, 4.0), Point2(15.0, -4.0), Point2(25.0, 6.0), Point2(-10.0, 0.0)}) {
    EXPECT_EQ(g.valueAt(p.x(), p.y()), kFree) << "beside " << p.transpose();
  }
  // Every occupied cell belongs to the box.
  EXPECT_EQ(countValue(g, kOccupied), countInBox(g, kOccupied, 12.7, 17.3, -1.3, 1.3));
  EXPECT_GT(fs.stats().obstacle_points_in_band, 100u);
  expectValidAndInFov(fs);
}

TEST(FreeSpace, GroundSeenOverALowObstacleDoesNotClearItsShadow) {
  ilg::LidarWorld world;
  ilg::BoxObstacle low = carAhead();  // front face at x = 13
  low.height_m = 0.8;                 // a low wall: upper beams pass over it and reach the ground behind
  world.addBox(low);
  const SegmentedScan s = simulate(world, -1.0, 0.0, 0.0);
  std::size_t ground_behind = 0;
  for (const LidarPoint& p : s.ground) ground_behind += p.x > 20.0 && std::fabs(p.y) < 0.5 ? 1 : 0;
  ASSERT_GT(ground_behind, 5u) << "the scene must see ground beyond the obstacle";
  FreeSpaceEstimator fs(smallWindow());
  run(fs, s);
  EXPECT_EQ(fs.grid().valueAt(10.0, 0.0), kFree);
  EXPECT_EQ(fs.grid().valueAt(18.0, 0.0), kUnknown) << "right behind it, where the ground is shadowed";
  EXPECT_EQ(fs.grid().valueAt(30.0, 0.0), kUnknown) << "ground returns behind an obstacle are not free evidence";
  for (const Point2& v : fs.freeSpacePolygon()) {
    if (v.x() > 0.0 && std::fabs(v.y()) < 0.5) {
      EXPECT_LE(v.x(), 13.05) << v.transpose();
    }
  }
}

TEST(FreeSpace, WallShadowsEverythingBehindIt) {
  ilg::LidarWorld world;
  world.addPrism(ilg::PrismObstacle::wall({20.0, -15.0}, {20.0, 15.0}, 0.3, 3.0));  // front face at x = 19.85
  const SegmentedScan s = simulate(world, -1.0, 0.0, 0.0);
  FreeSpaceEstimator fs(smallWindow());
  run(fs, s);
  const LocalOccupancyGrid& g = fs.grid();
  for (double y = -8.0; y <= 8.0; y += 1.0) {
    EXPECT_EQ(g.valueAt(10.0, y), kFree) << "in front, y = " << y;
    EXPECT_EQ(g.valueAt(25.0, y), kUnknown) << "behind, y = " << y;
    EXPECT_EQ(g.valueAt(40.0, y), kUnknown) << "behind, y = " << y;
    EXPECT_EQ(g.valueAt(19.9, y), kOccupied) << "face, y = " << y;
  }
  // The free polygon stops at the wall: no vertex beyond it within the wall's angular extent.
  for (const Point2& v : fs.freeSpacePolygon()) {
    if (std::fabs(v.y()) < 10.0 && v.x() > 0.0) {
      EXPECT_LE(v.x(), 19.9) << v.transpose();
    }
  }
  expectValidAndInFov(fs);
}

TEST(FreeSpace, OverhangAboveTheBandDoesNotBlock) {
  for (const bool overhang : {true, false}) {
    ilg::LidarWorld world;
    ilg::BoxObstacle box = carAhead(overhang ? 3.0 : 0.3);  // branch 3..5 m up, or a body 0.3..2.3 m up
    box.width_m = 6.0;
    box.height_m = 2.0;
    world.addBox(box);
    const SegmentedScan s = simulate(world, -1.0, 0.0, 0.0);
    FreeSpaceEstimator fs(smallWindow());
    run(fs, s);
    if (overhang) {
      EXPECT_GT(fs.stats().obstacle_points_above_band, 100u);
      EXPECT_EQ(fs.stats().obstacle_points_in_band, 0u);
      EXPECT_EQ(fs.grid().valueAt(22.0, 0.0), kFree);
      EXPECT_EQ(fs.grid().valueAt(15.0, 0.0), kFree) << "under the overhang";
    } else {
      EXPECT_EQ(fs.grid().valueAt(22.0, 0.0), kUnknown) << "control: the same box in the band blocks";
    }
  }
}

TEST(FreeSpace, GroundOnlyScanIsAFreeAnnulusUpToTheFarthestGroundReturn) {
  ilg::LidarWorld world;
  const SegmentedScan s = simulate(world, 3.33, -7.71, 0.4, ilg::LidarSpec::vlp32c(), 5);  // noise on
  ASSERT_TRUE(s.obstacles.empty());
  FreeSpaceEstimator fs;  // 200 m window: the disc fits
  run(fs, s);
  const Point2 sensor = s.sensor_in_map.translation().head<2>();
  // The farthest ring reaching the ground within 100 m: -1.333 deg from 1.85 m, i.e. 79.5 m.
  const double far_ground = 1.85 / std::tan(1.333 * kDeg);
  double max_ground = 0.0;
  for (const LidarPoint& p : s.ground) max_ground = std::max(max_ground, std::hypot(double(p.x), double(p.y)));
  EXPECT_NEAR(max_ground, far_ground, 1.0);
  const LocalOccupancyGrid& g = fs.grid();
  for (double a = -kPi; a < kPi; a += 7.0 * kDeg) {
    const Point2 u(std::cos(a), std::sin(a));
    // 3.5 m: the near ring, where no beam reaches the ground but a 0.5 m road user would be hit.
    for (const double r : {3.5, 10.0, 40.0, far_ground - 1.5}) {
      const Point2 p = sensor + r * u;
      if (g.valueAt(p.x(), p.y()) != kFree) ADD_FAILURE() << "r " << r << " azimuth " << a / kDeg;
      EXPECT_TRUE(fs.inFieldOfView(p));
    }
    // Beyond the lowest beam's ground hit the road is not observed: out of the field of view (Unknown), not
    // Hidden. (Before the field of view came from the sensor model it was the 100 m disc, and this was Hidden.)
    for (const double r : {far_ground + 1.5, 95.0}) {
      const Point2 p = sensor + r * u;
      EXPECT_EQ(g.valueAt(p.x(), p.y()), kUnknown) << "r " << r << " azimuth " << a / kDeg;
      EXPECT_FALSE(fs.inFieldOfView(p)) << "r " << r << " azimuth " << a / kDeg;
      EXPECT_FALSE(pointInRing(fs.fieldOfView(), p)) << "r " << r << " azimuth " << a / kDeg;
    }
    const Point2 under = sensor + 1.5 * u;
    EXPECT_EQ(g.valueAt(under.x(), under.y()), kUnknown);
    EXPECT_FALSE(fs.inFieldOfView(under));
    EXPECT_FALSE(pointInRing(fs.fieldOfView(), under)) << "the near disc is outside the published ring";
  }
  const double near = (1.85 - 0.5) / std::tan(25.0 * kDeg);
  EXPECT_NEAR(fs.nearLimit(), near, 0.01);
  EXPECT_NEAR(fs.stats().fov.far_m, far_ground, 0.05);
  const double annulus_cells = kPi * (far_ground * far_ground - near * near) / (g.resolution_m * g.resolution_m);
  EXPECT_NEAR(static_cast<double>(countValue(g, kFree)) / annulus_cells, 1.0, 0.02);
  EXPECT_EQ(countValue(g, kOccupied), 0u);
  EXPECT_NEAR(ringArea(fs.freeSpacePolygon()), kPi * far_ground * far_ground, 0.02 * kPi * far_ground * far_ground);
  expectValidAndInFov(fs);
}

TEST(FreeSpace, ObstacleBandFollowsTheLocalGroundOnASlope) {
  // 8 % up towards +x: the box stands on ground 2.2 m above the ego's wheels, higher than the band's top.
  ilg::LidarWorld world(ilg::GroundModel::slope(0.08, 0.0));
  ilg::BoxObstacle box = carAhead(0.08 * 28.0);  // front face at x = 28 on the ground there
  box.center_xy = {30.0, 0.0};
  world.addBox(box);
  const SegmentedScan s = simulate(world, -1.0, 0.0, 0.0);
  FreeSpaceEstimator fs(smallWindow());
  run(fs, s);
  EXPECT_GT(fs.stats().obstacle_points_in_band, 20u);
  EXPECT_EQ(fs.stats().obstacle_points_above_band, 0u);
  EXPECT_GE(countInBox(fs.grid(), kOccupied, 27.8, 28.2, -1.0, 1.0), 8u);
  EXPECT_EQ(fs.grid().valueAt(40.0, 0.0), kUnknown);

  // A ground function overrides the estimate: the true ground gives the same result, a wrong one loses the box.
  fs.setGroundHeightFunction([&world](double x, double y) { return world.groundHeight(x, y); });
  run(fs, s);
  EXPECT_EQ(fs.stats().obstacle_points_above_band, 0u);
  EXPECT_GE(countInBox(fs.grid(), kOccupied, 27.8, 28.2, -1.0, 1.0), 8u);
  fs.setGroundHeightFunction([](double, double) { return -10.0; });
  run(fs, s);
  EXPECT_EQ(fs.stats().obstacle_points_in_band, 0u);
  EXPECT_EQ(countInBox(fs.grid(), kOccupied, 27.8, 28.2, -1.0, 1.0), 0u);
  fs.setGroundHeightFunction(nullptr);
  run(fs, s);
  EXPECT_GE(countInBox(fs.grid(), kOccupied, 27.8, 28.2, -1.0, 1.0), 8u);
}

// ------------------------------------------------------------------------------------------------ polygons

TEST(FreeSpace, FieldOfViewAreaIsTheRangeDiscMinusBlindSectors) {
  FreeSpaceParams p = smallWindow();
  p.beam_elevations_rad = {0.0, 5.0 * kDeg};  // no downward beam: the far limit is the range, no near limit
  FreeSpaceEstimator open(p);
  const Eigen::Isometry3d pose = ilg::LidarMount().sensorInWorld(ilg::planarPose(4.1, -2.3, 0.0, 0.0));
  runEmpty(open, pose, 0);
  const double disc = kPi * 100.0 * 100.0;
  EXPECT_NEAR(ringArea(open.fieldOfView()), disc, 1e-3 * disc);
  EXPECT_TRUE(open.fieldOfViewHole().empty());

  p.blind_sectors = {{150.0 * kDeg, -150.0 * kDeg}, {80.0 * kDeg, 100.0 * kDeg}};  // rear 60 deg, left 20 deg
  const double visible = (360.0 - 60.0 - 20.0) / 360.0;
  FreeSpaceEstimator blind(p);
  runEmpty(blind, pose, 0);
  EXPECT_NEAR(ringArea(blind.fieldOfView()), visible * disc, 3e-3 * disc);

  p.min_range_m = 3.0;
  FreeSpaceEstimator ring(p);
  runEmpty(ring, pose, 0);
  const double annulus = visible * kPi * (100.0 * 100.0 - 3.0 * 3.0);
  EXPECT_NEAR(ringArea(ring.fieldOfViewOuter()) - ringArea(ring.fieldOfViewHole()), annulus, 3e-3 * annulus);
  EXPECT_LT(ilg::signedArea(ring.fieldOfViewHole()), 0.0) << "the hole is clockwise";
  expectValidAndInFov(ring);

  FreeSpaceParams no_blind = p;
  no_blind.blind_sectors.clear();  // an annulus: the hole is the only way to express it
  FreeSpaceEstimator annulus_only(no_blind);
  runEmpty(annulus_only, pose, 0);
  const double full_annulus = kPi * (100.0 * 100.0 - 3.0 * 3.0);
  ASSERT_FALSE(annulus_only.fieldOfViewHole().empty());
  EXPECT_NEAR(ringArea(annulus_only.fieldOfViewOuter()) - ringArea(annulus_only.fieldOfViewHole()), full_annulus,
              1e-3 * full_annulus);
  EXPECT_FALSE(annulus_only.inFieldOfView(pose.translation().head<2>() + Point2(1.0, 1.0)));
  EXPECT_TRUE(annulus_only.inFieldOfView(pose.translation().head<2>() + Point2(3.0, 1.0)));

  // Blind sectors turn with the sensor: yawed 90 deg left, its rear points to -y.
  p.min_range_m = 0.0;
  FreeSpaceEstimator turned(p);
  const Eigen::Isometry3d left = ilg::LidarMount().sensorInWorld(ilg::planarPose(0.0, 0.0, 0.0, 90.0 * kDeg));
  runEmpty(turned, left, 0);
  const Point2 c = left.translation().head<2>();
  EXPECT_FALSE(turned.inFieldOfView(c + Point2(0.0, -50.0)));
  EXPECT_TRUE(turned.inFieldOfView(c + Point2(0.0, 50.0)));
  EXPECT_FALSE(turned.inFieldOfView(c + Point2(-50.0, 0.0))) << "the sensor's left, 90 deg";
  EXPECT_FALSE(turned.inFieldOfView(c + Point2(0.0, 101.0))) << "out of range";
  EXPECT_FALSE(pointInRing(turned.fieldOfView(), c + Point2(0.0, -50.0)));
  EXPECT_TRUE(pointInRing(turned.fieldOfView(), c + Point2(0.0, 50.0)));
}

// ------------------------------------------------------------------------------------------------ field of view

TEST(FieldOfViewLimits, HandComputedFiguresOfTheShippedSensors) {
  // Hand-computed (docs/field_of_view.md): r_far = H / tan(-e) of the lowest beam reaching the ground within the
  // range, r_near = (H - 0.5) / tan(-e_min), the ring ends at H / tan(-e_min).
  const ilg::FieldOfViewLimits zoe =
      ilg::fieldOfViewLimits(ilg::LidarSpec::vlp32c().elevations_rad, 1.85, 100.0, 0.0, 0.5);
  EXPECT_NEAR(zoe.far_m, 79.503, 1e-3) << "the -1.333 deg beam (-1.0 deg hits at 106 m, beyond 100 m)";
  EXPECT_NEAR(zoe.near_m, 2.895, 1e-3) << "1.35 m / tan(25 deg)";
  EXPECT_NEAR(zoe.ring_end_m, 3.967, 1e-3) << "1.85 m / tan(25 deg)";
  EXPECT_DOUBLE_EQ(zoe.sensor_height_m, 1.85);
  const ilg::FieldOfViewLimits vlp16 =
      ilg::fieldOfViewLimits(ilg::LidarSpec::vlp16().elevations_rad, 1.85, 100.0, 0.0, 0.5);
  EXPECT_NEAR(vlp16.far_m, 35.300, 1e-3) << "the -3 deg beam";
  EXPECT_NEAR(vlp16.near_m, 5.038, 1e-3);
  EXPECT_NEAR(vlp16.ring_end_m, 6.904, 1e-3);
  const ilg::FieldOfViewLimits hdl =
      ilg::fieldOfViewLimits(ilg::LidarSpec::hdl64e().elevations_rad, 1.85, 120.0, 0.0, 0.5);
  EXPECT_NEAR(hdl.far_m, 105.986, 1e-3) << "the -1.0 deg beam (slant 106.0 m <= 120 m)";
  EXPECT_NEAR(hdl.near_m, 2.908, 1e-3);
  // Higher mount: the -1.333 deg beam still reaches 85.95 m (slant 85.97 m <= 100 m).
  EXPECT_NEAR(ilg::fieldOfViewLimits(ilg::LidarSpec::vlp32c().elevations_rad, 2.0, 100.0, 0.0, 0.5).far_m, 85.950,
              1e-3);
}

TEST(FieldOfViewLimits, NoDownwardBeamInRangeMinimumRangeAndLowSensors) {
  // The only downward beam (-1 deg) meets the ground 106 m away, beyond the 100 m range: r_far = R. A 0.5 m road
  // user is under it closer than 1.35 / tan(1 deg) = 77.34 m.
  const ilg::FieldOfViewLimits l = ilg::fieldOfViewLimits({-1.0 * kDeg, 2.0 * kDeg}, 1.85, 100.0, 0.0, 0.5);
  EXPECT_DOUBLE_EQ(l.far_m, 100.0);
  EXPECT_NEAR(l.near_m, 77.341, 1e-3);
  // No beam below the horizon at all: the range disc, no near limit, no ring.
  const ilg::FieldOfViewLimits up = ilg::fieldOfViewLimits({0.0, 5.0 * kDeg}, 1.85, 100.0, 0.0, 0.5);
  EXPECT_DOUBLE_EQ(up.far_m, 100.0);
  EXPECT_DOUBLE_EQ(up.near_m, 0.0);
  EXPECT_DOUBLE_EQ(up.ring_end_m, 0.0);
  // The minimum range wins when it is larger; a sensor no higher than h_min has no near limit of its own.
  EXPECT_DOUBLE_EQ(ilg::fieldOfViewLimits(ilg::LidarSpec::vlp32c().elevations_rad, 1.85, 100.0, 5.0, 0.5).near_m, 5.0);
  const ilg::FieldOfViewLimits low =
      ilg::fieldOfViewLimits(ilg::LidarSpec::vlp32c().elevations_rad, 0.4, 100.0, 0.5, 0.5);
  EXPECT_DOUBLE_EQ(low.near_m, 0.5);
  EXPECT_NEAR(low.far_m, 0.4 / std::tan(0.333 * kDeg), 1e-6) << "from 0.4 m the -0.333 deg beam is in range: 68.8 m";
  // At or below the ground estimate nothing meets the ground: r_far = R.
  EXPECT_DOUBLE_EQ(ilg::fieldOfViewLimits(ilg::LidarSpec::vlp32c().elevations_rad, -0.2, 100.0, 0.0, 0.5).far_m, 100.0);
}

TEST(FieldOfViewLimits, BadValuesThrowNamingTheArgument) {
  const std::vector<double> table = ilg::LidarSpec::vlp32c().elevations_rad;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<std::pair<std::string, std::function<void()>>> cases = {
      {"elevations_rad is empty", [] { ilg::fieldOfViewLimits({}, 1.85, 100.0, 0.0, 0.5); }},
      {"elevations_rad[1]",
       [] {
         ilg::fieldOfViewLimits({-0.1, 1.6}, 1.85, 100.0, 0.0, 0.5);
       }},
      {"elevations_rad[0]", [nan] { ilg::fieldOfViewLimits({nan}, 1.85, 100.0, 0.0, 0.5); }},
      {"sensor_height_m", [&] { ilg::fieldOfViewLimits(table, nan, 100.0, 0.0, 0.5); }},
      {"max_range_m", [&] { ilg::fieldOfViewLimits(table, 1.85, 2.0, 3.0, 0.5); }},
      {"min_range_m", [&] { ilg::fieldOfViewLimits(table, 1.85, 100.0, -1.0, 0.5); }},
      {"min_road_user_height_m", [&] { ilg::fieldOfViewLimits(table, 1.85, 100.0, 0.0, -0.5); }},
  };
  for (const auto& c : cases) {
    try {
      c.second();
      ADD_FAILURE() << c.first << ": no throw";
    } catch (const ilg::InvalidArgument& e) {
      EXPECT_NE(std::string(e.what()).find(c.first), std::string::npos) << c.first << " vs " << e.what();
    }
  }
  EXPECT_THROW(ilg::fieldOfViewLimits({}, 1.85, 100.0, 0.0, 0.5), ilg::InvalidArgument);
}

TEST(FreeSpace, BlindSectorsAreOutOfTheFovAndThePublishedRingMatchesTheExactTest) {
  ilg::LidarWorld world;
  FreeSpaceParams p;
  p.blind_sectors = {{150.0 * kDeg, -150.0 * kDeg}, {80.0 * kDeg, 100.0 * kDeg}};  // rear 60 deg, left 20 deg
  FreeSpaceEstimator fs(p);
  const SegmentedScan s = simulate(world, 0.37, -0.81, 0.0, ilg::LidarSpec::vlp32c(), 2);
  run(fs, s);
  const Point2 c = s.sensor_in_map.translation().head<2>();
  for (const double r : {10.0, 50.0}) {
    EXPECT_FALSE(fs.inFieldOfView(c + Point2(-r, 0.0))) << "behind, r " << r;
    EXPECT_FALSE(pointInRing(fs.fieldOfView(), c + Point2(-r, 0.0))) << "behind, r " << r;
    EXPECT_EQ(fs.grid().valueAt(c.x() - r, c.y()), kUnknown);
    EXPECT_FALSE(fs.inFieldOfView(c + Point2(0.0, r))) << "left, r " << r;
    EXPECT_TRUE(fs.inFieldOfView(c + Point2(0.0, -r))) << "right, r " << r;
    EXPECT_EQ(fs.grid().valueAt(c.x(), c.y() - r), kFree);
  }
  // Two visible runs, each a loop from the near circle out, bridged: the even-odd ring says what the exact range
  // and bin test says, away from the borders.
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-90.0, 90.0);
  std::size_t checked = 0, inside = 0;
  for (int i = 0; i < 20000; ++i) {
    const Point2 q = c + Point2(u(rng), u(rng));
    const Point2 d = q - fs.polarOrigin();
    const double r = d.norm(), a = std::atan2(d.y(), d.x());
    bool near_border = std::fabs(r - fs.nearLimit()) < 0.05 || std::fabs(r - fs.stats().fov.far_m) < 0.05;
    for (const double edge : {150.0, -150.0, 80.0, 100.0}) {
      near_border = near_border || std::fabs(ilg::wrapAngle(a - edge * kDeg)) < 0.3 * kDeg;
    }
    if (near_border) continue;
    ++checked;
    inside += fs.inFieldOfView(q) ? 1 : 0;
    EXPECT_EQ(pointInRing(fs.fieldOfView(), q), fs.inFieldOfView(q)) << q.transpose() << " r " << r;
  }
  EXPECT_GT(checked, 15000u);
  EXPECT_GT(inside, 5000u);
  expectValidAndInFov(fs);
  const double visible = (360.0 - 60.0 - 20.0) / 360.0, far = fs.stats().fov.far_m, near = fs.nearLimit();
  EXPECT_NEAR(ilg::signedArea(fs.fieldOfView()), visible * kPi * (far * far - near * near), 3e-3 * kPi * far * far);
}

TEST(FreeSpace, NearRingIsFreeUnlessARoadUserIsHitThere) {
  // A 1.2 m box (a child) 3.3-3.6 m ahead: between the near limit (2.9 m) and the steepest beam's ground hit
  // (3.97 m), where no ground is seen. The steepest beam is 0.31 m up there: it hits the box, and so do two more.
  // The sensor is turned by half a bin: at yaw 0 its columns lie exactly on the bin edges, and rounding may put a
  // column's obstacle points and its ground points behind the box into different bins.
  ilg::LidarWorld world;
  ilg::BoxObstacle box;
  box.center_xy = {3.45, 0.0};  // the sensor is at x = 0 (base_link at -1): x 3.3 .. 3.6
  box.length_m = 0.3;
  box.width_m = 0.6;
  box.height_m = 1.2;
  world.addBox(box);
  const SegmentedScan s = simulate(world, -1.0, 0.0, 0.1 * kDeg);
  FreeSpaceEstimator fs(smallWindow());
  run(fs, s);
  const LocalOccupancyGrid& g = fs.grid();
  EXPECT_GT(fs.stats().obstacle_points_in_band, 0u);
  EXPECT_EQ(g.valueAt(3.1, 0.0), kFree) << "ring in front of the box";
  EXPECT_TRUE(g.valueAt(3.3, 0.0) == kOccupied || g.valueAt(3.5, 0.0) == kOccupied) << "the box";
  EXPECT_EQ(g.valueAt(5.0, 0.0), kUnknown) << "behind it";
  EXPECT_TRUE(fs.inFieldOfView(Point2(5.0, 0.0))) << "occluded in the FOV: Hidden";
  EXPECT_EQ(g.valueAt(3.0, 1.5), kFree) << "ring beside it: no ground seen, no road user hit";
  EXPECT_EQ(g.valueAt(0.0, -3.3), kFree);
  EXPECT_EQ(g.valueAt(2.0, 0.0), kUnknown) << "closer than the near limit";
  EXPECT_FALSE(fs.inFieldOfView(Point2(2.0, 0.0)));
}

TEST(FreeSpace, FarLimitFollowsGroundFallingAway) {
  // 3 % down towards +x: ahead, the -3 deg beam meets the ground at 82.6 m (the flat-ground r_far is 79.5 m);
  // behind, the ground rises and the beams meet it closer (those cells stay in the FOV: the terrain hides them).
  ilg::LidarWorld world(ilg::GroundModel::slope(-0.03, 0.0));
  const SegmentedScan s = simulate(world, -1.0, 0.0, 0.0);
  FreeSpaceEstimator fs;
  run(fs, s);
  const Point2 c = s.sensor_in_map.translation().head<2>();
  // The sensor stands 1.88 m above the ground under it (base_link at x = -1 is 3 cm higher); the mean of the near
  // ground returns leans uphill, where more rings reach the ground within 15 m.
  const double h = fs.stats().fov.sensor_height_m;
  EXPECT_NEAR(h, 1.86, 0.04);
  EXPECT_NEAR(fs.stats().fov.far_m, h / std::tan(1.333 * kDeg), 1e-6) << "flat-ground figure at that height";
  EXPECT_GT(fs.stats().bins_far_raised, 10u);
  const auto ahead = static_cast<std::size_t>(fs.binCount() / 2);                   // azimuth 0
  EXPECT_NEAR(fs.binFarLimit()[ahead], 1.88 / (std::tan(3.0 * kDeg) - 0.03), 1.0);  // 83.9 m
  EXPECT_TRUE(fs.inFieldOfView(c + Point2(81.0, 0.0)));
  EXPECT_TRUE(pointInRing(fs.fieldOfView(), c + Point2(81.0, 0.0)));
  EXPECT_EQ(fs.grid().valueAt(c.x() + 81.0, c.y()), kFree);
  EXPECT_FALSE(fs.inFieldOfView(c + Point2(0.0, 82.5))) << "across the slope the ground is level";
  EXPECT_TRUE(fs.inFieldOfView(c + Point2(-78.0, 0.0)));
  EXPECT_EQ(fs.grid().valueAt(c.x() - 78.0, c.y()), kUnknown) << "beyond the rising ground's horizon";
  expectValidAndInFov(fs);
}

TEST(FreeSpace, FreePolygonIsValidInsideTheFovAndMatchesTheGrid) {
  const ilg::LidarWorld world = street();
  FreeSpaceParams p;
  p.blind_sectors = {{160.0 * kDeg, -160.0 * kDeg}};
  for (const double min_range : {0.0, 2.5}) {
    p.min_range_m = min_range;
    FreeSpaceEstimator fs(p);
    const SegmentedScan s = simulate(world, -2.0, 0.3, 0.05, ilg::LidarSpec::vlp32c(), 3);
    run(fs, s);
    expectValidAndInFov(fs);
    EXPECT_GE(fs.freeSpacePolygon().size(), 16u);
    // The polygon never claims what the grid calls unknown or occupied, beyond its border cells.
    const LocalOccupancyGrid& g = fs.grid();
    std::size_t inside = 0, free_inside = 0;
    for (std::uint32_t r = 0; r < g.height; r += 3) {
      for (std::uint32_t c = 0; c < g.width; c += 3) {
        const Point2 q = g.cellCenter(c, r);
        if ((q - fs.polarOrigin()).norm() < fs.nearLimit() + 0.5) continue;  // the ego disc, out of the FOV
        if (!pointInRing(fs.freeSpacePolygon(), q)) continue;
        ++inside;
        free_inside += g.at(c, r) == kFree ? 1 : 0;
      }
    }
    EXPECT_GT(inside, 1000u);
    EXPECT_GT(static_cast<double>(free_inside) / inside, 0.97);
  }
}

TEST(FreeSpace, FreePolygonStaysValidAtUtmCoordinates) {
  // Map frames in UTM put the ego ~5e6 m from the origin: 1e-9 m rounding on every vertex.
  const Point2 utm(512345.67, 5412345.89);
  ilg::LidarWorld world;
  ilg::BoxObstacle box = carAhead();
  box.center_xy += utm;
  world.addBox(box);
  world.addPrism(ilg::PrismObstacle::wall(utm + Point2(-30.0, 12.0), utm + Point2(40.0, 12.0), 0.4, 4.0));
  FreeSpaceParams p;
  p.blind_sectors = {{170.0 * kDeg, -170.0 * kDeg}};
  FreeSpaceEstimator fs(p);
  const SegmentedScan s = simulate(world, utm.x() - 1.0, utm.y(), 0.3, ilg::LidarSpec::vlp32c(), 9);
  run(fs, s);
  expectValidAndInFov(fs);
  EXPECT_EQ(fs.grid().valueAt(utm.x() + 8.0, utm.y()), kFree);
  EXPECT_EQ(fs.grid().valueAt(utm.x() + 25.0, utm.y()), kUnknown);
  EXPECT_EQ(fs.grid().valueAt(utm.x() + 5.0, utm.y() + 20.0), kUnknown) << "behind the wall";
  EXPECT_GE(countInBox(fs.grid(), kOccupied, utm.x() + 12.8, utm.x() + 13.2, utm.y() - 1.0, utm.y() + 1.0), 9u);
}

TEST(FreeSpace, EveryCellFollowsThePerBinRule) {
  // The blocks classified whole must agree with the per-cell rule: free iff near limit <= r < free range of the bin.
  const ilg::LidarWorld world = street();
  FreeSpaceParams p;
  p.speckle_kernel_cells = 0;
  p.min_range_m = 1.5;
  p.blind_sectors = {{100.0 * kDeg, 120.0 * kDeg}};
  FreeSpaceEstimator fs(p);
  const SegmentedScan s = simulate(world, 3.1, -0.4, -0.2, ilg::LidarSpec::vlp32c(), 4);
  run(fs, s);
  const LocalOccupancyGrid& g = fs.grid();
  const double step = 2.0 * kPi / static_cast<double>(fs.binCount());
  std::size_t checked = 0, free_cells = 0, mismatches = 0;
  for (std::uint32_t r = 0; r < g.height; ++r) {
    for (std::uint32_t c = 0; c < g.width; ++c) {
      const std::int8_t v = g.at(c, r);
      if (v == kOccupied) continue;
      const Point2 d = g.cellCenter(c, r) - fs.polarOrigin();
      const double range = d.norm(), u = (std::atan2(d.y(), d.x()) + kPi) / step;
      const auto bin = static_cast<std::size_t>(u) % fs.binCount();
      if (std::fabs(u - std::round(u)) < 1e-6) continue;  // on a bin edge: either bin is right
      const double free_range = fs.binFreeRange()[bin], far = fs.binFarLimit()[bin];
      // Ranges are quantised to ~2 mm in the polar table.
      if (std::fabs(range - free_range) < 0.01 || std::fabs(range - fs.nearLimit()) < 0.01 ||
          std::fabs(range - far) < 0.01) {
        continue;
      }
      EXPECT_LE(free_range, far + 1e-4) << "nothing free beyond the field of view";
      const bool free = range >= fs.nearLimit() && range < free_range;
      ++checked;
      free_cells += free ? 1 : 0;
      if ((v == kFree) != free) ++mismatches;
      EXPECT_EQ(fs.cellInFieldOfView(g.index(c, r)), fs.inFieldOfView(g.cellCenter(c, r)));
    }
  }
  EXPECT_GT(checked, 990000u);
  EXPECT_GT(free_cells, 10000u);
  EXPECT_EQ(mismatches, 0u);
}

// ------------------------------------------------------------------------------------------------ grid geometry

TEST(FreeSpace, GridOriginIsSnappedToTheCellLattice) {
  ilg::LidarWorld world;
  world.addBox(carAhead());
  FreeSpaceParams p = smallWindow();
  FreeSpaceEstimator fs(p);
  const Point2 box_face(12.95, 0.1);
  for (const Point2& base : {Point2(-1.0, 0.0), Point2(-0.63, -0.41), Point2(-3.47, 0.77)}) {
    const SegmentedScan s = simulate(world, base.x(), base.y(), 0.1);
    run(fs, s);
    const LocalOccupancyGrid& g = fs.grid();
    EXPECT_EQ(g.width, 500u);
    EXPECT_EQ(g.height, 500u);
    EXPECT_EQ(g.cells.size(), 250000u);
    EXPECT_DOUBLE_EQ(g.resolution_m, 0.2);
    EXPECT_NEAR(g.origin_x_m / 0.2, std::round(g.origin_x_m / 0.2), 1e-9);
    EXPECT_NEAR(g.origin_y_m / 0.2, std::round(g.origin_y_m / 0.2), 1e-9);
    const Point2 sensor = s.sensor_in_map.translation().head<2>();
    EXPECT_LE((fs.polarOrigin() - sensor).cwiseAbs().maxCoeff(), 0.1 + 1e-9) << "window centred on the sensor";
    EXPECT_NEAR(fs.polarOrigin().x(), g.origin_x_m + 50.0, 1e-9);
    // The same map cell holds the same face in every frame.
    EXPECT_TRUE(g.valueAt(box_face.x(), box_face.y()) == kOccupied ||
                g.valueAt(box_face.x() + 0.2, box_face.y()) == kOccupied);
    std::uint32_t c = 0, r = 0;
    ASSERT_TRUE(g.cellAt(box_face.x(), box_face.y(), &c, &r));
    EXPECT_NEAR(g.cellCenter(c, r).x(), 12.9, 1e-9);
  }
  std::uint32_t c = 0, r = 0;
  EXPECT_FALSE(fs.grid().cellAt(1e6, 0.0, &c, &r));
  EXPECT_FALSE(fs.grid().cellAt(std::numeric_limits<double>::quiet_NaN(), 0.0, &c, &r));
  EXPECT_EQ(fs.grid().valueAt(1e6, 0.0), kUnknown);
  EXPECT_NEAR(FreeSpaceEstimator::groundShadowRadius(-25.0 * kDeg, 1.85), 3.967, 0.01);
  EXPECT_TRUE(std::isinf(FreeSpaceEstimator::groundShadowRadius(0.0, 1.85)));
}

// ------------------------------------------------------------------------------------------------ clean-up

TEST(FreeSpace, ClosingFillsIsolatedUnknownCellsButKeepsOccupiedOnes) {
  LocalOccupancyGrid g;
  g.width = 30;
  g.height = 20;
  g.resolution_m = 0.2;
  g.cells.assign(g.width * g.height, kFree);
  g.cells[g.index(5, 5)] = kUnknown;  // isolated speckle
  g.cells[g.index(8, 5)] = kUnknown;  // a 2-cell speckle
  g.cells[g.index(8, 6)] = kUnknown;
  g.cells[g.index(10, 10)] = kOccupied;  // isolated obstacle
  g.cells[g.index(12, 12)] = kOccupied;  // obstacle with an unknown cell beside it
  g.cells[g.index(13, 12)] = kUnknown;
  for (std::uint32_t r = 12; r < 17; ++r) {
    for (std::uint32_t c = 20; c < 25; ++c) g.cells[g.index(c, r)] = kUnknown;  // a real 5x5 hole
  }
  LocalOccupancyGrid off = g;
  ilg::closeUnknownSpeckles(off, 0);
  EXPECT_EQ(off.cells, g.cells);

  ilg::closeUnknownSpeckles(g, 3);
  EXPECT_EQ(g.at(5, 5), kFree);
  EXPECT_EQ(g.at(8, 5), kFree);
  EXPECT_EQ(g.at(8, 6), kFree);
  EXPECT_EQ(g.at(10, 10), kOccupied);
  EXPECT_EQ(g.at(12, 12), kOccupied);
  EXPECT_EQ(g.at(13, 12), kFree);
  for (std::uint32_t r = 12; r < 17; ++r) {
    for (std::uint32_t c = 20; c < 25; ++c) EXPECT_EQ(g.at(c, r), kUnknown) << c << "," << r;
  }
  EXPECT_THROW(ilg::closeUnknownSpeckles(g, 2), ilg::InvalidArgument);
  EXPECT_THROW(ilg::closeUnknownSpeckles(g, 33), ilg::InvalidArgument);
  EXPECT_THROW(ilg::closeUnknownSpeckles(g, -1), ilg::InvalidArgument);
}

/// The same scan through the estimator without (raw) and with the 3-cell speckle closing.
struct RawAndClosed {
  std::unique_ptr<FreeSpaceEstimator> raw, closed;
};
RawAndClosed runRawAndClosed(FreeSpaceParams p, const SegmentedScan& s) {
  RawAndClosed rc;
  p.speckle_kernel_cells = 0;
  rc.raw = std::make_unique<FreeSpaceEstimator>(p);
  run(*rc.raw, s);
  p.speckle_kernel_cells = 3;
  rc.closed = std::make_unique<FreeSpaceEstimator>(p);
  run(*rc.closed, s);
  return rc;
}

TEST(FreeSpace, ClosingNeverFillsTheNarrowShadowOfAPoleOrAPedestrian) {
  // A post 0.25 m wide 25 m ahead: its shadow is 0.3-0.5 m wide at 30-50 m, 1.5-2.5 cells, as narrow as the
  // speckles the closing is for. It is hidden space all the same: the closing must leave it unknown (it made
  // truth-Hidden cells behind people on a crosswalk Free: urban_crossing_pairs_crosswalk, before the fix).
  ilg::LidarWorld world;
  ilg::BoxObstacle post;
  post.center_xy = {25.0, 0.0};
  post.length_m = 0.25;
  post.width_m = 0.25;
  post.height_m = 1.8;
  world.addBox(post);
  const SegmentedScan s = simulate(world, -1.0, 0.0, 0.0);
  const RawAndClosed rc = runRawAndClosed(smallWindow(), s);
  const FreeSpaceEstimator &raw = *rc.raw, &closed = *rc.closed;
  std::size_t shadow = 0, refilled = 0;
  const LocalOccupancyGrid& g = raw.grid();
  for (std::uint32_t r = 0; r < g.height; ++r) {
    for (std::uint32_t c = 0; c < g.width; ++c) {
      const Point2 q = g.cellCenter(c, r);
      // Well inside the shadow's cone from the sensor (at x = 0): |y| / x < 0.125 / 25.
      if (q.x() < 27.0 || q.x() > 48.0 || std::abs(q.y()) > 0.6 * 0.005 * q.x()) continue;
      if (g.at(c, r) != kUnknown || !raw.cellInFieldOfView(g.index(c, r))) continue;
      ++shadow;
      if (closed.grid().at(c, r) != kUnknown) ++refilled;
    }
  }
  EXPECT_GT(shadow, 40u) << "the post's shadow must be in the field of view and unknown without the closing";
  EXPECT_EQ(refilled, 0u) << "of " << shadow << " shadow cells";
}

TEST(FreeSpace, EstimatorClosingFillsBinGapsAndKeepsObstacles) {
  // Bins twice as fine as the sensor's columns, gap filling off: every other bin is empty, which leaves radial
  // unknown stripes narrower than a cell near the sensor.
  const ilg::LidarWorld world = street();
  const SegmentedScan s = simulate(world, -2.0, 0.0, 0.0);
  FreeSpaceParams p = smallWindow();
  p.azimuth_step_rad = 0.1 * kDeg;
  p.fill_single_bin_gaps = false;
  const RawAndClosed rc = runRawAndClosed(p, s);
  const FreeSpaceEstimator &raw = *rc.raw, &closed = *rc.closed;
  EXPECT_GT(closed.stats().speckle_cells_filled, 1000u);
  EXPECT_EQ(countValue(raw.grid(), kFree) + closed.stats().speckle_cells_filled, countValue(closed.grid(), kFree));
  EXPECT_EQ(countValue(raw.grid(), kOccupied), countValue(closed.grid(), kOccupied));
  for (std::size_t i = 0; i < raw.grid().cells.size(); ++i) {
    if (raw.grid().cells[i] == kOccupied) {
      ASSERT_EQ(closed.grid().cells[i], kOccupied);
    }
    if (closed.grid().cells[i] == kFree) {
      ASSERT_TRUE(closed.cellInFieldOfView(i));
    }
  }
  // Gap filling alone repairs the aliasing too.
  p.fill_single_bin_gaps = true;
  p.speckle_kernel_cells = 0;
  FreeSpaceEstimator filled(p);
  run(filled, s);
  EXPECT_GT(filled.stats().bins_gap_filled, 1000u);
  EXPECT_GT(countValue(filled.grid(), kFree), countValue(raw.grid(), kFree) + 1000);
}

// ------------------------------------------------------------------------------------------------ temporal fusion

TEST(FreeSpace, TemporalFusionDecaysShiftsWithTheWindowAndResetsOnTimeJumps) {
  ilg::LidarWorld world;
  world.addBox(carAhead());
  const SegmentedScan s = simulate(world, -1.0, 0.0, 0.0);
  FreeSpaceParams p = smallWindow();
  p.temporal_fusion = true;
  FreeSpaceEstimator fs(p);
  FreeSpaceEstimator instant(smallWindow());
  run(instant, s);
  run(fs, s, 0);
  EXPECT_EQ(fs.grid().cells, instant.grid().cells) << "first frame = the instantaneous grid";

  const Point2 free_cell(25.0, 6.0), shadow(25.0, 0.0), face(12.9, 0.0);
  ASSERT_EQ(fs.grid().valueAt(free_cell.x(), free_cell.y()), kFree);
  ASSERT_TRUE(fs.grid().valueAt(face.x(), face.y()) == kOccupied || fs.grid().valueAt(13.1, 0.0) == kOccupied);
  const bool face_left = fs.grid().valueAt(face.x(), face.y()) == kOccupied;

  // 0.1 s later, moved 3 m forward and 2 m left (15 x 10 cells), seeing nothing: the memory stays, in place.
  const Eigen::Isometry3d moved = ilg::LidarMount().sensorInWorld(ilg::planarPose(2.0, 2.0, 0.0, 0.0));
  runEmpty(fs, moved, 100000000);
  EXPECT_EQ(fs.grid().valueAt(free_cell.x(), free_cell.y()), kFree);
  EXPECT_EQ(fs.grid().valueAt(shadow.x(), shadow.y()), kUnknown);
  EXPECT_EQ(fs.grid().valueAt(face_left ? face.x() : 13.1, 0.0), kOccupied);
  runEmpty(instant, moved, 100000000);
  EXPECT_EQ(countValue(instant.grid(), kFree), 0u) << "without fusion an empty scan is all unknown";

  // At 1 s the free evidence has decayed below the threshold (exp(-1) < 0.5); occupied (2.0) has not yet.
  runEmpty(fs, moved, 1000000000);
  EXPECT_EQ(fs.grid().valueAt(free_cell.x(), free_cell.y()), kUnknown);
  EXPECT_EQ(countValue(fs.grid(), kFree), 0u);
  EXPECT_GT(countValue(fs.grid(), kOccupied), 0u);
  EXPECT_FALSE(fs.stats().fusion_reset);

  // Time goes backwards: the history is dropped and the frame is taken as the first one.
  run(fs, s, 500000000);
  EXPECT_TRUE(fs.stats().fusion_reset);
  run(instant, s);
  EXPECT_EQ(fs.grid().cells, instant.grid().cells);

  // reset() forgets too.
  fs.reset();
  runEmpty(fs, s.sensor_in_map, 600000000);
  EXPECT_EQ(countValue(fs.grid(), kFree), 0u);
  EXPECT_EQ(countValue(fs.grid(), kOccupied), 0u);
}

// ------------------------------------------------------------------------------------------------ robustness

TEST(FreeSpace, EmptyCloudsAreUnknownInsideTheFov) {
  FreeSpaceEstimator fs;
  EXPECT_EQ(countValue(fs.grid(), kUnknown), fs.grid().cells.size()) << "before any update";
  const Eigen::Isometry3d pose = ilg::LidarMount().sensorInWorld(ilg::planarPose(100.3, -50.1, 0.0, 1.0));
  EXPECT_NO_THROW(runEmpty(fs, pose, 0));
  EXPECT_EQ(countValue(fs.grid(), kUnknown), fs.grid().cells.size());
  EXPECT_EQ(fs.grid().width, 1000u);
  EXPECT_EQ(fs.grid().height, 1000u);
  // No ground return: the sensor height falls back to sensor_height (1.85 m), so the VLP-32C limits.
  const double far = 1.85 / std::tan(1.333 * kDeg), near = (1.85 - 0.5) / std::tan(25.0 * kDeg);
  EXPECT_NEAR(ringArea(fs.fieldOfViewOuter()), kPi * far * far, 0.01 * kPi * far * far);
  EXPECT_LT(ringArea(fs.freeSpacePolygon()), kPi * (near + 0.2) * (near + 0.2)) << "only the ego disc";
  EXPECT_EQ(fs.stats().bins_empty, fs.binCount());
  expectValidAndInFov(fs);
}

TEST(FreeSpace, NonFinitePointsAreIgnored) {
  ilg::LidarWorld world;
  world.addBox(carAhead());
  SegmentedScan s = simulate(world, -1.0, 0.0, 0.0);
  FreeSpaceEstimator clean(smallWindow());
  run(clean, s);
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  LidarPoint bad;
  bad.x = nan;
  s.obstacles.insert(s.obstacles.begin() + 10, bad);
  bad.x = 5.0f;
  bad.z = inf;
  s.ground.insert(s.ground.begin() + 3, bad);
  bad.z = 0.0f;
  bad.y = -inf;
  s.obstacles.push_back(bad);
  FreeSpaceEstimator dirty(smallWindow());
  ASSERT_NO_THROW(run(dirty, s));
  EXPECT_EQ(dirty.grid().cells, clean.grid().cells);
  EXPECT_EQ(dirty.stats().points_ignored, clean.stats().points_ignored + 3);
}

TEST(FreeSpace, RejectsBadPosesAndViews) {
  FreeSpaceEstimator fs(smallWindow());
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation().x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(runEmpty(fs, pose, 0), ilg::InvalidArgument);
  PointCloudView broken;
  broken.count = 5;
  EXPECT_THROW(fs.update(broken, PointCloudView(), Eigen::Isometry3d::Identity()), ilg::InvalidArgument);
}

TEST(FreeSpace, BadParamsThrowNamingTheField) {
  const std::vector<std::pair<std::string, std::function<void(FreeSpaceParams&)>>> cases = {
      {"resolution_m", [](FreeSpaceParams& p) { p.resolution_m = 0.0; }},
      {"resolution_m", [](FreeSpaceParams& p) { p.resolution_m = std::numeric_limits<double>::quiet_NaN(); }},
      {"window_size_x_m", [](FreeSpaceParams& p) { p.window_size_x_m = 0.1; }},
      {"window_size_y_m", [](FreeSpaceParams& p) { p.window_size_y_m = -5.0; }},
      {"window_size_x_m", [](FreeSpaceParams& p) { p.window_size_x_m = p.window_size_y_m = 1e4; }},
      {"azimuth_step_rad", [](FreeSpaceParams& p) { p.azimuth_step_rad = 0.0; }},
      {"azimuth_step_rad", [](FreeSpaceParams& p) { p.azimuth_step_rad = 0.5; }},
      {"max_obstacle_height_m", [](FreeSpaceParams& p) { p.max_obstacle_height_m = 0.1; }},
      {"ground_slice_m", [](FreeSpaceParams& p) { p.ground_slice_m = 0.0; }},
      {"ground_slice_m", [](FreeSpaceParams& p) { p.ground_slice_m = 1.0; }},  // 100 slices > 63
      {"near_ground_radius_m", [](FreeSpaceParams& p) { p.near_ground_radius_m = -1.0; }},
      {"fallback_sensor_height_m", [](FreeSpaceParams& p) { p.fallback_sensor_height_m = 0.0; }},
      {"min_range_m", [](FreeSpaceParams& p) { p.min_range_m = -1.0; }},
      {"max_range_m", [](FreeSpaceParams& p) { p.max_range_m = 0.0; }},
      {"blind_sectors[1].end_rad",
       [](FreeSpaceParams& p) {
         p.blind_sectors = {{0.1, 0.2}, {0.0, std::numeric_limits<double>::infinity()}};
       }},
      {"blind_sectors[0]",
       [](FreeSpaceParams& p) {
         p.blind_sectors = {{1.0, 1.0}};
       }},
      {"beam_elevations_rad", [](FreeSpaceParams& p) { p.beam_elevations_rad.clear(); }},
      {"beam_elevations_rad[1]",
       [](FreeSpaceParams& p) {
         p.beam_elevations_rad = {-0.1, 2.0};
       }},
      {"beam_elevations_rad[0]",
       [](FreeSpaceParams& p) { p.beam_elevations_rad = {std::numeric_limits<double>::quiet_NaN()}; }},
      {"min_road_user_height_m", [](FreeSpaceParams& p) { p.min_road_user_height_m = -0.1; }},
      {"min_road_user_height_m",
       [](FreeSpaceParams& p) { p.min_road_user_height_m = std::numeric_limits<double>::infinity(); }},
      {"fov_vertex_step_rad", [](FreeSpaceParams& p) { p.fov_vertex_step_rad = 0.0; }},
      {"fov_vertex_step_rad", [](FreeSpaceParams& p) { p.fov_vertex_step_rad = 0.6; }},
      {"speckle_kernel_cells", [](FreeSpaceParams& p) { p.speckle_kernel_cells = 4; }},
      {"speckle_kernel_cells", [](FreeSpaceParams& p) { p.speckle_kernel_cells = -1; }},
      {"free_polygon_tolerance_m", [](FreeSpaceParams& p) { p.free_polygon_tolerance_m = -0.1; }},
      {"free_polygon_max_vertices", [](FreeSpaceParams& p) { p.free_polygon_max_vertices = 3; }},
      {"fusion_decay_time_s", [](FreeSpaceParams& p) { p.fusion_decay_time_s = 0.0; }},
      {"log_odds_free", [](FreeSpaceParams& p) { p.log_odds_free = 0.5; }},
      {"log_odds_occupied", [](FreeSpaceParams& p) { p.log_odds_occupied = -0.5; }},
      {"log_odds_limit", [](FreeSpaceParams& p) { p.log_odds_limit = 0.0; }},
      {"log_odds_threshold", [](FreeSpaceParams& p) { p.log_odds_threshold = 5.0; }},
  };
  EXPECT_NO_THROW(FreeSpaceParams().validate());
  for (const auto& c : cases) {
    FreeSpaceParams p;
    c.second(p);
    try {
      p.validate();
      ADD_FAILURE() << c.first << ": no throw";
    } catch (const ilg::InvalidArgument& e) {
      EXPECT_NE(std::string(e.what()).find(c.first), std::string::npos) << c.first << " vs " << e.what();
    }
    EXPECT_THROW(FreeSpaceEstimator{p}, ilg::InvalidArgument) << c.first;
  }
}

}  // namespace
