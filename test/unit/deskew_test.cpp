// core::Deskewer: hand-computed corrections for a straight drive and a turn, both Velodyne stamp conventions, the
// other drivers' time storage, and the bad inputs that must reject a cloud.

#include "interaction_lane_grid/core/perception/deskew.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include "interaction_lane_grid/core/perception/clustering.hpp"
#include "interaction_lane_grid/core/common/errors.hpp"
#include "interaction_lane_grid/core/sim/lidar_model.hpp"

namespace ilg = interaction_lane_grid::core;

namespace {

constexpr double kPi = 3.14159265358979323846;

struct TimedPoint {
  float x, y, z;
  float time;  // [s after the stamp]
};

ilg::PointCloudView viewOf(const std::vector<TimedPoint>& pts) {
  ilg::PointCloudView v = ilg::PointCloudView::of(pts.data(), pts.size());
  v.time_offset = static_cast<int>(offsetof(TimedPoint, time));
  return v;
}

std::vector<TimedPoint> deskewed(const std::vector<TimedPoint>& in, const std::vector<ilg::PoseKnot>& knots) {
  std::vector<TimedPoint> out = in;
  const ilg::PointCloudView v = viewOf(in);
  ilg::Deskewer d;
  d.deskew(v, ilg::measurePointTimes(v), knots, reinterpret_cast<uint8_t*>(out.data()));
  return out;
}

// Sensor pose of a car driving at speed v [m/s] along its heading (0.3 rad in the fixed frame), at x0 at t = 0.
ilg::PoseKnot straight(double t, double v, double x0 = 100.0) {
  const double yaw = 0.3;
  return {t, ilg::planarPose(x0 + v * t * std::cos(yaw), 50.0 + v * t * std::sin(yaw), 1.85, yaw)};
}

}  // namespace

TEST(DeskewParams, ValidateNamesTheField) {
  EXPECT_NO_THROW(ilg::DeskewParams().validate());
  ilg::DeskewParams p;
  p.max_time_span_s = 0.0;
  try {
    p.validate();
    FAIL() << "max_time_span_s = 0 accepted";
  } catch (const ilg::InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("max_time_span_s"), std::string::npos) << e.what();
  }
  p = ilg::DeskewParams();
  p.time_step_s = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(ilg::Deskewer{p}, ilg::InvalidArgument);
}

// Straight at 20 m/s, stamp at the sweep start (times >= 0, as with timestamp_first_packet and the simulator): a
// point fired at t is seen from 20 t metres further along the heading, so in the sensor frame at the stamp it is
// 20 t metres further ahead: (x + 20 t, y, z) in the sensor's own axes (the heading is the sensor's x).
TEST(Deskewer, StraightDriveStampAtTheSweepStart) {
  const double v = 20.0;
  const std::vector<TimedPoint> in{{10.0f, 2.0f, -1.0f, 0.0f}, {-5.0f, 3.0f, 0.5f, 0.05f}, {0.0f, -8.0f, 0.0f, 0.1f}};
  const auto out = deskewed(in, {straight(0.0, v), straight(0.05, v), straight(0.1, v)});
  EXPECT_NEAR(out[0].x, 10.0, 1e-4);
  EXPECT_NEAR(out[1].x, -5.0 + 1.0, 5e-3);  // 20 m/s * 0.05 s
  EXPECT_NEAR(out[1].y, 3.0, 1e-4);
  EXPECT_NEAR(out[1].z, 0.5, 1e-4);
  EXPECT_NEAR(out[2].x, 2.0, 5e-3);  // 20 m/s * 0.1 s
  EXPECT_NEAR(out[2].y, -8.0, 1e-4);
}

// The same drive with the ROS 1 velodyne_pointcloud convention: stamp at the last packet, times in [-0.1, 0]. A point
// fired 0.1 s before the stamp was seen from 2 m back: it is 2 m less far ahead of the sensor at the stamp. Today's
// clusterer clamped such times to 0, i.e. left them uncorrected.
TEST(Deskewer, StraightDriveStampAtTheSweepEndHasNegativeTimes) {
  const double v = 20.0;
  const std::vector<TimedPoint> in{{10.0f, 2.0f, -1.0f, -0.1f}, {-5.0f, 3.0f, 0.5f, -0.05f}, {0.0f, -8.0f, 0.0f, 0.0f}};
  const ilg::PointTimeSpan span = ilg::measurePointTimes(viewOf(in));
  EXPECT_EQ(ilg::stampConvention(span), ilg::StampConvention::kSweepEnd);
  const std::vector<double> times = ilg::poseKnotTimes(span, 0.03);
  ASSERT_GE(times.size(), 4u);
  EXPECT_NEAR(times.front(), -0.1, 1e-7);  // the float32 time
  EXPECT_EQ(times.back(), 0.0);
  std::vector<ilg::PoseKnot> knots;
  for (double t : times) knots.push_back(straight(t, v));
  const auto out = deskewed(in, knots);
  EXPECT_NEAR(out[0].x, 10.0 - 2.0, 5e-3);
  EXPECT_NEAR(out[0].y, 2.0, 1e-4);
  EXPECT_NEAR(out[1].x, -5.0 - 1.0, 5e-3);
  EXPECT_NEAR(out[2].x, 0.0, 1e-4);
  EXPECT_NEAR(out[2].y, -8.0, 1e-4);
}

