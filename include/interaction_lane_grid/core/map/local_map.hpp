#pragma once

#include <cstddef>
#include <memory>
#include <optional>

#include "interaction_lane_grid/core/common/geometry.hpp"
#include "interaction_lane_grid/core/map/lane_map.hpp"

namespace interaction_lane_grid {
namespace core {

struct AreaOfInterest;

/// The part of a lane map a consumer needs around the ego (issue 20: a city-scale map is not sent whole to every
/// consumer). Parameters of LocalMapWindow.
struct LocalMapParams {
  /// Lanes whose bounding box meets the disc of this radius around the window's centre are the window's core
  /// lanes [m], in [50, 1e5].
  double radius_m = 1000.0;
  /// A new window is cut, centred on the ego, as soon as a lane of the AOI no longer meets the disc of
  /// radius_m - recentre_margin_m [m], in (0, radius_m / 2]. While the new window travels to the consumer, the AOI of
  /// the next frames (the ego moves a few metres per frame) still lies in the old one.
  double recentre_margin_m = 200.0;

  /// @throws InvalidArgument naming the bad field.
  void validate() const;
};

/// What extractLocalMap() kept.
struct LocalMapStats {
  std::size_t core_lanes = 0;    ///< bounding box meets the disc
  std::size_t ring_lanes = 0;    ///< related to a core lane or to a lane related to one (two rings)
  std::size_t dropped_refs = 0;  ///< references from the outer ring to lanes left out
};

/// Distance from `p` to the box (0 inside) [m].
double distanceToBox(const Box2& box, const Point2& p);

/// The lanes of `map` whose bounding box meets the disc (centre, radius) ("core" lanes), every lane a core lane
/// refers to (successors, predecessors, neighbours, oncoming and reverse lanes, conflicts: ring 1) and every lane a
/// ring-1 lane refers to (ring 2), with all their geometry, attributes and relations; the references of ring-2 lanes
/// to lanes outside are dropped. So every relation of a core or ring-1 lane is the full map's, and any walk of two
/// relations from a core lane ends on a lane that is there: what the characterizer reads from the lanes of an AOI
/// that lies within the disc. Lanes keep the full map's order; the report is the full map's.
/// @param radius_m [m], > 0 and finite; centre finite.
/// @throws InvalidArgument on a bad centre or radius.
LaneMap extractLocalMap(const LaneMap& map, const Point2& centre, double radius_m, LocalMapStats* stats = nullptr);

/// Decides when to cut a new local map around the ego, and cuts it.
class LocalMapWindow {
 public:
  explicit LocalMapWindow(const LocalMapParams& params);  ///< @throws InvalidArgument (params.validate())

  /// True when no window was cut yet, or some lane of `aoi` no longer meets the disc of radius
  /// radius_m - recentre_margin_m around the current centre.
  bool needsRecentre(const LaneMap& map, const AreaOfInterest& aoi) const;

  /// Cuts the window of `map` centred on `ego` (ego finite) and makes it current.
  std::shared_ptr<const LaneMap> recentre(const LaneMap& map, const Point2& ego);

  /// Forget the current window (a new map was loaded).
  void reset();

  const std::optional<Point2>& centre() const { return centre_; }
  const LocalMapParams& params() const { return params_; }
  const LocalMapStats& lastStats() const { return stats_; }
  std::size_t recentres() const { return recentres_; }

 private:
  LocalMapParams params_;
  std::optional<Point2> centre_;
  LocalMapStats stats_;
  std::size_t recentres_ = 0;
};

}  // namespace core
}  // namespace interaction_lane_grid
