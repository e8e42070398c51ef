// Fuzz target: point cloud layouts and bytes. Mode 0 decodes a sensor_msgs/PointCloud2 (fields with names, offsets,
// datatypes and counts; point_step, row_step, width, height, endianness; data) and builds the view the nodelets use
// (ros_glue::makeView: header-only message type, no ROS libraries); a view it accepts goes through the perception
// core: ground segmentation, clustering, free space. Mode 1 hands a raw core PointCloudView layout (any stride and
// offsets, the buffer holding count * stride bytes) to GroundSegmenter, which documents checking layouts.

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <sensor_msgs/PointCloud2.h>

#include "interaction_lane_grid/core/perception/clustering.hpp"
#include "interaction_lane_grid/core/common/errors.hpp"
#include "interaction_lane_grid/core/perception/free_space.hpp"
#include "interaction_lane_grid/core/perception/ground_segmentation.hpp"
#include "interaction_lane_grid/core/perception/point_cloud_view.hpp"
#include "interaction_lane_grid/ros/point_cloud.hpp"
#include "targets.hpp"

namespace ilg_fuzz {
namespace {

namespace core = interaction_lane_grid::core;
using sensor_msgs::PointField;

constexpr std::size_t kMaxCloudBytes = 1 << 20;  // a VLP-32C scan is ~2 MB; keep executions fast
const char* const kFieldNames[] = {"x", "y", "z", "ring", "time", "intensity", "rgb", ""};

// A u32 that is small most of the time (sizes that fit the data), near a wrap-around on request (where unsigned
// size checks overflow), or anything.
uint32_t smallOrRaw(ByteReader& in, uint32_t small_limit) {
  static const uint32_t kEdges[] = {0xFFFFFFFFu, 0xFFFFFFFEu, 0xFFFFFFFDu, 0xFFFFFFFCu, 0x80000000u,
                                    0x7FFFFFFFu, 0x40000000u, 0x10000u,    0xFFFFu};
  const uint8_t tag = in.u8();
  if (tag < 224) return in.below(small_limit + 1);
  if (tag < 240) return kEdges[tag % (sizeof(kEdges) / sizeof(kEdges[0]))];
  return in.u32();
}

Eigen::Isometry3d pose(ByteReader& in) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  if (!in.boolean()) return t;
  const double roll = in.real(-0.5, 0.5), pitch = in.real(-0.5, 0.5), yaw = in.real(-M_PI, M_PI);
  t.linear() = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  const double x = in.real(-100, 100), y = in.real(-100, 100), z = in.real(-2, 3);  // declarators are sequenced
  t.translation() = Eigen::Vector3d(x, y, z);
  return t;
}

struct Pipeline {
  core::GroundSegmenter ground;
  core::Clusterer clusterer;
  core::FreeSpaceEstimator free_space;
  std::vector<uint8_t> labels;
};
Pipeline& pipeline() {
  static Pipeline p;  // built once: the free-space grid and polar table take ~0.1 s
  return p;
}

void segment(const core::PointCloudView& view, const Eigen::Isometry3d& sensor_to_base) {
  Pipeline& p = pipeline();
  const core::GroundSegmentationStats& st = p.ground.segment(view, sensor_to_base, p.labels);
  ILG_FUZZ_CHECK(p.labels.size() == view.count, "one label per point");
  for (uint8_t l : p.labels) ILG_FUZZ_CHECK(l <= 2, "label outside GroundLabel");
  ILG_FUZZ_CHECK(st.points == view.count, "stats count every point");
  ILG_FUZZ_CHECK(st.ground + st.non_ground + st.invalid() == st.points, "every point labelled once in the stats");
  ++reach().clouds_segmented;
}

void perceive(const core::PointCloudView& view, ByteReader& in) {
  const Eigen::Isometry3d sensor_to_base = pose(in);
  const Eigen::Isometry3d base_in_map = pose(in);
  segment(view, sensor_to_base);
  Pipeline& p = pipeline();
  core::PointSelection selection;
  selection.labels = p.labels.data();
  const core::ClusteringResult& r =
      p.clusterer.cluster(view, core::SweepPose::fromBase(base_in_map, sensor_to_base), selection);
  ILG_FUZZ_CHECK(r.input_points == view.count, "clustering counts every input point");
  for (const core::Detection& d : r.objects) {
    ILG_FUZZ_CHECK(static_cast<std::size_t>(d.first_point) + d.num_points <= r.point_indices.size(),
                   "detection's point run outside point_indices");
  }
  for (uint32_t i : r.point_indices) ILG_FUZZ_CHECK(i < view.count, "clustered point index out of range");
  ++reach().clouds_clustered;
  if (in.boolean()) p.free_space.update(view, view, base_in_map * sensor_to_base, 0);
}

// Mode 0: a PointCloud2 message through makeView.
void fromMessage(ByteReader& in) {
  sensor_msgs::PointCloud2 msg;
  const uint32_t nfields = in.below(9);
  for (uint32_t i = 0; i < nfields; ++i) {
    PointField f;
    f.name = kFieldNames[in.below(8)];
    f.offset = smallOrRaw(in, 64);
    f.datatype = static_cast<uint8_t>(in.below(10));
    f.count = smallOrRaw(in, 3);
    msg.fields.push_back(f);
  }
  msg.point_step = smallOrRaw(in, 64);
  msg.width = smallOrRaw(in, 4096);
  msg.height = smallOrRaw(in, 64);
  const bool fit_row_step = in.boolean();
  msg.row_step = fit_row_step ? msg.width * msg.point_step : in.u32();
  msg.is_bigendian = in.u8() == 1;
  // Data: the rest of the input, or (flag) sized to width * height * point_step by repeating it, as a well-formed
  // message is; the flag lets the fuzzer reach the consumers without matching sizes byte for byte.
  const bool fit_data = in.boolean();
  const std::size_t tail_bytes = in.below(64);  // left for perceive()'s poses
  std::vector<uint8_t> bytes = in.bytes(in.remaining() > tail_bytes ? in.remaining() - tail_bytes : 0);
  const uint64_t wanted = static_cast<uint64_t>(msg.width) * msg.height * msg.point_step;
  if (fit_data && wanted <= kMaxCloudBytes) {
    msg.data.resize(wanted);
    for (std::size_t i = 0; i < wanted; ++i) msg.data[i] = bytes.empty() ? 0 : bytes[i % bytes.size()];
  } else {
    msg.data = std::move(bytes);
  }
  std::string error;
  const std::optional<core::PointCloudView> view = interaction_lane_grid::ros_glue::makeView(msg, &error);
  if (!view) {
    ILG_FUZZ_CHECK(!error.empty(), "makeView refused a cloud without saying why");
    return;
  }
  ++reach().views_made;
  // What makeView documents: fields inside point_step, data size == width * height * point_step.
  ILG_FUZZ_CHECK(view->count == static_cast<std::size_t>(msg.width) * msg.height, "view count is not width*height");
  // Divided, not multiplied: the product can wrap around (the defect this check is there to catch).
  ILG_FUZZ_CHECK(view->count == 0 || (view->stride > 0 && view->count <= msg.data.size() / view->stride),
                 "view reaches past the data");
  const std::size_t step = view->stride;
  ILG_FUZZ_CHECK(view->x_offset + 4 <= step && view->y_offset + 4 <= step && view->z_offset + 4 <= step,
                 "x/y/z field beyond point_step");
  ILG_FUZZ_CHECK(view->ring_offset < 0 || static_cast<std::size_t>(view->ring_offset) + 2 <= step,
                 "ring field beyond point_step");
  ILG_FUZZ_CHECK(view->time_offset < 0 || static_cast<std::size_t>(view->time_offset) + 4 <= step,
                 "time field beyond point_step");
  ILG_FUZZ_CHECK(view->intensity_offset < 0 || static_cast<std::size_t>(view->intensity_offset) + 4 <= step,
                 "intensity field beyond point_step");
  perceive(*view, in);
}

// Mode 1: a raw core view, any layout; only the buffer size (count * stride) is the caller's promise.
void rawView(ByteReader& in) {
  core::PointCloudView v;
  v.stride = in.below(65);
  v.x_offset = in.below(72);
  v.y_offset = in.below(72);
  v.z_offset = in.below(72);
  v.ring_offset = static_cast<int>(in.below(73)) - 1;
  v.time_offset = static_cast<int>(in.below(73)) - 1;
  v.intensity_offset = static_cast<int>(in.below(73)) - 1;
  const Eigen::Isometry3d sensor_to_base = pose(in);
  const bool null_when_empty = in.boolean();
  std::vector<uint8_t> bytes = in.rest();
  if (bytes.size() > kMaxCloudBytes) bytes.resize(kMaxCloudBytes);
  v.count = v.stride == 0 ? (bytes.empty() ? 0 : 1 + bytes[0] % 4) : bytes.size() / v.stride;
  // An exactly sized heap copy, so that ASan sees any read past the last record.
  std::unique_ptr<uint8_t[]> buf(new uint8_t[v.count * v.stride + 1]);
  if (v.count * v.stride > 0) std::memcpy(buf.get(), bytes.data(), v.count * v.stride);
  v.data = v.count == 0 && null_when_empty ? nullptr : buf.get();
  segment(v, sensor_to_base);
}

}  // namespace

