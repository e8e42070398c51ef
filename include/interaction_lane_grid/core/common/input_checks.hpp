#pragma once

// Limits every input of the core is held to, and the checks that enforce them. Numbers beyond these limits are
// not measurements: they are corrupt messages, and computing cell or row indices from them overflows an int.
// The ROS glue checks messages against the same limits before the core sees them (ros/message_checks.hpp); the
// core checks again, so no caller has to be trusted.

#include <cmath>
#include <string>

#include "interaction_lane_grid/core/common/errors.hpp"
#include "interaction_lane_grid/core/common/geometry.hpp"

namespace interaction_lane_grid {
namespace core {

/// Largest |x| or |y| of a position in any frame [m] (10,000 km: beyond any map, UTM included).
constexpr double kMaxCoordinateM = 1e7;
/// Occupancy grid cell sizes accepted [m].
constexpr double kMinGridResolutionM = 1e-3;
constexpr double kMaxGridResolutionM = 100.0;
/// Largest occupancy grid side [cells] (and at most kMaxGridCells cells in all).
constexpr int kMaxGridSideCells = 100000;
constexpr double kMaxGridCells = 1e8;
/// Most vertices of one polygon (field of view, free space, AOI cell).
constexpr std::size_t kMaxPolygonVertices = 1000000;
/// Largest object extent and speed accepted [m], [m/s].
constexpr double kMaxObjectSizeM = 1000.0;
constexpr double kMaxObjectSpeedMps = 1000.0;

/// A finite coordinate within kMaxCoordinateM?
inline bool usableCoordinate(double v) { return std::isfinite(v) && std::abs(v) <= kMaxCoordinateM; }
inline bool usablePoint(const Point2& p) { return usableCoordinate(p.x()) && usableCoordinate(p.y()); }

/// @throws InvalidArgument naming `what` and the vertex when a vertex is not finite or beyond kMaxCoordinateM, or
/// the ring has more than kMaxPolygonVertices vertices.
inline void checkRing(const Ring2& ring, const std::string& what) {
  if (ring.size() > kMaxPolygonVertices) {
    throw InvalidArgument(what + ": " + std::to_string(ring.size()) + " vertices, more than " +
                          std::to_string(kMaxPolygonVertices));
  }
  for (std::size_t i = 0; i < ring.size(); ++i) {
    if (!usablePoint(ring[i])) {
      throw InvalidArgument(what + ": vertex " + std::to_string(i) + " (" + std::to_string(ring[i].x()) + ", " +
                            std::to_string(ring[i].y()) + ") is not finite or beyond " +
                            std::to_string(kMaxCoordinateM) + " m");
    }
  }
}

}  // namespace core
}  // namespace interaction_lane_grid
