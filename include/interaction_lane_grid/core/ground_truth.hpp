#pragma once

// Lane-grid ground truth for simulated frames: the true state of every AOI cell from exact 2D geometry
// (visibility from the sensor against the true footprints and static obstacles, the field of view), the true
// road users' safety and protected areas, with the characterizer's precedence.

#include <cstdint>
#include <vector>

#include "interaction_lane_grid/core/area_of_interest.hpp"
#include "interaction_lane_grid/core/lane_grid.hpp"
#include "interaction_lane_grid/core/lidar_world.hpp"
#include "interaction_lane_grid/core/objects.hpp"

namespace interaction_lane_grid {
namespace core {

struct TruthParams {
  double resolution = 0.2;  ///< visibility raster [m] (the free-space grid's default)
  double range = 100.0;     ///< field of view: the sensor's range [m]
  /// Farthest ground the sensor's beams reach within `range` [m] (the lowest-angle beam's ground hit): beyond it
  /// the road surface cannot be observed, so it is unknown inside the field of view (Hidden), as it is to the
  /// free-space estimator. See groundVisibleRange().
  double ground_visible_range = 100.0;
  double min_range = 0.0;             ///< no view closer than this [m]
  double occluder_max_bottom = 2.5;   ///< obstacles starting higher above the ground do not block (branches) [m]
  double occluder_min_top = 0.3;      ///< obstacles lower than this do not block (kerbs) [m]
  CharacterizerParams characterizer;  ///< same thresholds and deceleration as the stack
};

/// Farthest ground hit of any beam within max_range [m], for a sensor `height` above flat ground [m] and its
/// beam elevations [rad] (negative: down). max_range when no downward beam reaches the ground in range.
double groundVisibleRange(const std::vector<double>& elevations_rad, double height, double max_range);

/// Exact 2D visibility of the AOI's cells, then the characterizer on the true road users.
class TruthLaneGrid {
 public:
  explicit TruthLaneGrid(const TruthParams& params = {});

  /// @param sensor_xy  sensor position in the map frame at the scan start [m]
  /// @param world      the scanned world (boxes at their scan-start pose, prisms)
  /// @param truth      the true road users at the scan start
  LaneGridResult compute(const LaneMap& map, const AreaOfInterest& aoi, const Point2& sensor_xy,
                         const LidarWorld& world, const std::vector<TrackedObject>& truth);

  /// The visibility raster of the last compute() (only pixels under AOI cells are evaluated; others unknown).
  const GridView& grid() const { return view_; }
  const Ring2& fieldOfView() const { return fov_; }

 private:
  TruthParams params_;
  LaneGridCharacterizer characterizer_;
  std::vector<int8_t> data_;
  std::vector<uint8_t> needed_;
  GridView view_;
  Ring2 fov_;
};

}  // namespace core
}  // namespace interaction_lane_grid
