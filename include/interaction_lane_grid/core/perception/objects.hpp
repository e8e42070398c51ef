#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "interaction_lane_grid/core/common/geometry.hpp"

namespace interaction_lane_grid {
namespace core {

/// Road-user class (values match TrackedObject.msg).
enum class ObjectClass : uint8_t { Unknown = 0, Car = 1, Truck = 2, TwoWheeler = 3, Pedestrian = 4 };

/// An oriented 2D box: a road user's footprint [m, rad].
struct OrientedBox2 {
  Point2 centre{0.0, 0.0};
  double yaw = 0.0;     ///< heading of the length axis [rad]
  double length = 0.0;  ///< along the heading [m]
  double width = 0.0;   ///< across the heading [m]

  /// Corners counter-clockwise: front-left, rear-left, rear-right, front-right [m].
  Ring2 corners() const {
    const Point2 f(std::cos(yaw), std::sin(yaw)), l(-f.y(), f.x());
    const double hl = 0.5 * length, hw = 0.5 * width;
    return {centre + hl * f + hw * l, centre - hl * f + hw * l, centre - hl * f - hw * l, centre + hl * f - hw * l};
  }
  bool contains(const Point2& p, double margin = 0.0) const {
    const Point2 d = p - centre;
    const double c = std::cos(yaw), s = std::sin(yaw);
    return std::abs(c * d.x() + s * d.y()) <= 0.5 * length + margin &&
           std::abs(-s * d.x() + c * d.y()) <= 0.5 * width + margin;
  }
  /// Centre of the front edge [m].
  Point2 front() const { return centre + 0.5 * length * Point2(std::cos(yaw), std::sin(yaw)); }
};

/// A road user in a fixed frame: a tracked cluster, the simulator's truth, or another detector's output.
struct TrackedObject {
  int32_t id = 0;
  ObjectClass cls = ObjectClass::Unknown;
  OrientedBox2 box;
  double z_bottom = 0.0;                                 ///< [m]
  double height = 0.0;                                   ///< [m]
  Eigen::Vector2d velocity{0.0, 0.0};                    ///< [m/s]
  double yaw_rate = 0.0;                                 ///< [rad/s]
  Eigen::Matrix4d covariance = Eigen::Matrix4d::Zero();  ///< of (x, y, vx, vy)
  double quality = 1.0;                                  ///< 0..1
  double age = 0.0;                                      ///< [s]
  uint32_t hits = 0;
  bool moving = false;
  /// The part of the box the detector vouches for (issue 15): seen in its points, or a size its class surely has.
  /// A box on the box's axes, seen_length x seen_width [m], centred seen_offset from the box centre (x along the
  /// heading, y to its left) [m]; the rest of the box is a prior's guess (a truck's or bus's length not yet seen end
  /// to end). 0 on an axis (or a size >= the box's) = unknown = that whole axis counts as seen: ground truth, and
  /// detectors that do not say. The characterizer fills unseen cells Occupied only under this part (seenBox()).
  double seen_length = 0.0;
  double seen_width = 0.0;
  Eigen::Vector2d seen_offset{0.0, 0.0};

  double speed() const { return velocity.norm(); }

  /// The seen part as a box inside `box`, each end grown by @p margin [m] (>= 0) towards the unseen part and never
  /// beyond the box: the seen part's far edge is where the returns ended, short of the face's real end by up to a
  /// return spacing.
  OrientedBox2 seenBox(double margin = 0.0) const {
    OrientedBox2 s = box;
    // One axis: the seen interval [lo, hi] in box coordinates, grown and clamped to [-full/2, full/2].
    auto axis = [margin](double full, double seen, double offset, double& size) {
      if (!(seen > 0.0) || !(seen < full) || !std::isfinite(offset)) {
        size = full;
        return 0.0;
      }
      const double half = 0.5 * full;
      const double mid = std::clamp(offset, -(half - 0.5 * seen), half - 0.5 * seen);
      const double lo = std::max(-half, mid - 0.5 * seen - margin), hi = std::min(half, mid + 0.5 * seen + margin);
      size = hi - lo;
      return 0.5 * (lo + hi);
    };
    const double a = axis(box.length, seen_length, seen_offset.x(), s.length);
    const double b = axis(box.width, seen_width, seen_offset.y(), s.width);
    const Point2 f(std::cos(box.yaw), std::sin(box.yaw)), l(-f.y(), f.x());
    s.centre = box.centre + a * f + b * l;
    return s;
  }
};

/// Moves every object by dt_s [s] at constant velocity and yaw rate: objects of another instant brought to this one
/// (dt_s < 0: back in time). Covariance and age are left as they are.
inline void predictObjects(std::vector<TrackedObject>& objects, double dt_s) {
  for (auto& o : objects) {
    o.box.centre += dt_s * o.velocity;
    o.box.yaw += dt_s * o.yaw_rate;
    if (o.yaw_rate != 0.0) {
      const double c = std::cos(dt_s * o.yaw_rate), s = std::sin(dt_s * o.yaw_rate);
      o.velocity = Eigen::Vector2d(c * o.velocity.x() - s * o.velocity.y(), s * o.velocity.x() + c * o.velocity.y());
    }
  }
}

/// Road users at one instant.
struct ObjectList {
  int64_t stamp_ns = 0;
  std::vector<TrackedObject> objects;
};

/// Default footprint and height of a class [m] (length, width, height).
inline Eigen::Vector3d defaultSize(ObjectClass c) {
  switch (c) {
    case ObjectClass::Car:
      return {4.5, 1.8, 1.5};
    case ObjectClass::Truck:
      return {10.0, 2.5, 3.5};
    case ObjectClass::TwoWheeler:
      return {2.0, 0.8, 1.6};
    case ObjectClass::Pedestrian:
      return {0.6, 0.6, 1.75};
    case ObjectClass::Unknown:
      break;
  }
  return {1.0, 1.0, 1.0};
}

}  // namespace core
}  // namespace interaction_lane_grid
