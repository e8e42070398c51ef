#pragma once

/// @file
/// Area of interest (paper section III-A/III-B, table I): the lanes that interact with the ego's intended path, of
/// primary order (lane keeping, changing, merging, crossing with the path) and secondary order (the same relations
/// with a primary lane), pruned to a distance horizon and cut into cells along their centerlines.
///
/// Everything here runs per update and uses only the lane graph precomputed by LaneMap (conflicts, neighbours,
/// successors): no GEOS. Units: metres, radians, seconds, metres per second.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "interaction_lane_grid/core/common/geometry.hpp"
#include "interaction_lane_grid/core/map/lane_map.hpp"
#include "interaction_lane_grid/core/map/route_follower.hpp"
#include "interaction_lane_grid/core/map/routing.hpp"

namespace interaction_lane_grid {
namespace core {

/// How an AOI lane interacts with the path (primary order) or with a primary lane (secondary order).
/// When a lane qualifies in several ways the most important is kept: Keeping > ChangingOncoming > Merging >
/// Crossing > Changing (sharing space for good outranks a point of conflict, which outranks a lane change that may
/// not happen; a lane the ego drives against traffic is shared head-on, the worst conflict).
enum class InteractionType : uint8_t {
  Keeping = 0,   ///< a lane of the intended path itself
  Changing = 1,  ///< a same-direction neighbour the ego (or the primary lane's traffic) may change into
  Merging = 2,   ///< flows into the lane it interacts with (MERGING conflict, or a predecessor joining it)
  Crossing = 3,  ///< crosses the lane it interacts with (CROSSING conflict)
  /// An oncoming lane the path borrows (a lane change against traffic, e.g. overtaking on a two-lane road): its
  /// traffic approaches head-on, so it is walked from the interaction point upstream like a merging lane.
  ChangingOncoming = 4,
};

/// Importance of an interaction type: 0 (Keeping) is the most important, then ChangingOncoming, Merging,
/// Crossing, Changing.
int importanceRank(InteractionType t);
/// "keeping", "changing", "merging", "crossing" or "changing_oncoming".
const char* toString(InteractionType t);

/// Outcome of an AOI update. Expected conditions are reported here, never thrown.
enum class AoiStatus : uint8_t {
  Ok = 0,                   ///< the ego is on the route and the path reaches the horizon
  EgoOffMap,                ///< no vehicle lane contains the ego pose (or the pose is not finite): empty AOI
  NoRoute,                  ///< the route has no steps: best effort along the straightest successors of the ego lane
  RouteInvalid,             ///< a route lane is not in the map: the route is used up to that lane
  EgoOffRoute,              ///< the ego is on the map but on no route lane: best effort from the matched lane
  RouteShorterThanHorizon,  ///< the path (route end, dead end) stops before the horizon
  DegenerateLane,           ///< a path lane is shorter than kAoiDegenerateLength: passed through, (almost) no cells
};
/// Snake-case name of the status ("ok", "ego_off_map", ...).
const char* toString(AoiStatus s);

/// Lanes shorter than this are treated as degenerate (zero-length) [m].
constexpr double kAoiDegenerateLength = 0.01;

/// AOI parameters. Every distance is in metres along lane centerlines.
struct AoiParams {
  double horizon = 100.0;  ///< path length of interest ahead of the ego (the paper's value) [m], >= 0
  double behind = 20.0;    ///< path length kept behind the ego [m], >= 0
  /// Time horizon [s], >= 0; 0 = off. When on, the horizon is max(horizon, ego_speed * horizon_time).
  double horizon_time = 0.0;
  /// Rear span of a lane-change neighbour behind its interaction point, for traffic approaching from behind [m].
  double lane_change_rear = 50.0;
  /// Upstream length of a merging/crossing lane from its interaction point [m], >= 0; unset = the (effective) horizon.
  std::optional<double> interaction_upstream;
  /// Upstream length of a secondary lane from its interaction point with the primary lane [m], >= 0.
  double secondary_upstream = 30.0;
  /// Also treat same-direction neighbours as lane-changing lanes where the bound forbids the change.
  bool include_forbidden_lane_changes = false;
  /// Order of the same-direction neighbours of the path that it does not change into. false (the paper, III-A:
  /// "the changing lanes belong to the secondary order"): AOI(2), so that a road user on them can protect an
  /// AOI(1) lane; true: AOI(1) "changing" lanes whenever a change is permitted (the choice before issue 16, for a
  /// planner that wants their summaries as primary lanes). Neighbours the path changes into are path lanes either way.
  bool lane_change_neighbours_primary = false;
  double cell_length = 1.0;  ///< nominal cell length along the centerline (the paper's value) [m], > 0
  /// Cell growth [-], >= 0; 0 = off. The step is cell_length * (1 + cell_growth * |distance| / horizon) (paper VI-D).
  double cell_growth = 0.0;
  /// Largest ego yaw minus lane heading for the ego to be on a lane [rad], in (0, pi].
  double max_heading_error = M_PI / 3.0;
  bool compute_cells = true;  ///< false: lanes and ranges only (cells empty)

