#pragma once

#include <cstddef>
#include <vector>

#include <Eigen/Core>

namespace interaction_lane_grid {
namespace core {

/// A 2D point in a metric frame [m].
using Point2 = Eigen::Vector2d;
/// A polygon's outer ring: vertices without the closing duplicate, counter-clockwise for a positive area.
using Ring2 = std::vector<Point2>;

/// Signed area of a ring [m^2]; positive when counter-clockwise.
double signedArea(const Ring2& ring);
/// True when p lies inside the ring (even-odd rule; points on the border count as inside or outside arbitrarily).
bool pointInRing(const Ring2& ring, const Point2& p);
/// Wrap an angle to (-pi, pi] [rad].
double wrapAngle(double a);
/// Area [m^2] of a ring inside a convex ring (either orientation), by clipping the first with the second
/// (Sutherland-Hodgman). The first may be non-convex: the clipped ring may then have degenerate edges, but its area
/// is right. 0 when either has fewer than 3 vertices. `a`, `b`: reusable buffers (no allocation once grown).
double convexClipArea(const Ring2& ring, const Ring2& convex, Ring2& a, Ring2& b);
double convexClipArea(const Ring2& ring, const Ring2& convex);

/// Foot of a point on a polyline.
struct PolylineProjection {
  double s = 0.0;         ///< arc length of the foot point along the polyline [m]
  double lateral = 0.0;   ///< signed distance, positive to the left of the direction of travel [m]
  double distance = 0.0;  ///< unsigned distance from the point to the foot [m]
  std::size_t segment = 0;
};

/// An open 2D polyline with its cumulative arc length, the basic geometry of lane bounds and centerlines.
class Polyline {
 public:
  Polyline() = default;
  /// @throws InvalidArgument with fewer than 2 points or a non-finite coordinate.
  explicit Polyline(std::vector<Point2> points);

  const std::vector<Point2>& points() const { return points_; }
  /// Cumulative arc length at every vertex [m]; front() == 0.
  const std::vector<double>& stations() const { return s_; }
  double length() const { return s_.empty() ? 0.0 : s_.back(); }
  std::size_t size() const { return points_.size(); }
  bool empty() const { return points_.empty(); }
  const Point2& front() const { return points_.front(); }
  const Point2& back() const { return points_.back(); }

  /// Point at arc length s [m], clamped to [0, length()].
  Point2 pointAt(double s) const;
  /// Heading of the segment at arc length s [rad, counter-clockwise from +x].
  double headingAt(double s) const;
  /// Closest point of the polyline to p (the first segment among equally close ones). Long polylines are searched
  /// through a tree of bounding boxes over chunks of segments, skipping boxes farther than the best so far: a 40 km
  /// centerline of 80,000 points costs a few dozen segment tests per projection, not 80,000.
  PolylineProjection project(const Point2& p) const;
  /// The part between arc lengths s0 < s1 [m] (clamped), with interpolated end points and the vertices between.
  std::vector<Point2> slice(double s0, double s1) const;
  /// The same curve with vertices evenly spaced at the largest spacing not above `step` [m], end points kept.
  /// @throws InvalidArgument if step <= 0.
  Polyline resampled(double step) const;
  /// The same points in reverse order.
  Polyline reversed() const;

 private:
  std::size_t segmentAt(double s) const;
  /// Smallest squared distance to segment i seen so far gives way to d2 or, on a tie, to a lower index.
  void projectOnSegment(const Point2& p, std::size_t i, double* best_d2, PolylineProjection* best) const;
  void searchTree(const Point2& p, std::size_t level, std::size_t node, double* best_d2,
                  PolylineProjection* best) const;
  static constexpr std::size_t kChunk = 16;  ///< segments per leaf of the box tree
  std::vector<Point2> points_;
  std::vector<double> s_;
  /// Box tree: level 0 boxes segments [k*kChunk, (k+1)*kChunk), level l+1 node j holds level l nodes 2j and 2j+1;
  /// the last level is the root. Empty for short polylines (scanned in full).
  std::vector<std::vector<Point2>> tree_min_, tree_max_;
};

/// Axis-aligned 2D box [m].
struct Box2 {
  Point2 min{1e300, 1e300};
  Point2 max{-1e300, -1e300};
  void extend(const Point2& p) {
    min = min.cwiseMin(p);
    max = max.cwiseMax(p);
  }
  bool intersects(const Box2& o, double margin = 0.0) const {
    return min.x() <= o.max.x() + margin && o.min.x() <= max.x() + margin && min.y() <= o.max.y() + margin &&
           o.min.y() <= max.y() + margin;
  }
  bool contains(const Point2& p, double margin = 0.0) const {
    return p.x() >= min.x() - margin && p.x() <= max.x() + margin && p.y() >= min.y() - margin &&
           p.y() <= max.y() + margin;
  }
};

}  // namespace core
}  // namespace interaction_lane_grid
