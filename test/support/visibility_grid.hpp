#pragma once

// Test and benchmark support: an occupancy grid made by exact 2D visibility from a sensor, playing the free-space
// nodelet's part on constructed scenes. Inside a box occupied, in a box's shadow (seen from the sensor) unknown,
// beyond the range unknown, else free; the field of view is the range's circle.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

#include "interaction_lane_grid/core/common/geometry.hpp"
#include "interaction_lane_grid/core/grid/grid_coverage.hpp"

namespace interaction_lane_grid {
namespace test_support {

struct VisibilityGrid {
  std::vector<int8_t> data;
  core::GridView view;  ///< points into data (moving the struct keeps it valid, copying does not)
  core::Ring2 fov;
};

/// Does the segment a -> b pass through the box? (slab test in the box frame)
inline bool rayHitsBox(const core::Point2& a, const core::Point2& b, const core::OrientedBox2& box) {
  const double c = std::cos(box.yaw), s = std::sin(box.yaw);
  auto local = [&](const core::Point2& p) {
    const core::Point2 d = p - box.centre;
    return core::Point2(c * d.x() + s * d.y(), -s * d.x() + c * d.y());
  };
  const core::Point2 p0 = local(a), d = local(b) - p0;
  double t0 = 0.0, t1 = 1.0;
  const double h[2] = {0.5 * box.length, 0.5 * box.width};
  for (int k = 0; k < 2; ++k) {
    if (std::abs(d[k]) < 1e-12) {
      if (std::abs(p0[k]) > h[k]) return false;
      continue;
    }
    double ta = (-h[k] - p0[k]) / d[k], tb = (h[k] - p0[k]) / d[k];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return false;
  }
  return true;
}

/// A (2 half) m square grid of `res` m cells around the sensor, aligned to multiples of res; a field of view of
/// `fov_vertices` vertices on the range's circle [m].
inline VisibilityGrid visibilityGrid(const core::Point2& sensor, double range,
                                     const std::vector<core::OrientedBox2>& boxes, double half = 100.0,
                                     double res = 0.2, int fov_vertices = 360) {
  VisibilityGrid g;
  const int n = static_cast<int>(std::round(2 * half / res));
  g.data.assign(static_cast<std::size_t>(n) * static_cast<std::size_t>(n), -1);
  g.view.width = g.view.height = n;
  g.view.resolution = res;
  g.view.origin =
      core::Point2(std::floor((sensor.x() - half) / res) * res, std::floor((sensor.y() - half) / res) * res);
  for (int r = 0; r < n; ++r) {
    for (int c = 0; c < n; ++c) {
      const core::Point2 p = g.view.origin + core::Point2((c + 0.5) * res, (r + 0.5) * res);
      if ((p - sensor).norm() > range) continue;
      int8_t v = 0;
      for (const auto& b : boxes) {
        if (b.contains(p)) {
          v = 100;
          break;
        }
        if (rayHitsBox(sensor, p, b)) v = -1;
      }
      g.data[static_cast<std::size_t>(r) * static_cast<std::size_t>(n) + static_cast<std::size_t>(c)] = v;
    }
  }
  g.view.data = g.data.data();
  for (int k = 0; k < fov_vertices; ++k) {
    const double a = 2 * M_PI * k / fov_vertices;
    g.fov.emplace_back(sensor.x() + range * std::cos(a), sensor.y() + range * std::sin(a));
  }
  return g;
}

}  // namespace test_support
}  // namespace interaction_lane_grid
