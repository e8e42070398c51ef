#include "interaction_lane_grid/core/ground_truth.hpp"

#include <algorithm>
#include <cmath>

#include "interaction_lane_grid/core/errors.hpp"

namespace interaction_lane_grid {
namespace core {
namespace {

struct Occluder {
  Ring2 ring;
  double a0 = 0.0, a1 = 0.0;  // angular interval seen from the sensor, a0 <= a1 (unwrapped around a0)
  double near = 0.0;          // closest distance of its vertices to the sensor [m]
  bool around = false;        // the sensor is inside it: everything is hidden
};

bool cross(const Point2& a, const Point2& b, const Point2& c, const Point2& d) {
  auto orient = [](const Point2& o, const Point2& p, const Point2& q) {
    return (p.x() - o.x()) * (q.y() - o.y()) - (p.y() - o.y()) * (q.x() - o.x());
  };
  const double d1 = orient(c, d, a), d2 = orient(c, d, b), d3 = orient(a, b, c), d4 = orient(a, b, d);
  return ((d1 > 0) != (d2 > 0)) && ((d3 > 0) != (d4 > 0));
}

}  // namespace

double groundVisibleRange(const std::vector<double>& elevations_rad, double height, double max_range) {
  double best = 0.0;
  for (double e : elevations_rad) {
    if (e >= 0.0) continue;
    const double r = height / std::tan(-e);  // horizontal distance of the beam's ground hit
    if (std::hypot(r, height) <= max_range) best = std::max(best, r);
  }
  return best > 0.0 ? best : max_range;
}

TruthLaneGrid::TruthLaneGrid(const TruthParams& params) : params_(params), characterizer_(params.characterizer) {
  if (!(params_.resolution > 0.0)) throw InvalidArgument("truth resolution must be > 0");
  if (!(params_.range > params_.min_range) || params_.min_range < 0.0) {
    throw InvalidArgument("truth range must be > min_range >= 0");
  }
}

LaneGridResult TruthLaneGrid::compute(const LaneMap& map, const AreaOfInterest& aoi, const Point2& sensor,
                                      const LidarWorld& world, const std::vector<TrackedObject>& truth) {
  // Raster over the AOI's extent.
  Box2 bb;
  for (const auto& l : aoi.lanes)
    for (const auto& c : l.cells)
      for (const auto& p : c.polygon) bb.extend(p);
  const double res = params_.resolution;
  if (!(bb.max.x() >= bb.min.x())) {
    bb.extend(sensor);
  }
  view_.resolution = res;
  view_.origin = Point2(std::floor(bb.min.x() / res) * res - res, std::floor(bb.min.y() / res) * res - res);
  view_.width = static_cast<int>(std::ceil((bb.max.x() - view_.origin.x()) / res)) + 2;
  view_.height = static_cast<int>(std::ceil((bb.max.y() - view_.origin.y()) / res)) + 2;
  const std::size_t n = static_cast<std::size_t>(view_.width) * static_cast<std::size_t>(view_.height);
  data_.assign(n, -1);
  needed_.assign(n, 0);
  view_.data = data_.data();
  // Only pixels under AOI cells matter to the characterizer.
  for (const auto& l : aoi.lanes) {
    for (const auto& c : l.cells) {
      Box2 cb;
      for (const auto& p : c.polygon) cb.extend(p);
      const int c0 = std::max(0, static_cast<int>((cb.min.x() - view_.origin.x()) / res));
      const int c1 = std::min(view_.width - 1, static_cast<int>((cb.max.x() - view_.origin.x()) / res));
      const int r0 = std::max(0, static_cast<int>((cb.min.y() - view_.origin.y()) / res));
      const int r1 = std::min(view_.height - 1, static_cast<int>((cb.max.y() - view_.origin.y()) / res));
      for (int r = r0; r <= r1; ++r)
        for (int k = c0; k <= c1; ++k) needed_[static_cast<std::size_t>(r) * view_.width + k] = 1;
    }
  }
  // Occluders: footprints of boxes and prisms in the height band where they block the sensor's view of the road.
  std::vector<Occluder> occ;
  auto add = [&](Ring2 ring, double bottom, double top, const Point2& at) {
    const double ground = world.groundHeight(at.x(), at.y());
    if (bottom - ground > params_.occluder_max_bottom || top - ground < params_.occluder_min_top) return;
    Occluder o;
    o.ring = std::move(ring);
    o.around = pointInRing(o.ring, sensor);
    double ref = std::atan2(o.ring[0].y() - sensor.y(), o.ring[0].x() - sensor.x());
    o.a0 = o.a1 = ref;
    o.near = 1e300;
    for (const auto& p : o.ring) {
      const double a = ref + wrapAngle(std::atan2(p.y() - sensor.y(), p.x() - sensor.x()) - ref);
      o.a0 = std::min(o.a0, a);
      o.a1 = std::max(o.a1, a);
      o.near = std::min(o.near, (p - sensor).norm());
    }
    occ.push_back(std::move(o));
  };
  for (const auto& b : world.boxes()) {
    const OrientedBox2 box{Point2(b.center_xy.x(), b.center_xy.y()), b.yaw_rad, b.length_m, b.width_m};
    add(box.corners(), b.z_bottom_m, b.z_bottom_m + b.height_m, box.centre);
  }
  for (const auto& p : world.prisms()) {
    if (p.ring.size() < 3) continue;
    Ring2 ring(p.ring.begin(), p.ring.end());
    add(ring, p.z_bottom_m, p.z_bottom_m + p.height_m, ring[0]);
  }
  for (int r = 0; r < view_.height; ++r) {
    for (int k = 0; k < view_.width; ++k) {
      const std::size_t idx = static_cast<std::size_t>(r) * view_.width + k;
      if (!needed_[idx]) continue;
      const Point2 p = view_.origin + Point2((k + 0.5) * res, (r + 0.5) * res);
      const double d = (p - sensor).norm();
      int8_t v = d <= params_.ground_visible_range && d <= params_.range && d >= params_.min_range ? 0 : -1;
      const double a = std::atan2(p.y() - sensor.y(), p.x() - sensor.x());
      for (const Occluder& o : occ) {
        if (pointInRing(o.ring, p)) {
          v = 100;  // the footprint itself: occupied space, seen or not
          break;
        }
        if (v != 0) continue;
        if (o.around) {
          v = -1;
          continue;
        }
        const double rel = o.a0 + wrapAngle(a - o.a0);
        if (rel > o.a1 || d < o.near) continue;
        for (std::size_t i = 0; i < o.ring.size(); ++i) {
          if (cross(sensor, p, o.ring[i], o.ring[(i + 1) % o.ring.size()])) {
            v = -1;
            break;
          }
        }
      }
      data_[idx] = v;
    }
  }
  fov_.clear();
  const int m = 720;
  for (int i = 0; i < m; ++i) {
    const double a = 2.0 * M_PI * i / m;
    fov_.emplace_back(sensor.x() + params_.range * std::cos(a), sensor.y() + params_.range * std::sin(a));
  }
  return characterizer_.characterize(map, aoi, view_, fov_, truth);
}

}  // namespace core
}  // namespace interaction_lane_grid
