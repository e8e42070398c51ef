// compensateRoadUserMotion (core/perception/road_user_motion.hpp): the points of a moving tracked road user, in a
// deskewed cloud where they are where the road user was when swept, are moved back to the stamp.

#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include <gtest/gtest.h>

#include "interaction_lane_grid/core/common/errors.hpp"
#include "interaction_lane_grid/core/perception/road_user_motion.hpp"

namespace ilg = interaction_lane_grid::core;

namespace {

struct Pt {
  float x, y, z;
  float time;  // s after the stamp (Velodyne)
};
struct OusterPt {
  float x, y, z;
  uint32_t t;  // ns after the stamp (sweep start)
};
struct HesaiPt {
  float x, y, z;
  double timestamp;  // absolute s
};

// A car at 10 m/s along +x, centred at (10, 3) at the stamp (fixed frame), box 4.5 x 1.8.
ilg::TrackedObject movingCar(bool moving = true) {
  ilg::TrackedObject o;
  o.id = 1;
  o.cls = ilg::ObjectClass::Car;
  o.box.centre = {10.0, 3.0};
  o.box.yaw = 0.0;
  o.box.length = 4.5;
  o.box.width = 1.8;
  o.velocity = {10.0, 0.0};
  o.moving = moving;
  return o;
}

// Points on the car's right side (y = 2.1 at the stamp) swept at times @p t0 .. t0 + 0.03 s, where the car was then.
template <typename P, typename SetTime>
std::vector<P> sideOfCar(const Eigen::Isometry3d& sensor_in_fixed, double t0, SetTime set) {
  std::vector<P> pts;
  for (int k = 0; k < 10; ++k) {
    const double t = t0 + 0.003 * k;
    const Eigen::Vector3d at_stamp(8.0 + 0.4 * k, 2.1, 0.8);
    const Eigen::Vector3d swept = at_stamp + t * Eigen::Vector3d(10.0, 0.0, 0.0);
    const Eigen::Vector3f s = (sensor_in_fixed.inverse() * swept).cast<float>();
    P p{};
    p.x = s.x();
    p.y = s.y();
    p.z = s.z();
    set(p, t);
    pts.push_back(p);
  }
  return pts;
}

ilg::PointCloudView viewOf(const std::vector<Pt>& pts) {
  ilg::PointCloudView v = ilg::PointCloudView::of(pts.data(), pts.size());
  v.time_offset = offsetof(Pt, time);
  return v;
}

// Fixed-frame position of point i of a compensated view.
Eigen::Vector3d fixedOf(const ilg::PointCloudView& v, std::size_t i, const Eigen::Isometry3d& sensor_in_fixed) {
  return sensor_in_fixed * Eigen::Vector3d(v.x(i), v.y(i), v.z(i));
}

void expectAtStamp(const ilg::PointCloudView& out, const Eigen::Isometry3d& pose) {
  ASSERT_EQ(out.count, 10u);
  for (std::size_t k = 0; k < out.count; ++k) {
    const Eigen::Vector3d p = fixedOf(out, k, pose);
    EXPECT_NEAR(p.x(), 8.0 + 0.4 * static_cast<double>(k), 1e-4) << k;
    EXPECT_NEAR(p.y(), 2.1, 1e-4) << k;
    EXPECT_NEAR(p.z(), 0.8, 1e-4) << k;
    EXPECT_NEAR(out.time(k), 0.0, 1e-9) << "a compensated point holds at the stamp";
  }
}

}  // namespace

TEST(RoadUserMotion, StampAtSweepEndNegativeTimes) {
  const Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  const auto pts = sideOfCar<Pt>(pose, -0.09, [](Pt& p, double t) { p.time = static_cast<float>(t); });
  std::vector<uint8_t> bytes;
  ilg::RoadUserMotionStats st;
  const auto out = ilg::compensateRoadUserMotion(viewOf(pts), {movingCar()}, pose, {}, bytes, &st);
  EXPECT_EQ(out.data, bytes.data());
  EXPECT_EQ(st.tracks, 1u);
  EXPECT_EQ(st.points, 10u);
  EXPECT_NEAR(st.max_shift_m, 0.9, 1e-6);
  expectAtStamp(out, pose);
  // The input is not modified.
  EXPECT_FLOAT_EQ(pts[0].x, static_cast<float>(8.0 - 0.9));
}

TEST(RoadUserMotion, StampAtSweepStartPositiveTimesAndARotatedSensor) {
  // The sensor turned 90 degrees and elsewhere: the velocity is rotated into its frame.
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translate(Eigen::Vector3d(2.0, -1.0, 1.8));
  pose.rotate(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()));
  const auto pts = sideOfCar<Pt>(pose, 0.05, [](Pt& p, double t) { p.time = static_cast<float>(t); });
  std::vector<uint8_t> bytes;
  expectAtStamp(ilg::compensateRoadUserMotion(viewOf(pts), {movingCar()}, pose, {}, bytes), pose);
}

