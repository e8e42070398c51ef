#include "interaction_lane_grid/core/perception/clustering.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <map>
#include <new>
#include <random>
#include <string>
#include <vector>

#include "interaction_lane_grid/core/perception/deskew.hpp"
#include "interaction_lane_grid/core/common/errors.hpp"
#include "interaction_lane_grid/core/common/geometry.hpp"
#include "interaction_lane_grid/core/sim/lidar_model.hpp"
#include "interaction_lane_grid/core/sim/lidar_world.hpp"
#include "support/allocation_counter.hpp"

// Heap allocations are counted, to check that clustering a scan of a size seen before allocates nothing.
using interaction_lane_grid::test_support::g_allocations;

namespace ilg = interaction_lane_grid::core;
using ilg::Clusterer;
using ilg::ClusteringParams;
using ilg::Detection;
using ilg::ObjectClass;
using ilg::OrientedBox2;
using ilg::Point2;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

/// A simulated VLP-32C scan on the ZOE roof, with the truth-labelled non-ground points (walls included) as input.
struct SimScan {
  std::vector<ilg::LidarPoint> points;  // deskewed to the stamp (the sweep start) when the sensor moved
  std::vector<ilg::LidarPoint> raw;     // as fired, each point in the sensor frame of its firing time
  ilg::SweepPose pose;

  ilg::PointCloudView view(bool with_time = true) const { return viewOf(points, with_time); }
  ilg::PointCloudView rawView() const { return viewOf(raw, true); }
  static ilg::PointCloudView viewOf(const std::vector<ilg::LidarPoint>& pts, bool with_time) {
    ilg::PointCloudView v = ilg::PointCloudView::of(pts.data(), pts.size());
    if (with_time) v.time_offset = static_cast<int>(offsetof(ilg::LidarPoint, time));
    return v;
  }
};

/// Ego base_link moving from @p base_start to @p base_end during the sweep (equal: static).
SimScan simulate(const ilg::LidarWorld& world, const Eigen::Isometry3d& base_start, const Eigen::Isometry3d& base_end,
                 uint64_t seed = 1) {
  const ilg::LidarSpec spec = ilg::LidarSpec::vlp32c();
  const ilg::LidarMount mount;
  const Eigen::Isometry3d start = mount.sensorInWorld(base_start), end = mount.sensorInWorld(base_end);
  std::mt19937_64 rng(seed);
  std::vector<ilg::LidarPoint> all;
  ilg::scan(spec, ilg::linearSweep(start, end, spec.sweepPeriod()), world, rng, all);
  SimScan s;
  for (const ilg::LidarPoint& p : all) {
    if (p.label == ilg::PointLabel::kRoadUser || p.label == ilg::PointLabel::kStatic) s.points.push_back(p);
  }
  s.raw = s.points;
  if (!start.isApprox(end)) {
    // The clusterer takes deskewed clouds: done here as the ground-segmentation nodelet does it upstream.
    const ilg::PointCloudView v = s.rawView();
    ilg::Deskewer deskewer;
    deskewer.deskew(v, ilg::measurePointTimes(v), {{0.0, start}, {spec.sweepPeriod(), end}},
                    reinterpret_cast<uint8_t*>(s.points.data()));
  }
  s.pose.sensor_in_base = mount.baseToSensor();
  s.pose.sensor_in_fixed = start;
  return s;
}

SimScan simulateStatic(const ilg::LidarWorld& world) {
  const Eigen::Isometry3d base = Eigen::Isometry3d::Identity();
  return simulate(world, base, base);
}

ilg::BoxObstacle car(double x, double y, double yaw, int32_t id) {
  ilg::BoxObstacle b;
  b.center_xy = {x, y};
  b.yaw_rad = yaw;
  b.object_id = id;
  return b;
}

/// The object id most of a detection's points come from, and the fraction that do.
std::pair<int32_t, double> majorityId(const SimScan& scan, const ilg::ClusteringResult& res, const Detection& d) {
  std::map<int32_t, std::size_t> count;
  for (uint32_t k = 0; k < d.num_points; ++k) ++count[scan.points[res.point_indices[d.first_point + k]].object_id];
  std::pair<int32_t, std::size_t> best{-1, 0};
  for (const auto& kv : count) {
    if (kv.second > best.second) best = kv;
  }
  return {best.first, d.num_points > 0 ? static_cast<double>(best.second) / d.num_points : 0.0};
}

