#pragma once

#include <optional>
#include <string>
#include <vector>

#include "interaction_lane_grid/core/map/lane_map.hpp"

namespace interaction_lane_grid {
namespace core {

/// How the route enters a lane.
/// ChangeOncoming, FollowOncoming and ReturnFromOncoming are the steps of an overtaking against traffic: the ego
/// crosses its left bound into the oncoming lane (LaneRelations::oncoming_left), drives it against its direction
/// (onto its predecessors), and crosses back into the own-direction lane sharing that bound.
enum class Transition : uint8_t {
  Start = 0,
  Follow = 1,
  ChangeLeft = 2,
  ChangeRight = 3,
  ChangeOncoming = 4,      ///< lane change against traffic: into the oncoming lane, driven against its direction
  FollowOncoming = 5,      ///< still against traffic: the predecessor of the previous (oncoming) lane
  ReturnFromOncoming = 6,  ///< back from the oncoming lane into the own-direction lane beside it
};
const char* toString(Transition t);
/// The step's lane is entered by a lane change (ChangeLeft/Right, ChangeOncoming, ReturnFromOncoming).
bool isLaneChange(Transition t);
/// The step's lane is driven against its direction (ChangeOncoming, FollowOncoming).
bool drivenAgainst(Transition t);

struct RouteStep {
  LaneId lane = 0;
  Transition via = Transition::Start;
};

/// The ego's intended path on the lane graph (the strategic level of section III-A).
struct Route {
  std::vector<RouteStep> steps;
  double cost = 0.0;    ///< driven length plus lane-change penalties [m]
  double length = 0.0;  ///< driven length along centerlines, start lane's remainder included [m]
  int lane_changes = 0;
  double start_s = 0.0;  ///< ego station on the first lane [m]
  /// Lanes of the steps already driven (dropped by advanceRoute or kept over a re-plan by RouteFollower), most
  /// recent last, at most kMaxPassedLanes: the path behind the ego follows them back through a merge instead of
  /// guessing a predecessor. Not part of the route ahead (laneIds, contains, lengths and costs ignore them).
  std::vector<LaneId> passed;

  std::vector<LaneId> laneIds() const;
  bool contains(LaneId id) const;
};

/// Longest Route::passed kept [lanes]: far more than the 20 m behind the ego that the AOI needs.
constexpr std::size_t kMaxPassedLanes = 32;

/// Appends `lane` to route.passed (unless it is already its last entry), keeping at most kMaxPassedLanes.
void rememberPassed(Route& route, LaneId lane);

struct RoutingOptions {
  double lane_change_penalty = 30.0;  ///< added cost of one lane change [m]
  /// Added cost of a lane change against traffic into the oncoming lane [m] (the return costs
  /// lane_change_penalty). Unset: routes never use oncoming lanes. Only where the bound permits the crossing.
  std::optional<double> oncoming_lane_change_penalty;
};

/// Why a route was not found (a clear result, not an exception).
struct RouteFailure {
  std::string reason;
};

/// Shortest route (length + lane-change penalties) from station start_s of `from` to lane `to`.
/// Returns the failure reason when `to` cannot be reached or a lane is unknown / not a vehicle lane.
/// @throws InvalidArgument when options.lane_change_penalty is negative or not finite, or start_s is not finite.
std::optional<Route> planRoute(const LaneMap& map, LaneId from, LaneId to, const RoutingOptions& options = {},
                               double start_s = 0.0, RouteFailure* failure = nullptr);

/// A route handed over as a list of lane ids (e.g. by a mission planner), checked for connectivity: each lane
/// must be a successor of the previous one or a neighbour the previous one may change into; an oncoming lane the
/// previous one may cross into is driven against traffic (its predecessors follow, then the lane back beside it),
/// whatever options.oncoming_lane_change_penalty says (the mission planner chose it). Lengths and costs as
/// planRoute with `options`. Returns std::nullopt with the reason naming the first break (or the unknown lane).
std::optional<Route> routeFromLanes(const LaneMap& map, const std::vector<LaneId>& lanes,
                                    const RoutingOptions& options = {}, double start_s = 0.0,
                                    RouteFailure* failure = nullptr);

/// Follows the ego along its route: drops the steps it has passed (into Route::passed) and updates start_s. Returns
/// false (route left unchanged) when the ego is on none of the route's lanes, i.e. it left the route and a new one
/// must be planned.
bool advanceRoute(const LaneMap& map, Route& route, const Point2& ego, double yaw, double max_heading_error = M_PI / 3);

/// Drops the steps before `step` into Route::passed and sets start_s to station s on the new first step.
/// @throws InvalidArgument when step is not a step of the route.
void advanceRouteTo(const LaneMap& map, Route& route, std::size_t step, double s);

/// Does p lie on the route's lanes (within their polygons)? Returns the step index, or nullopt.
std::optional<std::size_t> locateOnRoute(const LaneMap& map, const Route& route, const Point2& p, double yaw,
                                         double max_heading_error = M_PI / 3);

}  // namespace core
}  // namespace interaction_lane_grid
