// The field of view along the sweep (issue 15, docs/field_of_view.md): a spinning LiDAR looks at each azimuth from
// the pose it has when its beam points there, so the near disc moves with a fast ego, and a yawing ego leaves a
// wedge unswept. The expected cells are computed here from the sweep's geometry (the beam's azimuth over time from
// the sensor's own pose), not from the estimator's per-bin formulas.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include "interaction_lane_grid/core/common/errors.hpp"
#include "interaction_lane_grid/core/common/geometry.hpp"
#include "interaction_lane_grid/core/perception/deskew.hpp"
#include "interaction_lane_grid/core/perception/free_space.hpp"
#include "interaction_lane_grid/core/sim/lidar_model.hpp"
#include "interaction_lane_grid/core/sim/lidar_world.hpp"

namespace ilg = interaction_lane_grid::core;
using ilg::FreeSpaceEstimator;
using ilg::LidarPoint;
using ilg::LocalOccupancyGrid;
using ilg::Point2;
using ilg::PointCloudView;
using ilg::PoseKnot;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr std::int8_t kFree = LocalOccupancyGrid::kFree;
constexpr std::int8_t kUnknown = LocalOccupancyGrid::kUnknown;
// r_near of the VLP-32C on the ZOE roof: (1.85 - 0.5) / tan(25 deg) (docs/field_of_view.md).
const double kNear = (1.85 - 0.5) / std::tan(25.0 * kPi / 180.0);

ilg::LidarSpec noiseless() {
  ilg::LidarSpec spec = ilg::LidarSpec::vlp32c();
  spec.range_noise_sigma_m = 0.0;
  spec.dropout_probability = 0.0;
  return spec;
}

PointCloudView timedView(const std::vector<LidarPoint>& points) {
  PointCloudView v = PointCloudView::of(points.data(), points.size());
  v.time_offset = static_cast<int>(offsetof(LidarPoint, time));
  return v;
}

/// One sweep of a sensor moving from base pose (x0, y0, yaw0) to (x1, y1, yaw1) over the revolution, deskewed to
/// the stamp (the sweep's start, as the simulator stamps) with poses every 10 ms, split by the truth label.
struct SweptScan {
  std::vector<LidarPoint> ground, obstacles;
  Eigen::Isometry3d stamp_pose = Eigen::Isometry3d::Identity();
  std::vector<PoseKnot> knots;
  ilg::SensorPoseAtTime pose;
  PointCloudView groundView() const { return timedView(ground); }
  PointCloudView obstacleView() const { return timedView(obstacles); }
};

SweptScan sweep(const ilg::LidarWorld& world, double x0, double y0, double yaw0, double x1, double y1, double yaw1) {
  const ilg::LidarSpec spec = noiseless();
  const ilg::LidarMount mount;
  SweptScan s;
  s.pose = ilg::linearSweep(mount.sensorInWorld(ilg::planarPose(x0, y0, 0.0, yaw0)),
                            mount.sensorInWorld(ilg::planarPose(x1, y1, 0.0, yaw1)), spec.sweepPeriod());
  s.stamp_pose = s.pose(0.0);
  std::mt19937_64 rng(3);
  std::vector<LidarPoint> raw;
  ilg::scan(spec, s.pose, world, rng, raw);
  const PointCloudView view = timedView(raw);
  const ilg::PointTimeSpan span = ilg::measurePointTimes(view);
  for (const double t : ilg::poseKnotTimes(span, 0.01)) s.knots.push_back({t, s.pose(t)});
  std::vector<LidarPoint> deskewed = raw;
  ilg::Deskewer deskewer;
  deskewer.deskew(view, span, s.knots, reinterpret_cast<std::uint8_t*>(deskewed.data()));
  for (const LidarPoint& p : deskewed) {
    if (!std::isfinite(p.x)) continue;
    (p.label == ilg::PointLabel::kGround ? s.ground : s.obstacles).push_back(p);
  }
  return s;
}

ilg::FreeSpaceParams window(double size_m) {
  ilg::FreeSpaceParams p;
  p.window_size_x_m = size_m;
  p.window_size_y_m = size_m;
  return p;
}

/// The sensor's 2D position and heading in the stamp's sensor frame at time t of the sweep.
struct Planar {
  Point2 c;
  double yaw;
};
Planar inStampFrame(const SweptScan& s, double t) {
  const Eigen::Isometry3d rel = s.stamp_pose.inverse() * s.pose(t);
  const Eigen::Vector3d x = rel.rotation().col(0);
  return {rel.translation().head<2>(), std::atan2(x.y(), x.x())};
}