/// Heading difference modulo pi (a fitted box has no front) [rad], in [0, pi/2].
double axisError(double a, double b) { return std::abs(std::remainder(a - b, kPi)); }

/// Float x, y, z records for synthetic clouds.
struct Xyz {
  float x, y, z;
};

}  // namespace

// ---------------------------------------------------------------- parameters

TEST(ClusteringParams, DefaultsAreValid) { EXPECT_NO_THROW(ClusteringParams().validate()); }

TEST(ClusteringParams, ValidateNamesTheField) {
  auto expectField = [](ClusteringParams p, const std::string& field) {
    try {
      p.validate();
      ADD_FAILURE() << "no throw for " << field;
    } catch (const ilg::InvalidArgument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  ClusteringParams p;
  p.cell_size = 0.0;
  expectField(p, "cell_size");
  p = ClusteringParams();
  p.cell_size = std::numeric_limits<double>::quiet_NaN();
  expectField(p, "cell_size");
  p = ClusteringParams();
  p.max_height = p.min_height;
  expectField(p, "max_height");
  p = ClusteringParams();
  p.max_range = 1e6;
  expectField(p, "max_range");
  p = ClusteringParams();
  p.min_points = 0;
  expectField(p, "min_points");
  p = ClusteringParams();
  p.max_points = p.min_points - 1;
  expectField(p, "max_points");
  p = ClusteringParams();
  p.max_length = -1.0;
  expectField(p, "max_length");
  p = ClusteringParams();
  p.fine_heading_step = 2.0 * p.coarse_heading_step;
  expectField(p, "fine_heading_step");
  p = ClusteringParams();
  p.structure_min_height = p.max_height;
  expectField(p, "structure_min_height");
  p = ClusteringParams();
  p.fit_max_points = 2;
  expectField(p, "fit_max_points");
  p = ClusteringParams();
  p.ego_half_width = -0.5;
  expectField(p, "ego_half_width");
  p = ClusteringParams();
  p.cell_size = -1.0;
  EXPECT_THROW(Clusterer{p}, ilg::InvalidArgument);
}

// ---------------------------------------------------------------- helpers

TEST(ClusteringGeometry, AlignBoxAxesKeepsTheFootprint) {
  OrientedBox2 b;
  b.centre = {3.0, 4.0};
  b.yaw = 10.0 * kDeg;
  b.length = 4.5;
  b.width = 1.8;
  const OrientedBox2 a = alignBoxAxes(b, 95.0 * kDeg);  // a quarter turn: axes swap
  EXPECT_NEAR(a.yaw, 100.0 * kDeg, 1e-12);
  EXPECT_DOUBLE_EQ(a.length, 1.8);
  EXPECT_DOUBLE_EQ(a.width, 4.5);
  const OrientedBox2 c = alignBoxAxes(b, -175.0 * kDeg);  // half a turn: same sizes
  EXPECT_NEAR(std::abs(ilg::wrapAngle(c.yaw - (-170.0 * kDeg))), 0.0, 1e-12);
  EXPECT_DOUBLE_EQ(c.length, 4.5);
  for (const Point2& p : a.corners()) EXPECT_TRUE(b.contains(p, 1e-9));
}

TEST(ClusteringGeometry, ExpansionKeepsTheSeenCorner) {
  // A car's rear (1.8 m wide, 0.1 m deep) seen from the origin 10 m behind it: it must grow forward, away from us.
  OrientedBox2 rear;
  rear.centre = {10.05, 0.0};
  rear.yaw = 0.0;
  rear.length = 0.1;
  rear.width = 1.8;
  const OrientedBox2 grown = ilg::expandBoxFromViewpoint(rear, Point2(0.0, 0.0), 4.5, 1.8);
  EXPECT_DOUBLE_EQ(grown.length, 4.5);
  EXPECT_DOUBLE_EQ(grown.width, 1.8);
  EXPECT_NEAR(grown.centre.x(), 10.0 + 2.25, 1e-12);  // the rear face at x = 10 stays
  EXPECT_NEAR(grown.centre.y(), 0.0, 1e-12);

  // A side seen from the left: the box grows to the right (negative y), the seen side at y = 2 stays.
  OrientedBox2 side;
  side.centre = {0.0, 2.0};
  side.yaw = 0.0;
  side.length = 4.5;
  side.width = 0.0;
  const OrientedBox2 g2 = ilg::expandBoxFromViewpoint(side, Point2(1.0, 8.0), 4.5, 1.8);
  EXPECT_NEAR(g2.centre.y(), 2.0 - 0.9, 1e-12);
  EXPECT_NEAR(g2.centre.x(), 0.0, 1e-12);
  // Already large enough: unchanged.
  const OrientedBox2 g3 = ilg::expandBoxFromViewpoint(grown, Point2(0.0, 0.0), 4.0, 1.0);
  EXPECT_EQ(g3.centre, grown.centre);
  EXPECT_EQ(g3.length, grown.length);
}

TEST(ClusteringGeometry, ClassFromSize) {
  EXPECT_EQ(ilg::classifyBySize(4.5, 1.8, 1.5), ObjectClass::Car);
  EXPECT_EQ(ilg::classifyBySize(0.3, 1.8, 1.5), ObjectClass::Car);  // a car seen end-on
  EXPECT_EQ(ilg::classifyBySize(10.0, 2.5, 3.5), ObjectClass::Truck);
  EXPECT_EQ(ilg::classifyBySize(0.3, 2.5, 2.3), ObjectClass::Truck);  // a truck's or bus's rear: tall
  EXPECT_NE(ilg::classifyBySize(0.2, 0.2, 2.3), ObjectClass::Truck);  // a post in the height band is not one
  EXPECT_EQ(ilg::classifyBySize(2.0, 0.8, 1.6), ObjectClass::TwoWheeler);
  EXPECT_EQ(ilg::classifyBySize(0.6, 0.6, 1.75), ObjectClass::Pedestrian);
  EXPECT_EQ(ilg::classifyBySize(0.6, 0.6, 0.4), ObjectClass::Unknown);  // a bollard, a bin
}

// ---------------------------------------------------------------- bad input

TEST(Clustering, EmptyCloud) {
  Clusterer clusterer;
  const ilg::ClusteringResult& res = clusterer.cluster(ilg::PointCloudView(), ilg::SweepPose());
  EXPECT_TRUE(res.objects.empty());
  EXPECT_TRUE(res.statics.empty());
  EXPECT_EQ(res.input_points, 0u);
  std::vector<Xyz> none;
  EXPECT_TRUE(clusterer.cluster(ilg::PointCloudView::of(none.data(), 0), ilg::SweepPose()).objects.empty());
}

TEST(Clustering, NonFinitePoseThrows) {
  Clusterer clusterer;
  ilg::SweepPose pose;
  pose.sensor_in_fixed.translation().x() = std::numeric_limits<double>::quiet_NaN();
  std::vector<Xyz> pts{{5.0f, 0.0f, 0.0f}};
  EXPECT_THROW(clusterer.cluster(ilg::PointCloudView::of(pts.data(), pts.size()), pose), ilg::InvalidArgument);
}

TEST(Clustering, NanPointsAreIgnored) {
  ilg::LidarWorld world;
  world.addBox(car(12.0, 3.0, 0.3, 1));
  world.addBox(car(-8.0, -4.0, -1.2, 2));
  const SimScan clean = simulateStatic(world);
  SimScan dirty = clean;
  // Every third point gets a NaN coordinate, plus some infinities; then the clean points again, so the result must
  // equal the clean one's.
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  std::vector<ilg::LidarPoint> bad;
  for (std::size_t i = 0; i < clean.points.size(); ++i) {
    ilg::LidarPoint p = clean.points[i];
    if (i % 3 == 0) p.x = nan;
    if (i % 3 == 1) p.z = nan;
    if (i % 3 == 2) p.y = inf;
    bad.push_back(p);
  }
  dirty.points.insert(dirty.points.begin(), bad.begin(), bad.end());
  Clusterer a, b;
  const ilg::ClusteringResult& ra = a.cluster(clean.view(), clean.pose);
  const ilg::ClusteringResult& rb = b.cluster(dirty.view(), dirty.pose);
  EXPECT_EQ(rb.invalid_points, bad.size());
  ASSERT_EQ(ra.objects.size(), 2u);
  ASSERT_EQ(rb.objects.size(), ra.objects.size());
  for (std::size_t k = 0; k < ra.objects.size(); ++k) {
    EXPECT_EQ(ra.objects[k].num_points, rb.objects[k].num_points);
    EXPECT_NEAR((ra.objects[k].box.centre - rb.objects[k].box.centre).norm(), 0.0, 1e-9);
  }
}

TEST(Clustering, HeightBandAndEgoFootprint) {
  // Synthetic points in the sensor frame, sensor 1.85 m above base_link: a column at (10, 0) from the ground to 3 m,
  // and points on the ego's own bonnet.
  ilg::SweepPose pose = ilg::SweepPose::fromBase(Eigen::Isometry3d::Identity(), ilg::LidarMount().baseToSensor());
  std::vector<Xyz> pts;
  for (int k = 0; k <= 30; ++k) {
    for (int j = 0; j < 10; ++j) pts.push_back({9.0f + 0.05f * j, 0.0f, static_cast<float>(0.1 * k - 1.85)});
  }
  const std::size_t column = pts.size();
  for (int j = 0; j < 20; ++j) pts.push_back({1.0f + 0.05f * j, 0.2f, -1.0f});  // base x = 2..3, z = 0.85: the ego
  Clusterer clusterer;
  const ilg::ClusteringResult& res = clusterer.cluster(ilg::PointCloudView::of(pts.data(), pts.size()), pose);
  ASSERT_EQ(res.objects.size() + res.statics.size(), 1u);
  const Detection& d = res.objects.empty() ? res.statics[0] : res.objects[0];
  // Kept: base z in [0.2, 2.5], i.e. k = 2..25.
  EXPECT_EQ(d.num_points, 24u * 10u);
  EXPECT_NEAR(d.z_bottom, 0.2, 1e-5);
  EXPECT_NEAR(d.height, 2.3, 1e-5);
  EXPECT_EQ(res.filtered_points, column - 240u + 20u);
}

TEST(Clustering, LabelsSelectPointsInPlace) {
  // The whole scan (ground included) with per-point labels gives what the copied non-ground subset gives.
  ilg::LidarWorld world;
  world.addBox(car(12.0, 3.0, 0.3, 1));
  world.addBox(car(-8.0, -4.0, -1.2, 2));
  const ilg::LidarSpec spec = ilg::LidarSpec::vlp32c();
  const ilg::LidarMount mount;
  std::mt19937_64 rng(5);
  std::vector<ilg::LidarPoint> all;
  ilg::scan(spec, mount.sensorInWorld(Eigen::Isometry3d::Identity()), world, rng, all);
  std::vector<ilg::LidarPoint> subset;
  std::vector<uint8_t> labels;
  for (const ilg::LidarPoint& p : all) {
    labels.push_back(p.label == ilg::PointLabel::kGround ? 1 : 2);
    if (p.label != ilg::PointLabel::kGround) subset.push_back(p);
  }
  const ilg::SweepPose pose = ilg::SweepPose::fromBase(Eigen::Isometry3d::Identity(), mount.baseToSensor());
  Clusterer a, b;
  const ilg::ClusteringResult& ra = a.cluster(ilg::PointCloudView::of(subset.data(), subset.size()), pose);
  ilg::PointSelection sel;
  sel.labels = labels.data();
  sel.keep_label = 2;
  const ilg::ClusteringResult& rb = b.cluster(ilg::PointCloudView::of(all.data(), all.size()), pose, sel);
  ASSERT_EQ(ra.objects.size(), 2u);
  ASSERT_EQ(rb.objects.size(), 2u);
  for (std::size_t k = 0; k < 2; ++k) {
    EXPECT_EQ(ra.objects[k].num_points, rb.objects[k].num_points);
    EXPECT_NEAR((ra.objects[k].box.centre - rb.objects[k].box.centre).norm(), 0.0, 1e-9);
    // Indices refer to the cloud that was passed.
    const uint32_t idx = rb.point_indices[rb.objects[k].first_point];
    EXPECT_NE(all[idx].label, ilg::PointLabel::kGround);
  }
}

TEST(Clustering, HeightsAboveGroundFollowSlopes) {
  // A 6 % slope down ahead: a car 35 m ahead stands 2 m below the base_link plane, under the flat height band.
  // Per-point heights above the local ground (here the simulator's exact ground) keep it.
  ilg::LidarWorld world(ilg::GroundModel::slope(0.06, kPi));  // rises towards -x, falls ahead
  ilg::BoxObstacle ahead = car(35.0, 0.0, 0.0, 1);
  ahead.z_bottom_m = world.groundHeight(35.0, 0.0);
  world.addBox(ahead);
  const SimScan scan = simulateStatic(world);
  std::vector<float> heights;
  for (const ilg::LidarPoint& p : scan.points) {
    const Eigen::Vector3d q = scan.pose.sensor_in_fixed * Eigen::Vector3d(p.x, p.y, p.z);
    heights.push_back(static_cast<float>(q.z() - world.groundHeight(q.x(), q.y())));
  }
  Clusterer flat, local;
  EXPECT_TRUE(flat.cluster(scan.view(), scan.pose).objects.empty());
  ilg::PointSelection sel;
  sel.height_above_ground = heights.data();
  const ilg::ClusteringResult& res = local.cluster(scan.view(), scan.pose, sel);
  ASSERT_EQ(res.objects.size(), 1u);
  EXPECT_EQ(res.objects[0].cls, ObjectClass::Car);
  EXPECT_NEAR(res.objects[0].box.centre.x(), 35.0, 0.3);
  // A NaN height drops its point.
  heights.assign(heights.size(), std::numeric_limits<float>::quiet_NaN());
  EXPECT_TRUE(local.cluster(scan.view(), scan.pose, sel).objects.empty());
}

// ---------------------------------------------------------------- clusters and boxes on simulated scans

TEST(Clustering, SeparatesNearbyCarsAndKeepsThemWhole) {
  ilg::LidarWorld world;
  // Two cars side by side 1 m apart, a queue with a 1.5 m gap, a car right beside the ego (its roof rows are sparse
  // and disconnected on the grid: they must be absorbed, not become extra objects).
  world.addBox(car(15.0, 1.4, 0.0, 1));
  world.addBox(car(15.0, -1.4, 0.0, 2));
  world.addBox(car(-12.0, 3.5, 0.0, 3));
  world.addBox(car(-18.0, 3.5, 0.0, 4));
  world.addBox(car(2.0, -5.0, 0.0, 5));
  const SimScan scan = simulateStatic(world);
  Clusterer clusterer;
  const ilg::ClusteringResult& res = clusterer.cluster(scan.view(), scan.pose);
  std::map<int32_t, int> per_id;
  for (const Detection& d : res.objects) {
    const auto [id, purity] = majorityId(scan, res, d);
    EXPECT_GE(purity, 0.99) << "cluster mixes objects, majority " << id;
    ++per_id[id];
    const ilg::BoxObstacle& truth = world.boxes()[static_cast<std::size_t>(id - 1)];
    EXPECT_EQ(d.cls, ObjectClass::Car) << id;
    EXPECT_LT((d.box.centre - truth.center_xy).norm(), 0.35) << id;
    EXPECT_LT(axisError(d.box.yaw, truth.yaw_rad), 2.0 * kDeg) << id;
  }
  EXPECT_TRUE(res.statics.empty());
  for (int id = 1; id <= 5; ++id) EXPECT_EQ(per_id[id], 1) << "car " << id;
  EXPECT_EQ(res.objects.size(), 5u);
  // Point indices refer to the input cloud and no point is in two clusters.
  std::vector<char> seen(scan.points.size(), 0);
  for (uint32_t idx : res.point_indices) {
    ASSERT_LT(idx, scan.points.size());
    EXPECT_EQ(seen[idx], 0);
    seen[idx] = 1;
  }
}

TEST(Clustering, LShapeHeadingOfPartlySeenCars) {
  // Cars all round at 8..35 m with headings off the search grid: each shows one or two sides only.
  ilg::LidarWorld world;
  int id = 1;
  for (int k = 0; k < 12; ++k) {
    const double bearing = k * 30.0 * kDeg;
    const double range = 8.0 + 2.5 * k;
    world.addBox(car(range * std::cos(bearing), range * std::sin(bearing), (3.0 + 17.3 * k) * kDeg, id++));
  }
  const SimScan scan = simulateStatic(world);
  Clusterer clusterer;
  const ilg::ClusteringResult& res = clusterer.cluster(scan.view(), scan.pose);
  ASSERT_EQ(res.objects.size(), world.boxes().size());
  double err2 = 0.0, max_err = 0.0, centre_err2 = 0.0;
  for (const Detection& d : res.objects) {
    const ilg::BoxObstacle& truth = world.boxes()[static_cast<std::size_t>(majorityId(scan, res, d).first - 1)];
    const double e = axisError(d.box.yaw, truth.yaw_rad);
    err2 += e * e;
    max_err = std::max(max_err, e);
    centre_err2 += (d.box.centre - truth.center_xy).squaredNorm();
    EXPECT_EQ(d.cls, ObjectClass::Car);
    EXPECT_NEAR(d.box.length, 4.5, 0.25);
    EXPECT_NEAR(d.box.width, 1.8, 0.25);
    // The grown box still covers what was seen and lies on the truth.
    EXPECT_LT((d.box.centre - truth.center_xy).norm(), 0.4);
  }
  const double n = static_cast<double>(res.objects.size());
  std::printf("L-shape fit over %zu partly seen cars: heading RMS %.2f deg (max %.2f), centre RMS %.3f m\n",
              res.objects.size(), std::sqrt(err2 / n) / kDeg, max_err / kDeg, std::sqrt(centre_err2 / n));
  EXPECT_LT(max_err, 3.0 * kDeg);
}

TEST(Clustering, TruckRearSeenHeadOnIsATruckAlongTheLineOfSight) {
  // Trucks and buses 2.5-2.6 m wide (EU: 2.55, refrigerated 2.6) straight ahead, only their rear in view: the rear is
  // the width (not a 2.6 m long car turned by 90 deg), the class is truck from the rear's height, and the box is
  // grown to the truck's size away from the sensor, its rear where the points are.
  for (const double width : {2.5, 2.55, 2.6}) {
    for (const double range : {12.0, 25.0, 40.0}) {
      ilg::LidarWorld world;
      ilg::BoxObstacle truck = car(range + 5.0, 0.0, 0.0, 1);
      truck.length_m = 10.0;
      truck.width_m = width;
      truck.height_m = 3.3;
      world.addBox(truck);
      const SimScan scan = simulateStatic(world);
      Clusterer clusterer;
      const ilg::ClusteringResult& res = clusterer.cluster(scan.view(), scan.pose);
      ASSERT_EQ(res.objects.size(), 1u) << width << " m wide at " << range << " m";
      const Detection& d = res.objects[0];
      EXPECT_EQ(d.cls, ObjectClass::Truck) << width << " m wide at " << range << " m";
      EXPECT_LT(axisError(d.box.yaw, 0.0), 3.0 * kDeg) << width << " m wide at " << range << " m";
      EXPECT_NEAR(d.box.width, width, 0.3) << width << " m wide at " << range << " m";
      EXPECT_NEAR(d.box.centre.x() - 0.5 * d.box.length, range, 0.2) << width << " m wide at " << range << " m";
    }
  }
}

TEST(Clustering, CarSeenEndOnIsGrownAwayFromTheSensor) {
  // Straight ahead, seen from behind: only its rear and, when close, a row or two of roof.
  for (double x : {10.0, 25.0, 40.0}) {
    ilg::LidarWorld world;
    world.addBox(car(x, 0.0, 0.0, 1));
    const SimScan scan = simulateStatic(world);
    Clusterer clusterer;
    const ilg::ClusteringResult& res = clusterer.cluster(scan.view(), scan.pose);
    ASSERT_EQ(res.objects.size(), 1u) << x;
    const Detection& d = res.objects[0];
    std::printf("car end-on at %.0f m: seen %.2f x %.2f m, heading error %.2f deg\n", x, d.observed.length,
                d.observed.width, axisError(d.box.yaw, 0.0) / kDeg);
    EXPECT_EQ(d.cls, ObjectClass::Car) << x;
    EXPECT_LT(axisError(d.box.yaw, 0.0), 2.0 * kDeg) << x;
    EXPECT_NEAR(d.box.length, 4.5, 0.1) << x;
    // The rear face (x - 2.25) is where the points are; the box extends forward from it.
    EXPECT_NEAR(d.box.centre.x() - 0.5 * d.box.length, x - 2.25, 0.1) << x;
    EXPECT_NEAR(d.box.centre.y(), 0.0, 0.1) << x;
  }
}

TEST(Clustering, ClassesOfOtherRoadUsers) {
  ilg::LidarWorld world;
  ilg::BoxObstacle truck = car(20.0, -5.0, 0.2, 1);
  truck.length_m = 10.0;
  truck.width_m = 2.5;
  truck.height_m = 3.5;
  world.addBox(truck);
  ilg::BoxObstacle ped = car(8.0, 6.0, 0.0, 2);
  ped.length_m = ped.width_m = 0.6;
  ped.height_m = 1.75;
  world.addBox(ped);
  ilg::BoxObstacle bike = car(-10.0, 4.0, 0.0, 3);  // seen from the side
  bike.length_m = 2.0;
  bike.width_m = 0.8;
  bike.height_m = 1.6;
  world.addBox(bike);
  const SimScan scan = simulateStatic(world);
  Clusterer clusterer;
  const ilg::ClusteringResult& res = clusterer.cluster(scan.view(), scan.pose);
  ASSERT_EQ(res.objects.size(), 3u);
  std::map<int32_t, ObjectClass> cls;
  for (const Detection& d : res.objects) cls[majorityId(scan, res, d).first] = d.cls;
  EXPECT_EQ(cls[1], ObjectClass::Truck);
  EXPECT_EQ(cls[2], ObjectClass::Pedestrian);
  // A two-wheeler seen side-on is as long as a car is wide: size alone calls it a car end-on (the tracker revises it
  // once it moves along its length). Accept either; it must not be lost.
  EXPECT_TRUE(cls[3] == ObjectClass::TwoWheeler || cls[3] == ObjectClass::Car);
}

TEST(Clustering, WallIsStaticNotARoadUser) {
  ilg::LidarWorld world;
  world.addPrism(ilg::PrismObstacle::wall({-50.0, 7.0}, {50.0, 7.0}, 0.4, 10.0, 0.0, 1001));  // one huge cluster
  world.addBox(car(10.0, 3.0, 0.0, 1));
  world.addBox(car(-6.0, -3.0, 0.0, 2));
  const SimScan scan = simulateStatic(world);
  Clusterer clusterer;
  const ilg::ClusteringResult& res = clusterer.cluster(scan.view(), scan.pose);
  ASSERT_FALSE(res.statics.empty());
  std::size_t wall_points = 0;
  for (const Detection& d : res.statics) {
    EXPECT_EQ(majorityId(scan, res, d).first, 1001);
    wall_points += d.num_points;
  }
  EXPECT_GT(wall_points, 5000u);
  ASSERT_EQ(res.objects.size(), 2u);
  for (const Detection& d : res.objects) EXPECT_NE(majorityId(scan, res, d).first, 1001);

  // Too many points is static too, whatever its size.
  ClusteringParams few;
  few.max_points = 100;
  Clusterer strict(few);
  const ilg::ClusteringResult& r2 = strict.cluster(scan.view(), scan.pose);
  EXPECT_TRUE(r2.objects.empty());
  EXPECT_GE(r2.statics.size(), 3u);
}

TEST(Clustering, WallPiecesBetweenCarShadowsAreStatic) {
  // A tall facade 12 m to the side behind a row of parked cars: the cars cut it into short pieces that look like
  // cars or pedestrians; the facade rising above 4.2 m marks them as structure.
  ilg::LidarWorld world;
  world.addPrism(ilg::PrismObstacle::wall({-60.0, -12.0}, {60.0, -12.0}, 0.5, 8.0, 0.0, 1001));
  for (int k = 0; k < 8; ++k) world.addBox(car(-35.0 + 10.0 * k, -8.0, 0.0, k + 1));
  const SimScan scan = simulateStatic(world);
  Clusterer clusterer;
  const ilg::ClusteringResult& res = clusterer.cluster(scan.view(), scan.pose);
  std::size_t wall_objects = 0;
  for (const Detection& d : res.objects) wall_objects += majorityId(scan, res, d).first == 1001 ? 1 : 0;
  EXPECT_EQ(wall_objects, 0u);
  EXPECT_EQ(res.objects.size(), 8u);
  ClusteringParams off;
  off.reject_structures = false;
  Clusterer permissive(off);
  const ilg::ClusteringResult& r2 = permissive.cluster(scan.view(), scan.pose);
  EXPECT_GT(r2.objects.size(), 8u);  // without the check the pieces are road-user candidates
}

TEST(Clustering, MotionCompensationDuringTheSweep) {
  // Ego at 20 m/s: without compensation a static car is smeared by up to 2 m depending on when it is swept. Deskewed
  // (core::Deskewer, upstream of the clusterer), every static car lands where it is.
  ilg::LidarWorld world;
  world.addBox(car(20.0, 4.0, 0.0, 1));
  world.addBox(car(-15.0, 4.0, 0.0, 2));  // behind: swept at the start and the end (the seam)
  world.addBox(car(5.0, -6.0, 0.0, 3));
  world.addBox(car(-6.0, -6.0, 0.0, 4));
  const Eigen::Isometry3d start = ilg::planarPose(0.0, 0.0, 0.0, 0.0), end = ilg::planarPose(2.0, 0.0, 0.0, 0.0);
  const SimScan scan = simulate(world, start, end);
  Clusterer clusterer;
  const ilg::ClusteringResult& res = clusterer.cluster(scan.view(true), scan.pose);
  double worst = 0.0;
  for (const Detection& d : res.objects) {
    const auto [id, purity] = majorityId(scan, res, d);
    const double e = (d.box.centre - world.boxes()[static_cast<std::size_t>(id - 1)].center_xy).norm();
    worst = std::max(worst, e);
  }
  EXPECT_EQ(res.objects.size(), 4u);
  EXPECT_LT(worst, 0.3);

  // The raw cloud, every point placed with the start pose: some car is off by more than half a metre.
  Clusterer uncompensated;
  const ilg::ClusteringResult& r2 = uncompensated.cluster(scan.rawView(), scan.pose);
  double worst2 = 0.0;
  for (const Detection& d : r2.objects) {
    const int32_t id = majorityId(scan, r2, d).first;
    if (id < 1) continue;
    worst2 = std::max(worst2, (d.box.centre - world.boxes()[static_cast<std::size_t>(id - 1)].center_xy).norm());
  }
  EXPECT_GT(worst2, 0.5);
}

TEST(Clustering, NoAllocationOnceWarm) {
  ilg::LidarWorld world;
  for (int k = 0; k < 10; ++k) world.addBox(car(-30.0 + 7.0 * k, k % 2 == 0 ? 3.5 : -3.5, 0.0, k + 1));
  world.addPrism(ilg::PrismObstacle::wall({-60.0, 9.0}, {60.0, 9.0}, 0.5, 10.0, 0.0, 1001));
  const SimScan scan = simulateStatic(world);
  Clusterer clusterer;
  clusterer.cluster(scan.view(), scan.pose);
  const std::size_t before = g_allocations.load();
  const ilg::ClusteringResult& res = clusterer.cluster(scan.view(), scan.pose);
  EXPECT_EQ(g_allocations.load() - before, 0u);
  EXPECT_EQ(res.objects.size(), 10u);
}
