// compensateRoadUserMotion (core/perception/road_user_motion.hpp): the points of a moving tracked road user, in a
// deskewed cloud where they are where the road user was when swept, are moved back to the stamp.

#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>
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

// The boxes are binned in a coarse grid so that a point meets only the boxes near it: the result must be the plain
// rule's (each point moved by the first moving box in track order that holds it at the stamp), here spelled out
// point by point against every box, on many boxes that overlap, spread far apart (large cells) and points near
// the boxes' edges, with a turned sensor away from the origin.
TEST(RoadUserMotion, ManyBoxesSameAsEveryPointAgainstEveryBox) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int trial = 0; trial < 6; ++trial) {
    const double spread = trial < 3 ? 40.0 : 600.0;  // [m]: cells of 2 m, then cells of 600 / 64 m
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.translate(Eigen::Vector3d(1200.0 * u(rng), -800.0 * u(rng), 1.8));
    pose.rotate(Eigen::AngleAxisd(2.0 * M_PI * u(rng), Eigen::Vector3d::UnitZ()));
    pose.rotate(Eigen::AngleAxisd(0.03, Eigen::Vector3d::UnitY()));
    const Eigen::Vector2d origin = pose.translation().head<2>();
    std::vector<ilg::TrackedObject> tracks;
    for (int k = 0; k < 30; ++k) {
      ilg::TrackedObject o;
      o.id = k + 1;
      o.box.centre = origin + Eigen::Vector2d(spread * (u(rng) - 0.5), spread * (u(rng) - 0.5));
      if (k % 5 == 4) o.box.centre = tracks[k - 1].box.centre + Eigen::Vector2d(1.0, 0.5);  // overlapping boxes
      o.box.yaw = 2.0 * M_PI * u(rng);
      o.box.length = 1.0 + 10.0 * u(rng);
      o.box.width = 0.6 + 2.0 * u(rng);
      o.velocity = Eigen::Vector2d(30.0 * (u(rng) - 0.5), 30.0 * (u(rng) - 0.5));
      o.moving = k % 7 != 3;
      tracks.push_back(o);
    }
    // Points around the boxes (inside, on and just beyond the edges) and anywhere, swept at their own times.
    std::vector<Pt> pts;
    for (int i = 0; i < 20000; ++i) {
      const double t = -0.1 + 0.1 * u(rng);
      Eigen::Vector2d p;
      if (i % 4 == 3) {
        p = origin + Eigen::Vector2d(spread * (u(rng) - 0.5), spread * (u(rng) - 0.5));
      } else {
        const ilg::TrackedObject& o = tracks[static_cast<std::size_t>(i) % tracks.size()];
        const Eigen::Vector2d axis(std::cos(o.box.yaw), std::sin(o.box.yaw)), side(-axis.y(), axis.x());
        const double along = (u(rng) - 0.5) * (o.box.length + 1.0), across = (u(rng) - 0.5) * (o.box.width + 1.0);
        p = o.box.centre + along * axis + across * side + t * o.velocity;
      }
      const Eigen::Vector3d s = pose.inverse() * Eigen::Vector3d(p.x(), p.y(), 0.2 + u(rng));
      pts.push_back({static_cast<float>(s.x()), static_cast<float>(s.y()), static_cast<float>(s.z()),
                     i % 97 == 0 ? 0.0f : static_cast<float>(t)});
    }
    pts.push_back({NAN, 1.0f, 1.0f, -0.05f});
    ilg::RoadUserMotionParams params;
    std::vector<uint8_t> bytes;
    ilg::RoadUserMotionStats st;
    const auto out = ilg::compensateRoadUserMotion(viewOf(pts), tracks, pose, params, bytes, &st);
    // The rule, point by point against every box in order.
    std::vector<Pt> expected = pts;
    std::size_t moved = 0;
    const Eigen::Matrix3d r = pose.linear();
    for (Pt& q : expected) {
      if (!std::isfinite(q.x) || q.time == 0.0f) continue;
      const double t = q.time;
      const Eigen::Vector3d f = pose * Eigen::Vector3d(q.x, q.y, q.z);
      for (const ilg::TrackedObject& o : tracks) {
        if (!o.moving) continue;
        const Eigen::Vector2d d = f.head<2>() - t * o.velocity - o.box.centre;
        const double hl = 0.5 * o.box.length + params.box_margin_m, hw = 0.5 * o.box.width + params.box_margin_m;
        const double along = d.x() * std::cos(o.box.yaw) + d.y() * std::sin(o.box.yaw);
        const double across = std::cos(o.box.yaw) * d.y() - std::sin(o.box.yaw) * d.x();
        if (std::abs(along) > hl || std::abs(across) > hw) continue;
        const Eigen::Vector3f shift =
            (r.transpose() * Eigen::Vector3d(o.velocity.x(), o.velocity.y(), 0.0)).cast<float>();
        const Eigen::Vector3f m = Eigen::Vector3f(q.x, q.y, q.z) - static_cast<float>(t) * shift;
        q = {m.x(), m.y(), m.z(), 0.0f};
        ++moved;
        break;
      }
    }
    ASSERT_GT(moved, 1000u) << trial;
    EXPECT_EQ(st.points, moved) << trial;
    ASSERT_EQ(out.data, bytes.data());
    std::size_t differ = 0;
    for (std::size_t i = 0; i < pts.size(); ++i) {
      const bool same = (std::isnan(expected[i].x) && std::isnan(out.x(i))) ||
                        (out.x(i) == expected[i].x && out.y(i) == expected[i].y && out.z(i) == expected[i].z &&
                         static_cast<float>(out.time(i)) == expected[i].time);
      differ += same ? 0 : 1;
    }
    EXPECT_EQ(differ, 0u) << trial;
  }
}
