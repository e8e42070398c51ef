#include "interaction_lane_grid/core/perception/road_user_motion.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "interaction_lane_grid/core/common/errors.hpp"
#include "interaction_lane_grid/core/common/param_checks.hpp"

namespace interaction_lane_grid {
namespace core {

void RoadUserMotionParams::validate() const {
  requireParamIn("RoadUserMotionParams", "box_margin_m", box_margin_m, 0.0, 2.0, false, "m");
}

namespace {

// One moving track, ready for the per-point test.
struct MovingBox {
  Eigen::Vector2d centre, axis, velocity;  // fixed frame [m, -, m/s]
  double half_length, half_width, radius;  // grown by the margin [m]
  Eigen::Vector3f shift_per_s;             // R^T (v, 0): the point's move per second of firing time, sensor frame
};

// Writes the stored time value that reads as 0 s after the stamp (PointCloudView::time()).
void writeZeroTime(const PointCloudView& v, uint8_t* record) {
  const double raw = v.time_origin_s / v.time_scale;
  uint8_t* at = record + v.time_offset;
  switch (v.time_type) {
    case PointTimeType::kUint32: {
      const uint32_t u = static_cast<uint32_t>(std::llround(raw));
      std::memcpy(at, &u, sizeof(u));
      return;
    }
    case PointTimeType::kFloat64:
      std::memcpy(at, &raw, sizeof(raw));
      return;
    case PointTimeType::kFloat32:
      break;
  }
  const float f = static_cast<float>(raw);
  std::memcpy(at, &f, sizeof(f));
}

}  // namespace

PointCloudView compensateRoadUserMotion(const PointCloudView& cloud, const std::vector<TrackedObject>& tracks,
                                        const Eigen::Isometry3d& sensor_in_fixed, const RoadUserMotionParams& params,
                                        std::vector<uint8_t>& bytes, RoadUserMotionStats* stats) {
  params.validate();
  if (!sensor_in_fixed.matrix().allFinite()) throw InvalidArgument("compensateRoadUserMotion: non-finite pose");
  RoadUserMotionStats st;
  if (stats != nullptr) *stats = st;
  if (!params.enabled || !cloud.hasTime() || cloud.count == 0) return cloud;

  const Eigen::Matrix3d r = sensor_in_fixed.linear();
  std::vector<MovingBox> boxes;
  for (const auto& o : tracks) {
    if (!o.moving || !o.velocity.allFinite() || !o.box.centre.allFinite() || !std::isfinite(o.box.yaw)) continue;
    MovingBox b;
    b.centre = o.box.centre;
    b.axis = Eigen::Vector2d(std::cos(o.box.yaw), std::sin(o.box.yaw));
    b.velocity = o.velocity;
    b.half_length = 0.5 * o.box.length + params.box_margin_m;
    b.half_width = 0.5 * o.box.width + params.box_margin_m;
    b.radius = std::hypot(b.half_length, b.half_width);
    b.shift_per_s = (r.transpose() * Eigen::Vector3d(o.velocity.x(), o.velocity.y(), 0.0)).cast<float>();
    boxes.push_back(b);
  }
  st.tracks = boxes.size();
  if (boxes.empty()) {
    if (stats != nullptr) *stats = st;
    return cloud;
  }

  // Fixed-frame xy of a sensor-frame point: the top two rows of the pose.
  const Eigen::Matrix<double, 2, 3> a = r.topRows<2>();
  const Eigen::Vector2d b0 = sensor_in_fixed.translation().head<2>();
  bool copied = false;
  for (std::size_t i = 0; i < cloud.count; ++i) {
    const float x = cloud.x(i), y = cloud.y(i), z = cloud.z(i);
    if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) continue;
    const double t = cloud.time(i);
    if (!std::isfinite(t) || t == 0.0) continue;
    const Eigen::Vector2d p = a * Eigen::Vector3d(x, y, z) + b0;
    for (const MovingBox& b : boxes) {
      // Where the track's point was at the stamp, if it is one of the track's.
      const Eigen::Vector2d d = p - t * b.velocity - b.centre;
      if (std::abs(d.x()) > b.radius || std::abs(d.y()) > b.radius) continue;
      const double along = d.dot(b.axis), across = b.axis.x() * d.y() - b.axis.y() * d.x();
      if (std::abs(along) > b.half_length || std::abs(across) > b.half_width) continue;
      if (!copied) {
        bytes.assign(cloud.data, cloud.data + cloud.count * cloud.stride);
        copied = true;
      }
      uint8_t* rec = bytes.data() + i * cloud.stride;
      const Eigen::Vector3f q = Eigen::Vector3f(x, y, z) - static_cast<float>(t) * b.shift_per_s;
      std::memcpy(rec + cloud.x_offset, &q.x(), sizeof(float));
      std::memcpy(rec + cloud.y_offset, &q.y(), sizeof(float));
      std::memcpy(rec + cloud.z_offset, &q.z(), sizeof(float));
      writeZeroTime(cloud, rec);
      ++st.points;
      st.max_shift_m = std::max(st.max_shift_m, std::abs(t) * b.velocity.norm());
      break;
    }
  }
  if (stats != nullptr) *stats = st;
  if (!copied) return cloud;
  PointCloudView out = cloud;
  out.data = bytes.data();
  return out;
}

}  // namespace core
}  // namespace interaction_lane_grid