// A turn: yaw rate w = 1 rad/s on a circle of radius R = 20 m (20 m/s) about the world point c = (0, 20), starting at
// the origin heading +x, stamp at the start. At time t the sensor is at (R sin wt, R - R cos wt) with yaw wt. A point
// at p in the sensor frame at t is at world c_t + Rot(wt) p; in the stamp's frame (identity) that is the world point.
// At t = 0.1: position (20 sin 0.1, 20 - 20 cos 0.1) = (1.99667, 0.09992); a point 10 m ahead (10, 0, 0) lands at
// (1.99667 + 10 cos 0.1, 0.09992 + 10 sin 0.1) = (11.94671, 1.09825).
TEST(Deskewer, TurnIsCorrectedWithRotationAndArc) {
  const double R = 20.0, w = 1.0;
  auto knot = [&](double t) {
    return ilg::PoseKnot{t, ilg::planarPose(R * std::sin(w * t), R - R * std::cos(w * t), 0.0, w * t)};
  };
  std::vector<ilg::PoseKnot> knots;
  for (int k = 0; k <= 10; ++k) knots.push_back(knot(0.01 * k));  // every 10 ms, as the nodelet samples tf
  const std::vector<TimedPoint> in{{10.0f, 0.0f, 0.0f, 0.1f}, {0.0f, 5.0f, 1.0f, 0.05f}, {3.0f, 4.0f, 0.0f, 0.0f}};
  const auto out = deskewed(in, knots);
  EXPECT_NEAR(out[0].x, 11.94671, 2e-3);
  EXPECT_NEAR(out[0].y, 1.09825, 2e-3);
  // t = 0.05: sensor at (20 sin 0.05, 20 - 20 cos 0.05) = (0.99958, 0.02499), yaw 0.05; (0, 5) -> (-5 sin 0.05,
  // 5 cos 0.05) = (-0.24990, 4.99375) added: (0.74969, 5.01874).
  EXPECT_NEAR(out[1].x, 0.74969, 2e-3);
  EXPECT_NEAR(out[1].y, 5.01874, 2e-3);
  EXPECT_NEAR(out[1].z, 1.0, 1e-4);
  EXPECT_NEAR(out[2].x, 3.0, 1e-4);
  EXPECT_NEAR(out[2].y, 4.0, 1e-4);
  // Two knots only (sweep start and end) put the t = 0.05 point on the chord: off by the sagitta, R (1 - cos 0.05) =
  // 2.5 cm, plus the sweep's rotation: why the nodelet samples tf every 10 ms.
  const auto coarse = deskewed(in, {knot(0.0), knot(0.1)});
  EXPECT_GT(std::hypot(coarse[1].x - 0.74969, coarse[1].y - 5.01874), 0.01);
}

// Both conventions of one sweep give the same cloud up to the pose they are expressed in: deskewed to the end stamp,
// then moved by the ego's 2 m, they equal the start-stamped result.
TEST(Deskewer, BothStampConventionsAgree) {
  const double v = 20.0;
  const std::vector<TimedPoint> start{
      {10.0f, 2.0f, -1.0f, 0.0f}, {-5.0f, 3.0f, 0.5f, 0.04f}, {6.0f, -8.0f, 0.0f, 0.1f}};
  std::vector<TimedPoint> end = start;
  for (TimedPoint& p : end) p.time -= 0.1f;
  const auto a = deskewed(start, {straight(0.0, v), straight(0.1, v)});
  // The same trajectory, its times counted from the sweep's end.
  const auto b = deskewed(end, {{-0.1, straight(0.0, v).sensor_in_fixed}, {0.0, straight(0.1, v).sensor_in_fixed}});
  for (std::size_t i = 0; i < start.size(); ++i) {
    EXPECT_NEAR(a[i].x, b[i].x + 2.0, 5e-3) << i;
    EXPECT_NEAR(a[i].y, b[i].y, 1e-4) << i;
  }
}