int pointCloud(const uint8_t* data, std::size_t size) {
  ByteReader in(data, size);
  try {
    if (in.below(2) == 0) {
      fromMessage(in);
    } else {
      rawView(in);
    }
  } catch (const core::Error&) {
    // InvalidArgument: documented for bad layouts and non-finite poses.
  }
  return 0;
}

std::vector<Seed> pointCloudSeeds() {
  std::vector<Seed> seeds;
  // A Velodyne-like layout: x y z intensity (float32), ring (uint16), time (float32): 22 bytes, padded to 32 as the
  // driver does, and the same without ring and time (KITTI-like, 16 bytes).
  struct Layout {
    const char* name;
    uint32_t step;
    bool ring_time;
  };
  for (const Layout& layout : {Layout{"velodyne_xyzirt", 32, true}, Layout{"kitti_xyzi", 16, false}}) {
    ByteWriter w;
    w.u32(0);  // mode 0
    const uint32_t nfields = layout.ring_time ? 6 : 4;
    w.u32(nfields);
    struct F {
      uint32_t name, offset, type;
    };
    const F fields[] = {{0, 0, PointField::FLOAT32},  {1, 4, PointField::FLOAT32}, {2, 8, PointField::FLOAT32},
                        {5, 12, PointField::FLOAT32}, {3, 16, PointField::UINT16}, {4, 18, PointField::FLOAT32}};
    for (uint32_t i = 0; i < nfields; ++i) {
      w.u32(fields[i].name);
      w.u8(0);
      w.u32(fields[i].offset);
      w.u32(fields[i].type);
      w.u8(0);
      w.u32(1);
    }
    const uint32_t width = 90, height = 4;
    w.u8(0);
    w.u32(layout.step);
    w.u8(0);
    w.u32(width);
    w.u8(0);
    w.u32(height);
    w.boolean(true);  // row_step = width * point_step
    w.u8(0);          // little-endian
    w.boolean(true);  // data sized to fit
    w.u32(57);        // bytes left at the end for perceive(): two poses (1 + 6 * 9, 1) and a flag
    // Points: 4 rings over 360 degrees, ground at 1.85 m below the sensor, a box 10 m ahead.
    for (uint32_t ring = 0; ring < height; ++ring) {
      for (uint32_t k = 0; k < width; ++k) {
        std::vector<uint8_t> rec(layout.step, 0);
        const double az = k * 2.0 * M_PI / width, el = -0.35 + 0.08 * ring;
        double r = 1.85 / std::max(0.05, -std::sin(el));
        if (std::abs(std::remainder(az, 2 * M_PI)) < 0.2) r = std::min(r, 10.0);
        const float xyz[4] = {static_cast<float>(r * std::cos(el) * std::cos(az)),
                              static_cast<float>(r * std::cos(el) * std::sin(az)), static_cast<float>(r * std::sin(el)),
                              10.0f};
        std::memcpy(rec.data(), xyz, sizeof xyz);
        if (layout.ring_time) {
          const uint16_t rg = static_cast<uint16_t>(ring);
          const float t = static_cast<float>(k) / width * 0.1f;
          std::memcpy(rec.data() + 16, &rg, 2);
          std::memcpy(rec.data() + 18, &t, 4);
        }
        w.bytes(rec.data(), rec.size());
      }
    }
    w.boolean(true);  // sensor mount: roof of the car
    for (double v : {0.0, 0.0, 0.0, 1.0, 0.0, 1.85}) w.real(v);
    w.boolean(false);  // base at the map origin
    w.boolean(true);   // free space too
    seeds.push_back({layout.name, w.data()});
  }
  // The raw mode: a 12-byte xyz layout and an odd one whose fields overlap the next record.
  for (uint32_t stride : {12u, 10u}) {
    ByteWriter w;
    w.u32(1);
    w.u32(stride);
    w.u32(0);
    w.u32(4);
    w.u32(8);
    for (int i = 0; i < 3; ++i) w.u32(0);  // no ring, time, intensity
    w.boolean(false);                      // identity mount
    w.boolean(false);
    for (int i = 0; i < 200; ++i) {
      const float p[3] = {static_cast<float>(5.0 * std::cos(i * 0.1)), static_cast<float>(5.0 * std::sin(i * 0.1)),
                          -1.85f};
      w.bytes(p, stride < sizeof p ? stride : sizeof p);
    }
    seeds.push_back({"raw_stride" + std::to_string(stride), w.data()});
  }
  return seeds;
}

}  // namespace ilg_fuzz

ILG_FUZZ_ENTRY(ilg_fuzz::pointCloud)