TEST(RoadUserMotion, OusterNanosecondsAndHesaiAbsoluteTimes) {
  const Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  {
    const auto pts = sideOfCar<OusterPt>(
        pose, 0.02, [](OusterPt& p, double t) { p.t = static_cast<uint32_t>(std::llround(t * 1e9)); });
    ilg::PointCloudView v = ilg::PointCloudView::of(pts.data(), pts.size());
    v.time_offset = offsetof(OusterPt, t);
    v.time_type = ilg::PointTimeType::kUint32;
    v.time_scale = 1e-9;
    std::vector<uint8_t> bytes;
    expectAtStamp(ilg::compensateRoadUserMotion(v, {movingCar()}, pose, {}, bytes), pose);
  }
  {
    const double stamp = 1.7e9 + 0.25;
    const auto pts = sideOfCar<HesaiPt>(pose, -0.06, [&](HesaiPt& p, double t) { p.timestamp = stamp + t; });
    ilg::PointCloudView v = ilg::PointCloudView::of(pts.data(), pts.size());
    v.time_offset = offsetof(HesaiPt, timestamp);
    v.time_type = ilg::PointTimeType::kFloat64;
    v.time_origin_s = stamp;
    std::vector<uint8_t> bytes;
    const auto out = ilg::compensateRoadUserMotion(v, {movingCar()}, pose, {}, bytes);
    // Absolute float64 times at 1.7e9 s keep ~0.2 us: the positions are right to 2 um at 10 m/s.
    expectAtStamp(out, pose);
  }
}

TEST(RoadUserMotion, StoppedTracksStaticPointsAndUntimedCloudsStayPut) {
  const Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  auto pts = sideOfCar<Pt>(pose, -0.09, [](Pt& p, double t) { p.time = static_cast<float>(t); });
  std::vector<uint8_t> bytes;
  ilg::RoadUserMotionStats st;
  // Not flagged moving (velocity noise on a stopped car): untouched, the input itself returned.
  auto out = ilg::compensateRoadUserMotion(viewOf(pts), {movingCar(false)}, pose, {}, bytes, &st);
  EXPECT_EQ(out.data, reinterpret_cast<const uint8_t*>(pts.data()));
  EXPECT_EQ(st.points, 0u);
  // A wall 1 m beside the moving car's box (beyond the margin) stays where it was swept.
  std::vector<Pt> wall;
  for (int k = 0; k < 5; ++k) wall.push_back({9.0f + k, 4.9f, 0.5f, -0.05f});
  out = ilg::compensateRoadUserMotion(viewOf(wall), {movingCar()}, pose, {}, bytes, &st);
  EXPECT_EQ(out.data, reinterpret_cast<const uint8_t*>(wall.data()));
  // Without a time field nothing can be compensated.
  ilg::PointCloudView untimed = viewOf(pts);
  untimed.time_offset = -1;
  out = ilg::compensateRoadUserMotion(untimed, {movingCar()}, pose, {}, bytes, &st);
  EXPECT_EQ(out.data, untimed.data);
  // Disabled.
  ilg::RoadUserMotionParams off;
  off.enabled = false;
  out = ilg::compensateRoadUserMotion(viewOf(pts), {movingCar()}, pose, off, bytes, &st);
  EXPECT_EQ(out.data, reinterpret_cast<const uint8_t*>(pts.data()));
  // Mixed cloud: only the car's points move, NaN points stay NaN.
  pts.push_back({NAN, NAN, NAN, -0.05f});
  pts.push_back(wall[0]);
  out = ilg::compensateRoadUserMotion(viewOf(pts), {movingCar()}, pose, {}, bytes, &st);
  EXPECT_EQ(st.points, 10u);
  EXPECT_TRUE(std::isnan(out.x(10)));
  EXPECT_FLOAT_EQ(out.x(11), 9.0f);
  EXPECT_FLOAT_EQ(out.time(11), -0.05f);
}

TEST(RoadUserMotion, BadInputThrows) {
  const std::vector<Pt> pts{{1.0f, 2.0f, 0.5f, 0.0f}};
  std::vector<uint8_t> bytes;
  ilg::RoadUserMotionParams bad;
  bad.box_margin_m = -0.1;
  EXPECT_THROW(ilg::compensateRoadUserMotion(viewOf(pts), {}, Eigen::Isometry3d::Identity(), bad, bytes),
               ilg::InvalidArgument);
  bad.box_margin_m = NAN;
  EXPECT_THROW(bad.validate(), ilg::InvalidArgument);
  Eigen::Isometry3d nan_pose = Eigen::Isometry3d::Identity();
  nan_pose.translation().x() = NAN;
  EXPECT_THROW(ilg::compensateRoadUserMotion(viewOf(pts), {}, nan_pose, {}, bytes), ilg::InvalidArgument);
}
