#pragma once

/// @file
/// The ego's lane and the following of its route, shared by the lane-map server nodelet and offline_lane_grid.
///
/// Where lanes overlap (a mini roundabout, a junction's connectors) the ego lies in several lanes at once, and a
/// pose a few decimetres off its lane's polygon lies in another one only. Matching the ego to "the best lane of the
/// map" there makes it jump to an overlapping lane, the route is dropped and re-planned from that lane, and the area
/// of interest jumps with it. matchEgoLane matches the ego to the route's lanes first, then to the map, and keeps
/// the lane it matched last while the ego stays within a hysteresis distance of it. Units: metres, radians.

#include <cmath>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "interaction_lane_grid/core/map/lane_map.hpp"
#include "interaction_lane_grid/core/map/routing.hpp"

namespace interaction_lane_grid {
namespace core {

/// Largest ego-lane hysteresis accepted [m]: beyond a lane width the ego would stay on a lane it has left.
constexpr double kMaxEgoLaneHysteresis = 5.0;

/// How the ego is matched to a lane.
struct EgoLaneParams {
  /// Largest ego yaw minus lane heading for the ego to be on a lane [rad], in (0, pi].
  double max_heading_error = M_PI / 3.0;
  /// The lane matched last stays the ego's lane while the ego is at most this far outside its polygon [m], in
  /// [0, kMaxEgoLaneHysteresis]; 0: no hysteresis. A later route lane containing the ego still takes over at once
  /// (progress along the route is not delayed).
  double hysteresis = 1.0;

  /// @throws InvalidArgument naming the bad field.
  void validate() const;
};

/// The ego's lane.
struct EgoLaneMatch {
  LaneId lane = 0;
  double s = 0.0;        ///< ego station on the lane's centerline [m], clamped to the lane
  double lateral = 0.0;  ///< signed offset from the centerline, left positive [m]
  /// The route step of `lane` when the ego is on the route (the index in Route::steps), else unset.
  std::optional<std::size_t> route_step;
  /// True when the ego lies outside the lane's polygon and the lane was kept by the hysteresis.
  bool kept = false;
};

/// Distance from p to the ring's polygon [m]: 0 inside.
double distanceToPolygon(const Ring2& ring, const Point2& p);

/// Matches the ego (at ego [m], heading yaw [rad]) to a lane, in this order:
/// 1. a route step whose lane contains the ego with an agreeing heading: the first at or after the step of
///    `previous` (the lane matched last, when it is on the route), then the first before it;
/// 2. `previous` itself while the ego is within params.hysteresis of its polygon with an agreeing heading (a route
///    lane gets its step);
/// 3. LaneMap::matchPose.
/// A lane the route drives against traffic is matched with the ego heading the other way. `route` may be null (no
/// route: 2 and 3 only). std::nullopt when the ego is on no lane at all (or its pose is not finite).
/// @throws InvalidArgument for invalid params.
std::optional<EgoLaneMatch> matchEgoLane(const LaneMap& map, const Route* route, const Point2& ego, double yaw,
                                         std::optional<LaneId> previous, const EgoLaneParams& params = {});

/// Parameters of route following.
struct RouteFollowerParams {
  RoutingOptions routing;  ///< for the routes it plans
  EgoLaneParams ego;       ///< matching the ego to a lane
  /// @throws InvalidArgument naming the bad field.
  void validate() const;
};

/// Keeps the ego's route to a goal lane up to date from its poses: matches the ego to a lane (matchEgoLane), drops
/// the route steps it has passed into Route::passed, and re-plans from its lane when it has left the route. The
/// lane-map server nodelet and offline_lane_grid both follow their route with it. Not thread-safe.
class RouteFollower {
 public:
  /// @throws InvalidArgument for invalid params.
  explicit RouteFollower(const RouteFollowerParams& params = {});

  /// A new goal lane: the route is re-planned at the next update.
  void setGoal(LaneId goal);
  /// A route handed over (e.g. by a mission planner); its goal is its last lane. The ego may be anywhere along it:
  /// the next update drops the steps it has passed.
  void setRoute(Route route);

  enum class Status { Ok, NoGoal, EgoOffMap, NoRoute };
  struct Result {
    Status status = Status::NoGoal;
    std::string message;
    bool replanned = false;  ///< a new route was planned in this update (the ego left the old one, or a new goal)
  };
  /// Follows the ego to its pose (ego [m], yaw [rad]) on `map`. Never throws for an expected condition.
  Result update(const LaneMap& map, const Point2& ego, double yaw);

  const std::optional<LaneId>& goal() const { return goal_; }
  /// The route from the ego's lane (step 0) to the goal; unset without a goal or when none was found.
  const std::optional<Route>& route() const { return route_; }
  /// The ego's lane in the last update; unset when it was on no lane. With a route, route_step is 0.
  const std::optional<EgoLaneMatch>& egoLane() const { return ego_; }

 private:
  RouteFollowerParams params_;
  std::optional<LaneId> goal_;
  std::optional<Route> route_;
  std::optional<EgoLaneMatch> ego_;
  std::vector<LaneId> carried_passed_;  // Route::passed kept over a new goal or a failed plan
};

}  // namespace core
}  // namespace interaction_lane_grid
