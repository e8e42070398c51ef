#pragma once

/// @file
/// Compensation of road users' own motion during the sweep. Deskewing (deskew.hpp) moves every point into the sensor
/// frame at the stamp, which puts the static world right; a road user moving at v is then where it was when swept,
/// v * t from its place at the stamp (t: the point's firing time after the stamp), up to 1.5 m at 15 m/s over a
/// 0.1 s sweep, and its own points are smeared by v times the time its extent took to sweep. This moves each point
/// of a moving tracked road user back to the stamp: p - v * t, with v the track's velocity (the tracks of the
/// previous scan predicted to this stamp, so clustering, tracking and the free space all see unsmeared road users).
/// Units: metres, seconds.

#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Geometry>

#include "interaction_lane_grid/core/perception/objects.hpp"
#include "interaction_lane_grid/core/perception/point_cloud_view.hpp"

namespace interaction_lane_grid {
namespace core {

/// Parameters of compensateRoadUserMotion().
struct RoadUserMotionParams {
  /// On: the points of moving tracked road users are moved to the stamp (needs a per-point time field).
  bool enabled = true;
  /// A point belongs to a track when, moved back to the stamp, it lies within the track's box grown by this on each
  /// side [m], in [0, 2]: the box noise of a track (0.3 m) without reaching the next lane's road user.
  double box_margin_m = 0.3;
  /// @throws InvalidArgument naming the field out of range.
  void validate() const;
};

/// What one compensation did.
struct RoadUserMotionStats {
  std::size_t tracks = 0;    ///< moving tracks used
  std::size_t points = 0;    ///< points moved
  double max_shift_m = 0.0;  ///< largest move of a point [m]
};

/// Moves every point of @p cloud (sensor frame at the stamp, deskewed) with a finite time that lies, moved back by
/// its track's motion, inside the box of a moving track of @p tracks (fixed frame, at the cloud's stamp; the first
/// such track in order) by -v * t, rotated into the sensor frame with @p sensor_in_fixed, and sets its time to 0
/// (its position now holds at the stamp: the tracker then takes it as measured at the stamp). Objects not flagged
/// moving are left alone (a stopped car's velocity noise must not move its points).
/// @return a view with @p cloud's layout over @p bytes (a copy of the cloud) when a point moved, else @p cloud itself.
/// @throws InvalidArgument for invalid @p params or a non-finite pose.
PointCloudView compensateRoadUserMotion(const PointCloudView& cloud, const std::vector<TrackedObject>& tracks,
                                        const Eigen::Isometry3d& sensor_in_fixed, const RoadUserMotionParams& params,
                                        std::vector<uint8_t>& bytes, RoadUserMotionStats* stats = nullptr);

}  // namespace core
}  // namespace interaction_lane_grid