  /// Vulnerable road users (issue 17): VRU lanes (crosswalks, walkways, cycle lanes; Lane::vru()) whose conflict
  /// with a path lane lies on the pruned path become AOI(1) lanes, typed by the conflict (crossing; merging for a
  /// cycle lane that shares a successor with the path lane). Their span upstream of the interaction point is the
  /// distance the fastest of their users covers in the ego's time to the conflict:
  /// clamp(distance / max(ego speed, vru_min_ego_speed_mps), 0, vru_max_time_s) * speed, at least
  /// vru_min_upstream_m, at most the vehicle interaction span; their range also covers the shared space (the cells
  /// of a crosswalk over the path lane). They have no secondary lanes (a crosswalk over a lane that merges into the
  /// path is met by that lane's traffic first).
  bool vru = true;
  double pedestrian_speed_mps = 1.4;  ///< a walking pedestrian [m/s], >= 0
  /// A jogger [m/s], >= 0: pedestrian lanes use max(pedestrian_speed_mps, jogger_speed_mps) (0 = walkers only).
  double jogger_speed_mps = 3.0;
  double cyclist_speed_mps = 7.0;  ///< a cyclist, for bicycle lanes [m/s], >= 0
  /// Floor of the ego speed in the time to the conflict (a stopped ego would make it infinite) [m/s], > 0.
  double vru_min_ego_speed_mps = 1.0;
  double vru_max_time_s = 10.0;     ///< cap of the time to the conflict [s], >= 0
  double vru_min_upstream_m = 3.0;  ///< shortest span upstream of a VRU lane's interaction point [m], >= 0
  /// Cell length along a VRU lane [m], > 0 (1 m along a crosswalk; one cell spans the lane's whole width, see README).
  double vru_cell_length_m = 1.0;

  /// @throws InvalidArgument naming the first bad field (negative or non-finite distance, cell_length <= 0, ...).
  void validate() const;
};

/// Where an AOI lane starts to share space with the lane it interacts with.
struct InteractionPoint {
  /// Lane the point lies on: the AOI lane itself, or for an upstream continuation the lane it leads into (the
  /// continuation inherits that lane's point; its distances count through).
  LaneId lane = 0;
  double s = 0.0;         ///< station of the point on `lane` [m]
  LaneId other = 0;       ///< the path lane (order 1) or primary lane (order 2); for keeping: the lane itself
  double other_s = 0.0;   ///< station of the point on `other` [m]
  double distance = 0.0;  ///< ego's distance to the point along the path (negative behind) [m]
};

/// One cell: a slice of a lane between two stations.
struct AoiCell {
  LaneId lane = 0;          ///< lane the cell lies on
  std::size_t index = 0;    ///< position in AoiLane::cells (walk order)
  double s_begin = 0.0;     ///< lower station on the lane [m]
  double s_end = 0.0;       ///< upper station on the lane [m]
  Ring2 polygon;            ///< Lane::slicePolygon(s_begin, s_end): the cells of a lane tile its pruned range [m]
  Point2 center{0.0, 0.0};  ///< centerline point at the middle station [m]
  /// Distance to the ego along the lanes at the middle station [m]: along the path for path lanes (negative behind
  /// the ego); otherwise along this lane (and the lanes it leads into) to the interaction point plus the ego's
  /// distance to that point.
  double distance = 0.0;
};

/// One lane of the AOI, with its pruned station range and its cells.
struct AoiLane {
  LaneId lane = 0;  ///< the lane (a lanelet id, negated for a two-way lanelet driven backwards)
  int order = 1;    ///< 1: AOI(1), interacts with the path (path lanes included); 2: AOI(2), interacts with AOI(1)
  InteractionType type = InteractionType::Keeping;
  /// Path lanes (order 1) or primary lanes (order 2) this lane interacts with; empty for the path's own lanes.
  std::vector<LaneId> interacts_with;
  /// 0 when this lane itself interacts; otherwise the downstream AOI lane it leads into (upstream continuation of
  /// a merging/crossing/secondary lane, or the rear span of a lane-change neighbour).
  LaneId leads_into = 0;
  InteractionPoint interaction;
  /// Right of way at a merging/crossing interaction, seen from the lane it interacts with (interaction.other, the
  /// ego's path lane for order 1): ThisLane = the path has it (this lane yields), OtherLane = this lane has it,
  /// Equal = all-way stop, Signalized = traffic lights decide, Unknown = no element decides. ChangingOncoming:
  /// OtherLane (the oncoming traffic has it). Other types: Unknown.
  ConflictPriority priority = ConflictPriority::Unknown;
  bool signalized = false;  ///< both are controlled by traffic lights (the signal decides)
  /// Road users the lane is for (Lane::participants): kParticipantVehicle, or the pedestrian / bicycle bits of a
  /// VRU lane.
  uint8_t participants = kParticipantVehicle;
  double s_begin = 0.0;  ///< start of the pruned range on the lane [m]; one contiguous range per lane
  double s_end = 0.0;    ///< end of the pruned range [m]
  /// Distance to the ego at station s is distance_ref + distance_slope * (s - distance_ref_s) [m]: slope +1 for
  /// path and lane-change lanes (increasing downstream), -1 for merging/crossing lanes (increasing upstream).
  double distance_ref_s = 0.0;  ///< reference station of the distance function [m]
  double distance_ref = 0.0;    ///< distance to the ego at distance_ref_s [m]
  int distance_slope = 1;       ///< +1 or -1 (see distance_ref_s)
  double anchor_s = 0.0;        ///< station the cells are cut from (the ego or the interaction point) [m]
  /// Cells ordered by increasing distance: path and lane-change lanes from the rear forwards (the ego is at 0),
  /// merging/crossing lanes from the interaction point upstream (what a planner walks).
  std::vector<AoiCell> cells;

