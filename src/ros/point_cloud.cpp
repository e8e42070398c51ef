#include "interaction_lane_grid/ros/point_cloud.hpp"

#include <algorithm>
#include <cstring>


namespace interaction_lane_grid {
namespace ros_glue {
namespace {

const sensor_msgs::PointField* field(const sensor_msgs::PointCloud2& msg, const std::string& name) {
  for (const auto& f : msg.fields)
    if (f.name == name) return &f;
  return nullptr;
}

struct TimeLayout {
  const char* name;
  uint8_t datatype;
  core::PointTimeType type;
  std::size_t bytes;
  double scale;
  bool absolute;
  const char* meaning;
};

// The per-point time fields of the common drivers, in the order they are looked for.
constexpr TimeLayout kTimeLayouts[] = {
    {"time", sensor_msgs::PointField::FLOAT32, core::PointTimeType::kFloat32, 4, 1.0, false,
     "float32 s after the stamp (Velodyne)"},
    {"t", sensor_msgs::PointField::UINT32, core::PointTimeType::kUint32, 4, 1e-9, false,
     "uint32 ns after the stamp (Ouster)"},
    {"timestamp", sensor_msgs::PointField::FLOAT64, core::PointTimeType::kFloat64, 8, 1.0, true,
     "float64 absolute s (Hesai)"},
};

const char* typeName(uint8_t datatype) {
  switch (datatype) {
    case sensor_msgs::PointField::INT8:
      return "int8";
    case sensor_msgs::PointField::UINT8:
      return "uint8";
    case sensor_msgs::PointField::INT16:
      return "int16";
    case sensor_msgs::PointField::UINT16:
      return "uint16";
    case sensor_msgs::PointField::INT32:
      return "int32";
    case sensor_msgs::PointField::UINT32:
      return "uint32";
    case sensor_msgs::PointField::FLOAT32:
      return "float32";
    case sensor_msgs::PointField::FLOAT64:
      return "float64";
    default:
      return "unknown type";
  }
}

}  // namespace

std::string detectTimeField(const sensor_msgs::PointCloud2& msg, core::PointCloudView& view) {
  view.time_offset = -1;
  view.time_type = core::PointTimeType::kFloat32;
  view.time_scale = 1.0;
  view.time_origin_s = 0.0;
  std::string unusable;
  for (const TimeLayout& l : kTimeLayouts) {
    const auto* f = field(msg, l.name);
    if (f == nullptr) continue;
    if (f->datatype != l.datatype || f->count != 1 || std::size_t{f->offset} + l.bytes > msg.point_step) {
      if (unusable.empty()) {
        unusable = std::string("field '") + l.name + "' (" + typeName(f->datatype) + " x" + std::to_string(f->count) +
                   ") is not the " + l.meaning + " time layout: not used";
      }
      continue;
    }
    view.time_offset = static_cast<int>(f->offset);
    view.time_type = l.type;
    view.time_scale = l.scale;
    view.time_origin_s = l.absolute ? msg.header.stamp.toSec() : 0.0;
    return std::string("'") + l.name + "': " + l.meaning;
  }
  return unusable.empty() ? std::string("none") : "none (" + unusable + ")";
}

std::optional<core::PointCloudView> makeView(const sensor_msgs::PointCloud2& msg, std::string* error) {
  auto fail = [error](const std::string& why) -> std::optional<core::PointCloudView> {
    if (error != nullptr) *error = why;
    return std::nullopt;
  };
  if (msg.is_bigendian) return fail("big-endian point data is not supported");
  core::PointCloudView v;
  const char* names[3] = {"x", "y", "z"};
  std::size_t* offsets[3] = {&v.x_offset, &v.y_offset, &v.z_offset};
  for (int i = 0; i < 3; ++i) {
    const auto* f = field(msg, names[i]);
    if (f == nullptr) return fail(std::string("no '") + names[i] + "' field (fields x, y, z are required)");
    if (f->datatype != sensor_msgs::PointField::FLOAT32 || f->count != 1) {
      return fail(std::string("field '") + names[i] + "' is not a single float32");
    }
    // In size_t: an offset near 2^32 wraps around in uint32 arithmetic.
    if (std::size_t{f->offset} + 4 > msg.point_step) {
      return fail(std::string("field '") + names[i] + "' lies beyond point_step");
    }
    *offsets[i] = f->offset;
  }
  const std::size_t n = static_cast<std::size_t>(msg.width) * msg.height;
  if (msg.data.size() != n * msg.point_step ||
      (n > 0 && std::size_t{msg.row_step} < std::size_t{msg.width} * msg.point_step)) {
    return fail("data size " + std::to_string(msg.data.size()) +
                " does not match width*height*point_step = " + std::to_string(n * msg.point_step));
  }
  if (const auto* r = field(msg, "ring");
      r != nullptr && r->datatype == sensor_msgs::PointField::UINT16 && std::size_t{r->offset} + 2 <= msg.point_step) {
    v.ring_offset = static_cast<int>(r->offset);
  }
  detectTimeField(msg, v);
  if (const auto* in = field(msg, "intensity"); in != nullptr && in->datatype == sensor_msgs::PointField::FLOAT32 &&
                                                std::size_t{in->offset} + 4 <= msg.point_step) {
    v.intensity_offset = static_cast<int>(in->offset);
  }
  v.data = msg.data.data();
  v.count = n;
  v.stride = msg.point_step;
  return v;
}

void selectPoints(const sensor_msgs::PointCloud2& in, const std::vector<uint8_t>& labels, uint8_t wanted,
                  sensor_msgs::PointCloud2& out) {
  out.header = in.header;
  out.fields = in.fields;
  out.is_bigendian = in.is_bigendian;
  out.point_step = in.point_step;
  out.is_dense = in.is_dense;
  // The same bytes as the offline pipeline's (core::selectPoints): every field of each selected point, in order.
  core::PointCloudView all;
  all.data = in.data.data();
  all.count = std::min<std::size_t>(labels.size(), in.data.size() / std::max<std::size_t>(in.point_step, 1));
  all.stride = in.point_step;
  const std::size_t k = core::selectPoints(all, labels, wanted, out.data).count;
  out.height = 1;
  out.width = static_cast<uint32_t>(k);
  out.row_step = out.width * out.point_step;
}

void labelledCloud(const sensor_msgs::PointCloud2& in, const std::vector<uint8_t>& labels,
                   sensor_msgs::PointCloud2& out) {
  out.header = in.header;
  out.fields = in.fields;
  sensor_msgs::PointField lf;
  lf.name = "label";
  lf.offset = in.point_step;
  lf.datatype = sensor_msgs::PointField::UINT8;
  lf.count = 1;
  out.fields.push_back(lf);
  out.is_bigendian = in.is_bigendian;
  out.is_dense = in.is_dense;
  out.point_step = in.point_step + 1;
  out.height = 1;
  out.width = static_cast<uint32_t>(labels.size());
  out.row_step = out.width * out.point_step;
  out.data.resize(labels.size() * out.point_step);
  for (std::size_t i = 0; i < labels.size(); ++i) {
    std::memcpy(out.data.data() + i * out.point_step, in.data.data() + i * in.point_step, in.point_step);
    out.data[i * out.point_step + in.point_step] = labels[i];
  }
}

}  // namespace ros_glue
}  // namespace interaction_lane_grid