TEST(Deskewer, OusterAndHesaiTimeStorage) {
  // Ouster: uint32 ns after the stamp.
  struct OusterPoint {
    float x, y, z, intensity;
    uint32_t t;
  };
  const std::vector<OusterPoint> os{{10.0f, 0.0f, 0.0f, 1.0f, 0u}, {10.0f, 0.0f, 0.0f, 1.0f, 50000000u}};
  ilg::PointCloudView ov = ilg::PointCloudView::of(os.data(), os.size());
  ov.time_offset = static_cast<int>(offsetof(OusterPoint, t));
  ov.time_type = ilg::PointTimeType::kUint32;
  ov.time_scale = 1e-9;
  std::vector<OusterPoint> oout = os;
  ilg::Deskewer d;
  d.deskew(ov, ilg::measurePointTimes(ov), {straight(0.0, 20.0), straight(0.1, 20.0)},
           reinterpret_cast<uint8_t*>(oout.data()));
  EXPECT_NEAR(oout[1].x, 11.0, 5e-3);
  EXPECT_EQ(oout[1].t, 50000000u) << "only x, y, z are written";
  EXPECT_NEAR(d.lastMaxTravel(), 1.0, 0.01);  // 20 m/s up to the last point time, 0.05 s
  // Hesai: float64 absolute seconds; the stamp (here 1.7e9 s, at the sweep end) is the origin.
  struct HesaiPoint {
    float x, y, z, intensity;
    double timestamp;
  };
  const double stamp = 1700000000.25;
  const std::vector<HesaiPoint> hs{{10.0f, 0.0f, 0.0f, 1.0f, stamp - 0.1}, {10.0f, 0.0f, 0.0f, 1.0f, stamp}};
  ilg::PointCloudView hv = ilg::PointCloudView::of(hs.data(), hs.size());
  hv.time_offset = static_cast<int>(offsetof(HesaiPoint, timestamp));
  hv.time_type = ilg::PointTimeType::kFloat64;
  hv.time_origin_s = stamp;
  const ilg::PointTimeSpan span = ilg::measurePointTimes(hv);
  EXPECT_NEAR(span.min_s, -0.1, 1e-6);
  EXPECT_NEAR(span.max_s, 0.0, 1e-6);
  std::vector<HesaiPoint> hout = hs;
  d.deskew(hv, span, {straight(-0.1, 20.0), straight(0.0, 20.0)}, reinterpret_cast<uint8_t*>(hout.data()));
  EXPECT_NEAR(hout[0].x, 8.0, 5e-3);
  EXPECT_NEAR(hout[1].x, 10.0, 1e-4);
}

TEST(Deskewer, BadTimesAndKnotsAreRejected) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<TimedPoint> in{{10.0f, 0.0f, 0.0f, 0.0f}, {5.0f, 0.0f, 0.0f, std::numeric_limits<float>::quiet_NaN()}};
  ilg::PointTimeSpan span = ilg::measurePointTimes(viewOf(in));
  EXPECT_EQ(span.bad, 1u);
  const ilg::DeskewParams params;
  ASSERT_TRUE(ilg::checkPointTimes(span, params).has_value());
  EXPECT_NE(ilg::checkPointTimes(span, params)->find("NaN"), std::string::npos);
  std::vector<TimedPoint> out = in;
  ilg::Deskewer d;
  EXPECT_THROW(d.deskew(viewOf(in), span, {straight(0.0, 1.0)}, reinterpret_cast<uint8_t*>(out.data())),
               ilg::InvalidArgument);
  // A NaN time on a NaN point (an organised cloud's miss) is not a bad time.
  in[1].x = std::numeric_limits<float>::quiet_NaN();
  EXPECT_FALSE(ilg::checkPointTimes(ilg::measurePointTimes(viewOf(in)), params).has_value());
  // Times spanning more than one sweep (e.g. nanoseconds read as seconds): rejected, naming the bound.
  in = {{10.0f, 0.0f, 0.0f, 0.0f}, {5.0f, 0.0f, 0.0f, 0.6f}};
  span = ilg::measurePointTimes(viewOf(in));
  ASSERT_TRUE(ilg::checkPointTimes(span, params).has_value());
  EXPECT_NE(ilg::checkPointTimes(span, params)->find("max_time_span"), std::string::npos);
  // A sweep far from its stamp (an absolute time read as relative, a wrong stamp).
  in = {{10.0f, 0.0f, 0.0f, 3.0f}, {5.0f, 0.0f, 0.0f, 3.05f}};
  EXPECT_TRUE(ilg::checkPointTimes(ilg::measurePointTimes(viewOf(in)), params).has_value());
  // Knots: not covering the times, not increasing, not finite.
  in = {{10.0f, 0.0f, 0.0f, 0.0f}, {5.0f, 0.0f, 0.0f, 0.1f}};
  out = in;
  span = ilg::measurePointTimes(viewOf(in));
  uint8_t* o = reinterpret_cast<uint8_t*>(out.data());
  EXPECT_THROW(d.deskew(viewOf(in), span, {straight(0.0, 1.0), straight(0.05, 1.0)}, o), ilg::InvalidArgument);
  EXPECT_THROW(d.deskew(viewOf(in), span, {straight(0.1, 1.0), straight(0.0, 1.0)}, o), ilg::InvalidArgument);
  EXPECT_THROW(d.deskew(viewOf(in), span, {straight(0.0, 1.0), straight(0.1, nan)}, o), ilg::InvalidArgument);
  EXPECT_THROW(d.deskew(viewOf(in), span, {}, o), ilg::InvalidArgument);
  // No time field.
  ilg::PointCloudView untimed = viewOf(in);
  untimed.time_offset = -1;
  EXPECT_THROW(ilg::measurePointTimes(untimed), ilg::InvalidArgument);
  EXPECT_THROW(ilg::poseKnotTimes(span, 0.0), ilg::InvalidArgument);
}

