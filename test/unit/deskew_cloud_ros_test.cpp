// The ROS side of deskewing: each driver's per-point time layout read from a PointCloud2 built in code (Velodyne
// `time` in both stamp conventions, Ouster `t`, Hesai `timestamp`), and the cloud deskewed with the motion from tf.

#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include <geometry_msgs/TransformStamped.h>
#include <gtest/gtest.h>
#include <sensor_msgs/PointCloud2.h>
#include <tf2/buffer_core.h>

#include "interaction_lane_grid/ros/deskew_cloud.hpp"
#include "interaction_lane_grid/ros/point_cloud.hpp"

namespace rg = interaction_lane_grid::ros_glue;
namespace core = interaction_lane_grid::core;
using sensor_msgs::PointField;
using Status = rg::DeskewOutcome::Status;

namespace {

const ros::Time kStamp(1700000000, 250000000);

struct Field {
  std::string name;
  uint32_t offset;
  uint8_t type;
};

sensor_msgs::PointCloud2 layout(const std::vector<Field>& fields, uint32_t step, uint32_t n) {
  sensor_msgs::PointCloud2 c;
  c.header.stamp = kStamp;
  c.header.frame_id = "velodyne";
  for (const Field& f : fields) {
    PointField pf;
    pf.name = f.name;
    pf.offset = f.offset;
    pf.datatype = f.type;
    pf.count = 1;
    c.fields.push_back(pf);
  }
  c.point_step = step;
  c.width = n;
  c.height = 1;
  c.row_step = step * n;
  c.is_dense = true;
  c.data.assign(static_cast<std::size_t>(step) * n, 0);
  return c;
}

template <typename T>
void put(sensor_msgs::PointCloud2& c, uint32_t i, uint32_t offset, T v) {
  std::memcpy(c.data.data() + i * c.point_step + offset, &v, sizeof(T));
}
float getF(const sensor_msgs::PointCloud2& c, uint32_t i, uint32_t offset) {
  float v;
  std::memcpy(&v, c.data.data() + i * c.point_step + offset, 4);
  return v;
}
void putXyz(sensor_msgs::PointCloud2& c, uint32_t i, float x, float y, float z) {
  put(c, i, 0, x);
  put(c, i, 4, y);
  put(c, i, 8, z);
}

// velodyne_pointcloud's PointXYZIRT: x y z intensity float32, ring uint16, time float32 (22 bytes).
sensor_msgs::PointCloud2 velodyne(const std::vector<float>& times) {
  auto c = layout({{"x", 0, PointField::FLOAT32},
                   {"y", 4, PointField::FLOAT32},
                   {"z", 8, PointField::FLOAT32},
                   {"intensity", 12, PointField::FLOAT32},
                   {"ring", 16, PointField::UINT16},
                   {"time", 18, PointField::FLOAT32}},
                  22, static_cast<uint32_t>(times.size()));
  for (uint32_t i = 0; i < times.size(); ++i) {
    putXyz(c, i, 10.0f, 2.0f, -1.0f);
    put(c, i, 18, times[i]);
  }
  return c;
}

// ouster_ros::Point (PCL, 16-byte aligned): x y z (+pad) intensity float32 @16, t uint32 @20, reflectivity uint16
// @24, ring uint16 @26, ambient uint16 @28, range uint32 @32; point_step 48.
sensor_msgs::PointCloud2 ouster(const std::vector<uint32_t>& t_ns) {
  auto c = layout({{"x", 0, PointField::FLOAT32},
                   {"y", 4, PointField::FLOAT32},
                   {"z", 8, PointField::FLOAT32},
                   {"intensity", 16, PointField::FLOAT32},
                   {"t", 20, PointField::UINT32},
                   {"reflectivity", 24, PointField::UINT16},
                   {"ring", 26, PointField::UINT16},
                   {"ambient", 28, PointField::UINT16},
                   {"range", 32, PointField::UINT32}},
                  48, static_cast<uint32_t>(t_ns.size()));
  for (uint32_t i = 0; i < t_ns.size(); ++i) {
    putXyz(c, i, 10.0f, 2.0f, -1.0f);
    put(c, i, 20, t_ns[i]);
  }
  return c;
}

// Hesai PointXYZIT: x y z float32, intensity float32 @16 (PCL padding), timestamp float64 @24, ring uint16 @32;
// point_step 48.
sensor_msgs::PointCloud2 hesai(const std::vector<double>& abs_s) {
  auto c = layout({{"x", 0, PointField::FLOAT32},
                   {"y", 4, PointField::FLOAT32},
                   {"z", 8, PointField::FLOAT32},
                   {"intensity", 16, PointField::FLOAT32},
                   {"timestamp", 24, PointField::FLOAT64},
                   {"ring", 32, PointField::UINT16}},
                  48, static_cast<uint32_t>(abs_s.size()));
  for (uint32_t i = 0; i < abs_s.size(); ++i) {
    putXyz(c, i, 10.0f, 2.0f, -1.0f);
    put(c, i, 24, abs_s[i]);
  }
  return c;
}

// Fills map -> velodyne every 10 ms from stamp - 0.3 s to stamp + 0.3 s: driving along map x at 20 m/s, heading +x, at
// x = 100 m at the stamp.
void fillMovingTf(tf2::BufferCore& tf) {
  for (int k = -30; k <= 30; ++k) {
    geometry_msgs::TransformStamped m;
    m.header.stamp = kStamp + ros::Duration(0.01 * k);
    m.header.frame_id = "map";
    m.child_frame_id = "velodyne";
    m.transform.translation.x = 100.0 + 20.0 * 0.01 * k;
    m.transform.translation.y = 50.0;
    m.transform.translation.z = 1.85;
    m.transform.rotation.w = 1.0;
    tf.setTransform(m, "test");
  }
}

rg::DeskewOutcome run(const sensor_msgs::PointCloud2& in, sensor_msgs::PointCloud2& out) {
  static tf2::BufferCore tf(ros::Duration(100.0));
  static const bool filled = (fillMovingTf(tf), true);
  (void)filled;
  core::Deskewer deskewer;
  return rg::deskewCloud(in, tf, "map", 0.01, deskewer, out);
}

}  // namespace