/// When the beam of the clockwise VLP-32C (column 0 behind, one revolution per period) points at stamp-frame point
/// @p q: the fixed point of t = T * (clockwise angle from the start azimuth to q's azimuth from the sensor at t) /
/// 2 pi. Returns the sensor's position then.
Point2 sweptFrom(const SweptScan& s, const Point2& q, double period) {
  double t = 0.5 * period;
  Planar p = inStampFrame(s, t);
  for (int i = 0; i < 30; ++i) {
    const Point2 d = q - p.c;
    const double sensor_azimuth = std::atan2(d.y(), d.x()) - p.yaw;  // in the sensor frame at t
    double cw = std::fmod(kPi - sensor_azimuth, 2.0 * kPi);          // clockwise from the start azimuth pi
    if (cw < 0.0) cw += 2.0 * kPi;
    t = period * cw / (2.0 * kPi);
    p = inStampFrame(s, t);
  }
  return p.c;
}

/// The stamp-frame point at (x, y) in the fixed frame.
Point2 fixedPoint(const SweptScan& s, const Point2& stamp_xy) {
  return (s.stamp_pose * Eigen::Vector3d(stamp_xy.x(), stamp_xy.y(), 0.0)).head<2>();
}

}  // namespace

TEST(FreeSpaceSweep, FastStraightEgoNearDiscMovesWithTheSensor) {
  // 22 m/s along +x: the sensor looks ahead half a sweep later, 1.1 m further on, so the unseen near disc ahead
  // reaches 2.9 + 1.1 = 4.0 m from the stamp position, and behind (seen from the end of the sweep on the right of
  // the seam) it is shorter.
  const ilg::LidarWorld world;  // flat empty road
  const SweptScan s = sweep(world, 10.0, 5.0, 0.0, 12.2, 5.0, 0.0);
  const double period = noiseless().sweepPeriod();
  FreeSpaceEstimator moving(window(60.0)), stamp_only(window(60.0));
  moving.update(s.obstacleView(), s.groundView(), s.stamp_pose, 0, s.knots);
  stamp_only.update(s.obstacleView(), s.groundView(), s.stamp_pose, 0);
  EXPECT_TRUE(moving.stats().sweep_followed);
  EXPECT_FALSE(stamp_only.stats().sweep_followed);
  EXPECT_NEAR(moving.stats().sweep_travel_m, 2.2, 0.05);
  EXPECT_EQ(moving.stats().bins_unswept, 0u);

  // Every cell within 6 m: seen (Free: the near ring is free without returns) when outside the near disc about
  // the sensor at the time its beam swept it, unseen (Unknown) inside; the stamp-only FOV says otherwise ahead.
  std::size_t checked = 0, ahead_checked = 0, stamp_wrong_ahead = 0, moving_wrong = 0;
  const LocalOccupancyGrid& g = moving.grid();
  for (double x = -6.0; x <= 6.0; x += 0.2) {
    for (double y = -6.0; y <= 6.0; y += 0.2) {
      const Point2 q(x + 0.1, y + 0.1);  // a cell centre's offset, about (stamp frame: x ahead)
      const double r = q.norm();
      if (r > 6.0 || std::fabs(std::atan2(q.y(), -q.x())) < 15.0 * kPi / 180.0) continue;  // the seam behind
      const double d = (q - sweptFrom(s, q, period)).norm();
      if (std::fabs(d - kNear) < 0.25 || std::fabs(r - kNear) < 0.25) continue;  // cells straddling a circle
      const Point2 p = fixedPoint(s, q);
      const std::int8_t expected = d >= kNear ? kFree : kUnknown;
      ++checked;
      if (g.valueAt(p.x(), p.y()) != expected) {
        ++moving_wrong;
        ADD_FAILURE() << "stamp-frame cell " << q.transpose() << " distance " << d << " from the sweeping sensor";
      }
      EXPECT_EQ(moving.inFieldOfView(p), d >= kNear) << q.transpose();
      EXPECT_EQ(ilg::pointInRing(moving.fieldOfView(), p), d >= kNear) << q.transpose();
      if (q.x() > 3.0 && q.x() < 3.9 && std::fabs(q.y()) < 1.0) {
        ++ahead_checked;
        stamp_wrong_ahead += stamp_only.grid().valueAt(p.x(), p.y()) != expected ? 1 : 0;
      }
    }
  }
  EXPECT_GT(checked, 1500u);
  EXPECT_EQ(moving_wrong, 0u);
  // Today's field of view about the stamp pose calls the cells 2.9 to 4 m ahead Free, though no beam saw them.
  EXPECT_GT(ahead_checked, 20u);
  EXPECT_GT(stamp_wrong_ahead, ahead_checked / 2) << "the stamp-pose disc is the defect this test guards against";
  const Point2 ahead = fixedPoint(s, Point2(3.5, 0.0));
  EXPECT_EQ(stamp_only.grid().valueAt(ahead.x(), ahead.y()), kFree);
  EXPECT_EQ(moving.grid().valueAt(ahead.x(), ahead.y()), kUnknown);
  EXPECT_FALSE(ilg::pointInRing(moving.fieldOfView(), ahead));
  // The far circle moves too: 79.5 m from the sensor looking ahead at mid-sweep is about 80.6 m from the stamp;
  // just right of the seam behind, swept at the end from 2.2 m further on, it is about 77.4 m (the stamp-pose FOV
  // reaches 79.5 m there, though no beam looked that far).
  const double far = moving.stats().fov.far_m;
  EXPECT_TRUE(moving.inFieldOfView(fixedPoint(s, Point2(far + 0.6, 0.0))));
  const Point2 behind = fixedPoint(s, (far - 1.0) * Point2(std::cos(-kPi + 0.1), std::sin(-kPi + 0.1)));
  EXPECT_FALSE(moving.inFieldOfView(behind));
  EXPECT_FALSE(ilg::pointInRing(moving.fieldOfView(), behind));
  EXPECT_TRUE(stamp_only.inFieldOfView(behind));
}