TEST(Deskewer, NonFinitePointsAreLeftAlone) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const std::vector<TimedPoint> in{{nan, nan, nan, 0.05f}, {10.0f, 0.0f, 0.0f, 0.1f}};
  const auto out = deskewed(in, {straight(0.0, 20.0), straight(0.1, 20.0)});
  EXPECT_TRUE(std::isnan(out[0].x));
  EXPECT_NEAR(out[1].x, 12.0, 5e-3);
}

// A simulated VLP-32C sweep at 20 m/s past a wall along the road: the raw points smear the wall's end by the 2 m the
// car drove; deskewed, each point is within centimetres of where the static sensor at the stamp would have seen it.
TEST(Deskewer, SimulatedSweepLandsOnTheWorld) {
  ilg::LidarWorld world;
  ilg::BoxObstacle wall;
  wall.center_xy = {0.0, 6.0};
  wall.length_m = 30.0;
  wall.width_m = 0.3;
  wall.height_m = 2.0;
  wall.object_id = 7;
  world.addBox(wall);
  const ilg::LidarSpec spec = ilg::LidarSpec::vlp32c();
  const Eigen::Isometry3d start = ilg::planarPose(0.0, 0.0, 1.85, 0.0), end = ilg::planarPose(2.0, 0.0, 1.85, 0.0);
  std::mt19937_64 rng(3);
  std::vector<ilg::LidarPoint> pts;
  ilg::scan(spec, ilg::linearSweep(start, end, spec.sweepPeriod()), world, rng, pts);
  ilg::PointCloudView v = ilg::PointCloudView::of(pts.data(), pts.size());
  v.time_offset = static_cast<int>(offsetof(ilg::LidarPoint, time));
  std::vector<ilg::LidarPoint> out = pts;
  ilg::Deskewer d;
  d.deskew(v, ilg::measurePointTimes(v), {{0.0, start}, {spec.sweepPeriod(), end}},
           reinterpret_cast<uint8_t*>(out.data()));
  double raw_max_x = -1e9, fixed_max_x = -1e9;
  std::size_t on_wall = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    if (pts[i].object_id != 7) continue;
    ++on_wall;
    // In the stamp's frame (the world here) every wall point is on the wall's near face y = 5.85 (range noise 2 cm).
    EXPECT_NEAR(out[i].y, 5.85, 0.1) << i;
    raw_max_x = std::max(raw_max_x, static_cast<double>(pts[i].x));
    fixed_max_x = std::max(fixed_max_x, static_cast<double>(out[i].x));
  }
  ASSERT_GT(on_wall, 1000u);
  EXPECT_NEAR(fixed_max_x, 15.0, 0.15);  // the wall ends at x = 15
  EXPECT_LT(raw_max_x, 14.5);            // the raw end is off by the distance driven when it was swept
}

// The clusterer keeps the firing time of a cluster for the tracker, negative with the velodyne_pointcloud stamp (it
// was clamped to 0 before deskewing moved out of the clusterer).
TEST(Deskewer, ClustersKeepNegativeFiringTimes) {
  std::vector<TimedPoint> pts;
  for (int i = 0; i < 40; ++i) {
    for (int h = 0; h < 4; ++h) pts.push_back({15.0f + 0.1f * i, 4.0f, -1.0f + 0.3f * h, -0.06f});
  }
  ilg::Clusterer clusterer;
  ilg::SweepPose pose;
  pose.sensor_in_base = ilg::planarPose(1.0, 0.0, 1.85, 0.0);
  pose.sensor_in_fixed = pose.sensor_in_base;
  const ilg::ClusteringResult& r = clusterer.cluster(viewOf(pts), pose);
  ASSERT_EQ(r.objects.size(), 1u);
  EXPECT_NEAR(r.objects[0].time_offset, -0.06, 1e-6);
}