TEST(DeskewCloud, VelodyneStampAtTheLastPacket) {
  // ROS 1 velodyne_pointcloud default: stamp of the last packet, times in [-0.1, 0].
  const auto in = velodyne({-0.1f, -0.05f, 0.0f});
  core::PointCloudView v;
  EXPECT_EQ(rg::detectTimeField(in, v), "'time': float32 s after the stamp (Velodyne)");
  sensor_msgs::PointCloud2 out;
  const rg::DeskewOutcome r = run(in, out);
  ASSERT_EQ(r.status, Status::kDeskewed) << r.message;
  EXPECT_EQ(r.convention, core::StampConvention::kSweepEnd);
  EXPECT_NEAR(r.span.min_s, -0.1, 1e-6);
  // Fired 0.1 s before the stamp, from 2 m back: 2 m less far ahead at the stamp.
  EXPECT_NEAR(getF(out, 0, 0), 8.0, 5e-3);
  EXPECT_NEAR(getF(out, 1, 0), 9.0, 5e-3);
  EXPECT_NEAR(getF(out, 2, 0), 10.0, 1e-4);
  EXPECT_NEAR(getF(out, 0, 4), 2.0, 1e-4);
  EXPECT_NEAR(getF(out, 0, 18), -0.1f, 1e-7) << "the time field is kept";
  EXPECT_EQ(out.header.stamp, in.header.stamp);
  EXPECT_EQ(out.fields.size(), in.fields.size());
  EXPECT_NEAR(r.max_travel_m, 2.0, 0.01);
  // The input is not modified.
  EXPECT_FLOAT_EQ(getF(in, 0, 0), 10.0f);
}