  /// Distance to the ego of station s on this lane [m] (see distance_ref).
  double distanceAt(double s) const { return distance_ref + distance_slope * (s - distance_ref_s); }
};

/// One lane of the pruned intended path.
struct PathPiece {
  LaneId lane = 0;              ///< path lane
  double s_begin = 0.0;         ///< start of the pruned range on the lane [m]
  double s_end = 0.0;           ///< end of the pruned range [m] (== s_begin when the path changes lane at once)
  double distance_begin = 0.0;  ///< distance of s_begin from the ego along the path (negative behind) [m]
  /// Start: the ego lane; Follow: entered at its start; ChangeLeft/Right: entered by a lane change at the station
  /// alongside the previous piece's entry; behind pieces are Follow with `behind` set.
  Transition via = Transition::Follow;
  bool behind = false;  ///< lies entirely behind the ego (predecessors of the ego lane)
};

/// Result of one AOI update.
struct AreaOfInterest {
  AoiStatus status = AoiStatus::Ok;  ///< the most severe condition met (see message for all of them)
  std::string message;               ///< human-readable description of the status (and of any lesser problems)

  Point2 ego_xy{0.0, 0.0};                    ///< ego position used [m]
  double ego_yaw = 0.0;                       ///< [rad]
  double ego_speed = 0.0;                     ///< |speed| used for the time horizon [m/s]
  LaneId ego_lane = 0;                        ///< lane the ego was located on (0 when off the map)
  double ego_s = 0.0;                         ///< ego station on ego_lane [m]
  std::optional<std::size_t> ego_route_step;  ///< route step of ego_lane, when the ego is on the route
  double horizon = 0.0;                       ///< effective horizon ahead [m]
  double path_length_ahead = 0.0;             ///< pruned path length ahead of the ego (< horizon when truncated) [m]

  /// Pruned path, from the rear end to the front end.
  std::vector<PathPiece> path;
  /// AOI lanes, each at most once: the path lanes in path order, the other primary lanes, then the secondary lanes
  /// (both by increasing interaction distance).
  std::vector<AoiLane> lanes;

  /// status == Ok.
  bool ok() const { return status == AoiStatus::Ok; }
  /// nullptr when the lane is not in the AOI.
  const AoiLane* find(LaneId id) const;
  /// Total number of cells over all lanes.
  std::size_t cellCount() const;
};

/// Computes the AOI of the ego (at ego_xy [m], heading ego_yaw [rad], speed ego_speed [m/s]) for the intended path
/// `route`. The ego is located on the route; when it is not, the status says so and the result is a best effort
/// from LaneMap::matchPose (rejoining the route by a lane change or by successors where possible).
/// `ego_lane`: the ego's lane as matched by matchEgoLane / RouteFollower (route lanes first, with hysteresis), used
/// instead of locating the ego here; null: the first route lane containing the ego, then LaneMap::matchPose. The
/// path behind the ego follows the route's previous steps, then Route::passed, then the straightest predecessors.
/// @throws InvalidArgument only for invalid params (see AoiParams::validate).
AreaOfInterest computeAreaOfInterest(const LaneMap& map, const Route& route, const Point2& ego_xy, double ego_yaw,
                                     double ego_speed, const AoiParams& params = {},
                                     const EgoLaneMatch* ego_lane = nullptr);

}  // namespace core
}  // namespace interaction_lane_grid