TEST(FreeSpaceSweep, YawingEgoLeavesAWedgeUnsweptOutOfTheFov) {
  // Turning left at 0.5 rad/s on the spot while the head spins clockwise: in the stamp frame the beam covers
  // 2 pi - 0.05 rad, from behind (the start, azimuth pi) clockwise round to -pi + 0.05. The wedge (-pi, -pi + 0.05)
  // behind is not swept in this scan.
  const ilg::LidarWorld world;
  const double turn = 0.5 * noiseless().sweepPeriod();
  const SweptScan s = sweep(world, -3.0, 2.0, 0.3, -3.0, 2.0, 0.3 + turn);
  FreeSpaceEstimator moving(window(160.0)), stamp_only(window(160.0));  // reaches 70 m
  moving.update(s.obstacleView(), s.groundView(), s.stamp_pose, 0, s.knots);
  stamp_only.update(s.obstacleView(), s.groundView(), s.stamp_pose, 0);
  ASSERT_TRUE(moving.stats().sweep_followed);
  const double bins_expected = turn / (2.0 * kPi / static_cast<double>(moving.binCount()));
  EXPECT_NEAR(static_cast<double>(moving.stats().bins_unswept), bins_expected, 1.0);
  // The wedge's sides, exactly: the start ray from the sensor at t = 0 (azimuth pi in the stamp frame) and the end
  // ray from it at t = T (-pi + turn). Points more than 0.3 m inside both sides are unswept, more than 0.3 m
  // outside either are swept (the margin: a bin's half width at 70 m and the polar origin's offset).
  const Planar p0 = inStampFrame(s, 0.0), p1 = inStampFrame(s, noiseless().sweepPeriod());
  const Point2 u0(std::cos(kPi + p0.yaw), std::sin(kPi + p0.yaw)), u1(std::cos(kPi + p1.yaw), std::sin(kPi + p1.yaw));
  auto cross = [](const Point2& a, const Point2& b) { return a.x() * b.y() - a.y() * b.x(); };
  std::size_t in_wedge = 0, stamp_in_fov = 0, swept_checked = 0;
  for (const double r : {20.0, 45.0, 70.0}) {
    for (double a = kPi - 0.1; a < kPi + turn + 0.1; a += 0.001) {
      const Point2 q(r * std::cos(a), r * std::sin(a));
      const double left_of_start = cross(u0, q - p0.c), left_of_end = cross(u1, q - p1.c);
      const Point2 p = fixedPoint(s, q);
      if (left_of_start > 0.3 && left_of_end < -0.3) {
        ++in_wedge;
        EXPECT_FALSE(moving.inFieldOfView(p)) << "r " << r << " a " << a;
        EXPECT_FALSE(ilg::pointInRing(moving.fieldOfView(), p)) << "r " << r << " a " << a;
        EXPECT_NE(moving.grid().valueAt(p.x(), p.y()), kFree) << "r " << r << " a " << a;
        stamp_in_fov += stamp_only.inFieldOfView(p) ? 1 : 0;
      } else if (left_of_start < -0.3 || left_of_end > 0.3) {
        ++swept_checked;
        EXPECT_TRUE(moving.inFieldOfView(p)) << "r " << r << " a " << a;
        EXPECT_TRUE(ilg::pointInRing(moving.fieldOfView(), p)) << "r " << r << " a " << a;
        EXPECT_EQ(moving.grid().valueAt(p.x(), p.y()), kFree) << "r " << r << " a " << a;
      }
    }
  }
  EXPECT_GT(swept_checked, 300u);
  EXPECT_GT(in_wedge, 50u);
  EXPECT_EQ(stamp_in_fov, in_wedge) << "today's annulus counts the unswept wedge as seen";

  // Turning right (with the spin) sweeps a wedge twice: nothing is unswept, and the whole annulus is seen.
  const SweptScan right = sweep(world, -3.0, 2.0, 0.3, -3.0, 2.0, 0.3 - turn);
  moving.update(right.obstacleView(), right.groundView(), right.stamp_pose, 0, right.knots);
  ASSERT_TRUE(moving.stats().sweep_followed);
  EXPECT_EQ(moving.stats().bins_unswept, 0u);
  for (double a = -kPi; a < kPi; a += 0.01) {
    const Point2 p = fixedPoint(right, Point2(30.0 * std::cos(a), 30.0 * std::sin(a)));
    EXPECT_TRUE(moving.inFieldOfView(p)) << "a " << a;
    EXPECT_EQ(moving.grid().valueAt(p.x(), p.y()), kFree) << "a " << a;
  }
}