TEST(DeskewCloud, VelodyneStampAtTheFirstPacket) {
  // timestamp_first_packet (and the simulator): stamp at the sweep start, times in [0, 0.1].
  const auto in = velodyne({0.0f, 0.05f, 0.1f});
  sensor_msgs::PointCloud2 out;
  const rg::DeskewOutcome r = run(in, out);
  ASSERT_EQ(r.status, Status::kDeskewed) << r.message;
  EXPECT_EQ(r.convention, core::StampConvention::kSweepStart);
  EXPECT_NEAR(getF(out, 0, 0), 10.0, 1e-4);
  EXPECT_NEAR(getF(out, 1, 0), 11.0, 5e-3);
  EXPECT_NEAR(getF(out, 2, 0), 12.0, 5e-3);
}

TEST(DeskewCloud, OusterNanosecondsFromTheSweepStart) {
  const auto in = ouster({0u, 50000000u, 99000000u});
  core::PointCloudView v;
  EXPECT_EQ(rg::detectTimeField(in, v), "'t': uint32 ns after the stamp (Ouster)");
  const auto view = rg::makeView(in, nullptr);
  ASSERT_TRUE(view && view->hasTime());
  EXPECT_NEAR(view->time(1), 0.05, 1e-12);
  EXPECT_TRUE(view->hasRing());
  sensor_msgs::PointCloud2 out;
  const rg::DeskewOutcome r = run(in, out);
  ASSERT_EQ(r.status, Status::kDeskewed) << r.message;
  EXPECT_EQ(r.convention, core::StampConvention::kSweepStart);
  EXPECT_NEAR(getF(out, 1, 0), 11.0, 5e-3);
  EXPECT_NEAR(getF(out, 2, 0), 11.98, 5e-3);
}

TEST(DeskewCloud, HesaiAbsoluteSeconds) {
  const double s = kStamp.toSec();
  const auto in = hesai({s - 0.1, s - 0.05, s});
  core::PointCloudView v;
  EXPECT_EQ(rg::detectTimeField(in, v), "'timestamp': float64 absolute s (Hesai)");
  const auto view = rg::makeView(in, nullptr);
  ASSERT_TRUE(view && view->hasTime());
  EXPECT_NEAR(view->time(0), -0.1, 1e-6);
  sensor_msgs::PointCloud2 out;
  const rg::DeskewOutcome r = run(in, out);
  ASSERT_EQ(r.status, Status::kDeskewed) << r.message;
  EXPECT_EQ(r.convention, core::StampConvention::kSweepEnd);
  EXPECT_NEAR(getF(out, 0, 0), 8.0, 5e-3);
  EXPECT_NEAR(getF(out, 2, 0), 10.0, 1e-4);
}

TEST(DeskewCloud, NoTimeFieldIsProcessedAsItIs) {
  auto in =
      layout({{"x", 0, PointField::FLOAT32}, {"y", 4, PointField::FLOAT32}, {"z", 8, PointField::FLOAT32}}, 12, 2);
  sensor_msgs::PointCloud2 out;
  rg::DeskewOutcome r = run(in, out);
  EXPECT_EQ(r.status, Status::kNoTimeField);
  EXPECT_EQ(r.time_field, "none");
  EXPECT_TRUE(out.data.empty()) << "out untouched";
  // A 'time' field of another type is not guessed at, and the description says why.
  in = layout({{"x", 0, PointField::FLOAT32},
               {"y", 4, PointField::FLOAT32},
               {"z", 8, PointField::FLOAT32},
               {"time", 12, PointField::FLOAT64}},
              20, 2);
  r = run(in, out);
  EXPECT_EQ(r.status, Status::kNoTimeField);
  EXPECT_NE(r.time_field.find("'time' (float64 x1)"), std::string::npos) << r.time_field;
}

