#include "interaction_lane_grid/core/perception/road_user_motion.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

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

// The moving boxes binned by where they can meet a point of the cloud: box k holds a point fired t after the stamp
// only within its radius of centre + t * velocity, so within the bounding box of that square swept over the cloud's
// times. A coarse grid over those bounding boxes lists, per cell, the boxes whose bounding box meets it, in track
// order, so that a point is tested against the one or two boxes near it instead of every box, with the same result
// (the first box in track order that holds it): a box left out of a point's cell cannot hold the point.
class BoxGrid {
 public:
  BoxGrid(const std::vector<MovingBox>& boxes, double t_lo, double t_hi) {
    constexpr double kSlack = 1e-3;   // [m]: far more than the rounding of the bounds, far less than any box
    constexpr int kMaxCells = 64;     // per axis
    constexpr double kMinCell = 2.0;  // [m]
    lo_.resize(boxes.size());
    hi_.resize(boxes.size());
    x0_ = y0_ = std::numeric_limits<double>::infinity();
    double x1 = -x0_, y1 = -y0_;
    for (std::size_t k = 0; k < boxes.size(); ++k) {
      const MovingBox& b = boxes[k];
      const Eigen::Vector2d p = b.centre + t_lo * b.velocity, q = b.centre + t_hi * b.velocity;
      const double grow = b.radius + kSlack;
      lo_[k] = Eigen::Vector2d(std::min(p.x(), q.x()) - grow, std::min(p.y(), q.y()) - grow);
      hi_[k] = Eigen::Vector2d(std::max(p.x(), q.x()) + grow, std::max(p.y(), q.y()) + grow);
      x0_ = std::min(x0_, lo_[k].x());
      y0_ = std::min(y0_, lo_[k].y());
      x1 = std::max(x1, hi_[k].x());
      y1 = std::max(y1, hi_[k].y());
    }
    x1_ = x1;
    y1_ = y1;
    const double cell = std::max({kMinCell, (x1 - x0_) / kMaxCells, (y1 - y0_) / kMaxCells});
    inv_cell_ = 1.0 / cell;
    nx_ = std::clamp(static_cast<int>((x1 - x0_) * inv_cell_) + 1, 1, kMaxCells + 1);
    ny_ = std::clamp(static_cast<int>((y1 - y0_) * inv_cell_) + 1, 1, kMaxCells + 1);
    // Counting sort into per-cell lists (CSR), boxes in their order.
    start_.assign(static_cast<std::size_t>(nx_) * ny_ + 1, 0);
    forEachCell([&](std::size_t, std::size_t c) { ++start_[c + 1]; });
    for (std::size_t c = 1; c < start_.size(); ++c) start_[c] += start_[c - 1];
    ids_.resize(start_.back());
    std::vector<uint32_t> fill(start_.begin(), start_.end() - 1);
    forEachCell([&](std::size_t k, std::size_t c) { ids_[fill[c]++] = static_cast<uint32_t>(k); });
  }

  /// The boxes that may hold a point at fixed-frame @p p, as [*first, *last); false when none can.
  bool candidates(const Eigen::Vector2d& p, const uint32_t** first, const uint32_t** last) const {
    if (!(p.x() >= x0_ && p.x() <= x1_ && p.y() >= y0_ && p.y() <= y1_)) return false;
    const std::size_t c = cellOf(p.x(), p.y());
    *first = ids_.data() + start_[c];
    *last = ids_.data() + start_[c + 1];
    return *first != *last;
  }

 private:
  // Monotonic in x and y (a subtraction and a product by a positive constant, then floor), so a point within a box's
  // bounds falls in a cell between the cells of the bounds' corners.
  int index(double v, double v0, int n) const {
    return std::clamp(static_cast<int>(std::floor((v - v0) * inv_cell_)), 0, n - 1);
  }
  std::size_t cellOf(double x, double y) const {
    return static_cast<std::size_t>(index(y, y0_, ny_)) * static_cast<std::size_t>(nx_) +
           static_cast<std::size_t>(index(x, x0_, nx_));
  }
  template <typename F>
  void forEachCell(F f) const {
    for (std::size_t k = 0; k < lo_.size(); ++k) {
      const int ix0 = index(lo_[k].x(), x0_, nx_), ix1 = index(hi_[k].x(), x0_, nx_);
      const int iy0 = index(lo_[k].y(), y0_, ny_), iy1 = index(hi_[k].y(), y0_, ny_);
      for (int iy = iy0; iy <= iy1; ++iy)
        for (int ix = ix0; ix <= ix1; ++ix) f(k, static_cast<std::size_t>(iy) * static_cast<std::size_t>(nx_) + ix);
    }
  }

  std::vector<Eigen::Vector2d> lo_, hi_;  // per box, its swept bounds [m]
  double x0_, y0_, x1_ = 0.0, y1_ = 0.0, inv_cell_ = 1.0;
  int nx_ = 1, ny_ = 1;
  std::vector<uint32_t> start_, ids_;
};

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
  // The point times' range, for where each box can meet a point (its swept footprint).
  double t_lo = std::numeric_limits<double>::infinity(), t_hi = -t_lo;
  for (std::size_t i = 0; i < cloud.count; ++i) {
    const double t = cloud.time(i);
    if (!std::isfinite(t) || t == 0.0) continue;
    t_lo = std::min(t_lo, t);
    t_hi = std::max(t_hi, t);
  }
  if (!(t_lo <= t_hi)) {
    if (stats != nullptr) *stats = st;
    return cloud;
  }
  const BoxGrid grid(boxes, t_lo, t_hi);
  bool copied = false;
  for (std::size_t i = 0; i < cloud.count; ++i) {
    const float x = cloud.x(i), y = cloud.y(i), z = cloud.z(i);
    if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) continue;
    const double t = cloud.time(i);
    if (!std::isfinite(t) || t == 0.0) continue;
    const Eigen::Vector2d p = a * Eigen::Vector3d(x, y, z) + b0;
    const uint32_t* first = nullptr;
    const uint32_t* last = nullptr;
    if (!grid.candidates(p, &first, &last)) continue;
    for (const uint32_t* k = first; k != last; ++k) {
      const MovingBox& b = boxes[*k];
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
