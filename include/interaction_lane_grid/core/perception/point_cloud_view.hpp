#pragma once

// A non-owning, strided view of point records, so the core can read a sensor_msgs/PointCloud2 buffer (or any
// array of structs) in place: no copy, no conversion, no ROS types.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

namespace interaction_lane_grid {
namespace core {

/// Storage of a per-point time field (the drivers differ: core/perception/deskew.hpp).
enum class PointTimeType : uint8_t {
  kFloat32,  ///< e.g. Velodyne `time` [s relative to the stamp]
  kUint32,   ///< e.g. Ouster `t` [ns from the sweep start, the stamp]
  kFloat64,  ///< e.g. Hesai `timestamp` [absolute s]
};

/// Strided view over packed point records. x, y, z are float32 at fixed byte offsets; ring and time are optional.
struct PointCloudView {
  const uint8_t* data = nullptr;
  std::size_t count = 0;   ///< number of points (width * height of a PointCloud2)
  std::size_t stride = 0;  ///< bytes from one point to the next (PointCloud2 point_step)
  std::size_t x_offset = 0, y_offset = 4, z_offset = 8;
  int ring_offset = -1;       ///< byte offset of a uint16 ring field, -1 when absent
  int time_offset = -1;       ///< byte offset of the per-point time field, -1 when absent
  int intensity_offset = -1;  ///< byte offset of a float32 intensity field, -1 when absent
  /// time(i) = stored value * time_scale - time_origin_s: seconds after the cloud's stamp (negative: before it).
  PointTimeType time_type = PointTimeType::kFloat32;
  double time_scale = 1.0;     ///< seconds per stored unit (1e-9 for nanoseconds)
  double time_origin_s = 0.0;  ///< the stamp [s] for absolute times, 0 for times relative to the stamp

  float x(std::size_t i) const { return read<float>(i, x_offset); }
  float y(std::size_t i) const { return read<float>(i, y_offset); }
  float z(std::size_t i) const { return read<float>(i, z_offset); }
  bool hasRing() const { return ring_offset >= 0; }
  uint16_t ring(std::size_t i) const { return read<uint16_t>(i, static_cast<std::size_t>(ring_offset)); }
  bool hasTime() const { return time_offset >= 0; }
  /// Firing time of point i after the stamp [s] (hasTime() only).
  double time(std::size_t i) const {
    const std::size_t off = static_cast<std::size_t>(time_offset);
    switch (time_type) {
      case PointTimeType::kUint32:
        return static_cast<double>(read<uint32_t>(i, off)) * time_scale - time_origin_s;
      case PointTimeType::kFloat64:
        return read<double>(i, off) * time_scale - time_origin_s;
      case PointTimeType::kFloat32:
        break;
    }
    return static_cast<double>(read<float>(i, off)) * time_scale - time_origin_s;
  }
  /// The stored time value of point i, uninterpreted (for tight loops that apply scale and origin themselves).
  template <typename V>
  V rawTime(std::size_t i) const {
    return read<V>(i, static_cast<std::size_t>(time_offset));
  }

  /// View over an array of structs with float members x, y, z (e.g. LidarPoint).
  template <typename T>
  static PointCloudView of(const T* points, std::size_t n) {
    PointCloudView v;
    v.data = reinterpret_cast<const uint8_t*>(points);
    v.count = n;
    v.stride = sizeof(T);
    v.x_offset = offsetof(T, x);
    v.y_offset = offsetof(T, y);
    v.z_offset = offsetof(T, z);
    return v;
  }

 private:
  template <typename V>
  V read(std::size_t i, std::size_t off) const {
    V v;
    std::memcpy(&v, data + i * stride + off, sizeof(V));  // unaligned-safe; compiles to a plain load
    return v;
  }
};

/// The points of @p cloud whose label is @p wanted, copied whole (every field, in order) into @p bytes: a view with
/// @p cloud's layout over @p bytes (which must outlive it). The ground-segmentation nodelet publishes the same bytes
/// (ros_glue::selectPoints), core::Pipeline hands them to free space and objects.
inline PointCloudView selectPoints(const PointCloudView& cloud, const std::vector<uint8_t>& labels, uint8_t wanted,
                                   std::vector<uint8_t>& bytes) {
  const std::size_t n = std::min(labels.size(), cloud.count);
  std::size_t k = 0;
  for (std::size_t i = 0; i < n; ++i) k += labels[i] == wanted ? 1 : 0;
  // Runs of consecutive selected points, one copy each, appended into the reserved bytes (no zero fill first).
  bytes.clear();
  bytes.reserve(k * cloud.stride);
  for (std::size_t i = 0; i < n;) {
    if (labels[i] != wanted) {
      ++i;
      continue;
    }
    std::size_t j = i + 1;
    while (j < n && labels[j] == wanted) ++j;
    bytes.insert(bytes.end(), cloud.data + i * cloud.stride, cloud.data + j * cloud.stride);
    i = j;
  }
  PointCloudView out = cloud;
  out.data = bytes.data();
  out.count = k;
  return out;
}

}  // namespace core
}  // namespace interaction_lane_grid