TEST(DeskewCloud, BadTimesAndMissingMotionReject) {
  sensor_msgs::PointCloud2 out;
  rg::DeskewOutcome r = run(velodyne({0.0f, std::numeric_limits<float>::quiet_NaN()}), out);
  EXPECT_EQ(r.status, Status::kBadTimes);
  EXPECT_NE(r.message.find("NaN"), std::string::npos) << r.message;
  // Ouster nanoseconds in a float 'time' field read as seconds: far more than one sweep.
  r = run(velodyne({0.0f, 5.0e7f}), out);
  EXPECT_EQ(r.status, Status::kBadTimes);
  EXPECT_NE(r.message.find("max_time_span"), std::string::npos) << r.message;
  // Hesai's absolute times with a stamp of another clock.
  r = run(hesai({100.0, 100.05}), out);
  EXPECT_EQ(r.status, Status::kBadTimes);
  // A sweep whose poses are not in tf (beyond the buffer's end, another frame).
  r = run(velodyne({0.0f, 0.1f}), out);
  EXPECT_EQ(r.status, Status::kDeskewed) << r.message;
  auto late = velodyne({0.0f, 0.1f});
  late.header.stamp = kStamp + ros::Duration(0.5);  // 0.3 s past tf's newest pose: too far to extrapolate
  r = run(late, out);
  EXPECT_EQ(r.status, Status::kNoTransform);
  EXPECT_NE(r.message.find("velodyne -> map"), std::string::npos) << r.message;
  auto other = velodyne({0.0f, 0.1f});
  other.header.frame_id = "ouster";
  EXPECT_EQ(run(other, out).status, Status::kNoTransform);
  // Bad x/y/z layout.
  auto broken = velodyne({0.0f});
  broken.fields[0].datatype = PointField::FLOAT64;
  EXPECT_EQ(run(broken, out).status, Status::kBadLayout);
}

TEST(DeskewCloud, ExtrapolatesTheSweepEndPastTheNewestPose) {
  // Stamped at the sweep start 0.25 s after the stamp of the fixture (tf ends 0.3 s after it): the sweep's last 0.05 s
  // are extrapolated at the last 20 ms' velocity (20 m/s here, so exactly).
  auto in = velodyne({0.0f, 0.05f, 0.1f});
  in.header.stamp = kStamp + ros::Duration(0.25);
  sensor_msgs::PointCloud2 out;
  const rg::DeskewOutcome r = run(in, out);
  ASSERT_EQ(r.status, Status::kDeskewed) << r.message;
  EXPECT_NEAR(r.extrapolated_s, 0.05, 1e-3);
  EXPECT_NEAR(getF(out, 1, 0), 11.0, 5e-3);
  EXPECT_NEAR(getF(out, 2, 0), 12.0, 5e-3);
}

TEST(DeskewCloud, WaitsForTheLatestPoseFirst) {
  std::vector<ros::Time> asked;
  auto wait = [&](const ros::Time& t) { asked.push_back(t); };
  static tf2::BufferCore tf(ros::Duration(100.0));
  fillMovingTf(tf);
  core::Deskewer deskewer;
  sensor_msgs::PointCloud2 out;
  rg::deskewCloud(velodyne({-0.1f, 0.0f}), tf, "map", 0.01, deskewer, out, wait);
  rg::deskewCloud(velodyne({0.0f, 0.1f}), tf, "map", 0.01, deskewer, out, wait);
  rg::deskewCloud(velodyne({0.0f, std::numeric_limits<float>::quiet_NaN()}), tf, "map", 0.01, deskewer, out, wait);
  ASSERT_EQ(asked.size(), 2u) << "not for a rejected cloud";
  EXPECT_EQ(asked[0], kStamp);
  EXPECT_NEAR((asked[1] - kStamp).toSec(), 0.1, 1e-6);
}