TEST(FreeSpaceSweep, StaticEgoIsUnchangedBitForBit) {
  // A street with cars and facades, the sensor still: the sweep's poses change nothing, to the bit.
  ilg::LidarWorld world;
  for (int i = 0; i < 8; ++i) {
    ilg::BoxObstacle car;
    car.center_xy = {-30.0 + 8.0 * i, i % 2 == 0 ? 3.5 : -3.5};
    world.addBox(car);
  }
  world.addPrism(ilg::PrismObstacle::wall({-60.0, 9.0}, {60.0, 9.0}, 0.5, 10.0, -1.0));
  const SweptScan s = sweep(world, 1.3, -0.7, 0.2, 1.3, -0.7, 0.2);
  ilg::FreeSpaceParams p = window(100.0);
  p.blind_sectors = {{2.8, -2.9}};  // and a blind sector: the ring's bridges stay as they were
  FreeSpaceEstimator with(p), without(p);
  with.update(s.obstacleView(), s.groundView(), s.stamp_pose, 7, s.knots);
  without.update(s.obstacleView(), s.groundView(), s.stamp_pose, 7);
  EXPECT_FALSE(with.stats().sweep_followed);
  EXPECT_TRUE(with.grid().cells == without.grid().cells);
  EXPECT_EQ(with.fieldOfView(), without.fieldOfView());
  EXPECT_EQ(with.fieldOfViewOuter(), without.fieldOfViewOuter());
  EXPECT_EQ(with.fieldOfViewHole(), without.fieldOfViewHole());
  EXPECT_EQ(with.freeSpacePolygon(), without.freeSpacePolygon());
  EXPECT_EQ(with.binFreeRange(), without.binFreeRange());
  EXPECT_EQ(with.binFarLimit(), without.binFarLimit());
  EXPECT_GT(std::count(with.grid().cells.begin(), with.grid().cells.end(), kFree), 10000);
}

TEST(FreeSpaceSweep, NonFiniteSweepPoseThrows) {
  const ilg::LidarWorld world;
  SweptScan s = sweep(world, 0.0, 0.0, 0.0, 2.0, 0.0, 0.0);
  FreeSpaceEstimator fs(window(40.0));
  s.knots[1].sensor_in_fixed.translation().x() = std::nan("");
  EXPECT_THROW(fs.update(s.obstacleView(), s.groundView(), s.stamp_pose, 0, s.knots), ilg::InvalidArgument);
  s.knots[1].sensor_in_fixed = s.knots[0].sensor_in_fixed;
  s.knots[1].t_s = std::numeric_limits<double>::infinity();
  EXPECT_THROW(fs.update(s.obstacleView(), s.groundView(), s.stamp_pose, 0, s.knots), ilg::InvalidArgument);
}
