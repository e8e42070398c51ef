#pragma once

// Earliest arrival of tracked road users along the lanes, and the ego's go / no-go per conflict (issue 16).
//
// A tracked road user is predicted at constant velocity with a bound on its acceleration: from its speed v0 it
// speeds up at most at `max_acceleration_mps2` up to v_cap = max(v0, the fastest lane's limit x speed_factor); a
// stopped one may start at once at the bound. It drives downstream along its lane and through every successor, may
// change into any same-direction neighbour at any time (lane-change permissions are not trusted), is on both lanes
// where two lanes overlap (crossing, merging, diverging), and may use the whole of an oncoming lane it may overtake
// into or the reverse of a two-way lanelet. Distances are shortest along these moves; the time to cover a distance
// grows with it, so the shortest distance gives the earliest arrival. Every choice errs on the early side.
//
// The cells' published earliest arrival is the minimum of this and the hidden space's (core/grid/hidden_space.hpp):
// the hidden-space set still holds the cells under a tracked road user (the grid's occupied evidence may hold more
// than the tracked box), so the tracked prediction can make an arrival earlier (a road user faster than the hidden
// space's v_max, a lane change), never later.

#include <cstdint>
#include <limits>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "interaction_lane_grid/core/aoi/area_of_interest.hpp"
#include "interaction_lane_grid/core/grid/hidden_space.hpp"
#include "interaction_lane_grid/core/map/lane_map.hpp"

namespace interaction_lane_grid {
namespace core {

struct LaneGridResult;
struct TrackedObject;

struct ArrivalParams {
  /// A tracked road user speeds up at most this much [m/s^2], in (0, 15]: 3 covers a brisk start of a car.
  double max_acceleration_mps2 = 3.0;
  /// It drives at most max(its speed, the fastest AOI lane's limit x this), in [1, 3] (as HiddenSpaceParams).
  double speed_factor = 1.6;
  /// The true road user may reach this far beyond the tracked box, ahead and behind [m], in [0, 10] (box and
  /// position error, the object's age).
  double position_margin_m = 1.0;
  /// Go / no-go per AOI(1) conflict: the ego speeds up from its current speed at this comfortable acceleration
  /// [m/s^2], in (0, 5] ...
  double ego_acceleration_mps2 = 1.5;
  /// ... up to this speed [m/s], in (0, 40] (through a junction) ...
  double ego_max_speed_mps = 8.33;
  /// ... until its rear (this far behind its reference point, base_link) has left the conflict area [m], in [0, 20].
  double ego_rear_overhang_m = 1.0;
  /// The conflict area reaches this far past the interaction point along the ego's path where the map has no
  /// overlap of the two lanes [m], in [0, 50].
  double conflict_half_length_m = 2.0;
  /// Go needs the earliest arrival at the conflict to come at least this long after the ego has cleared it [s],
  /// in [0, 10].
  double min_margin_s = 0.5;
  /// @throws InvalidArgument naming the first field out of its range.
  void validate() const;
};

/// Time [s] for a road user at speed `v0` [m/s] speeding up at `accel` [m/s^2] (> 0) up to `v_cap` (>= v0) to
/// cover `distance` [m]: 0 for a distance <= 0; +infinity when it cannot move (v_cap 0).
double timeToCover(double distance, double v0, double accel, double v_cap);

/// Shortest distances along lanes from one road user (the moves of the file comment), over a set of lanes.
class LaneReach {
 public:
  /// From a road user on `lane` whose rear is at station `s_rear` and front at `s_front` [m] (s_rear <= s_front),
  /// over the lanes in `lanes` (it must hold `lane`). Lanes outside it are not entered.
  /// `sealed` (optional): the ego's own stream; from an entry there it does not stand on the other lane of a merge
  /// or a crossing (the decision view: it drives on ahead of the ego, HiddenSpaceTracker::decisionArrival()).
  /// @throws InvalidArgument when `lane` is not in `map` or not in `lanes`, or a station is not finite.
  /// `slabs` (optional): where both lanes of an overlap are tracked by it, the road user stands on the other lane
  /// only over the sub-stretch its bins' slabs overlap (HiddenSpaceTracker::overlapSlabs(), as the hidden space
  /// couples), from when its front reaches each bin; otherwise (and without it) on the whole other stretch at once.
  void compute(const LaneMap& map, const std::unordered_set<LaneId>& lanes, LaneId lane, double s_rear, double s_front,
               const std::vector<SealedStretch>* sealed = nullptr, const HiddenSpaceTracker* slabs = nullptr);
  /// Distance its front must drive to be in [s0, s1] of `lane` [m]: 0 when it is there now (its box overlaps),
  /// +infinity when it cannot get there through the lanes.
  double distanceTo(LaneId lane, double s0, double s1) const;
  /// Whether it can get onto `lane` at all.
  bool reaches(LaneId lane) const { return entries_.count(lane) != 0; }

 private:
  // The road user is on [lo, hi) of a lane, its front at station `front` reached after `d` metres (lo <= front).
  // A crossing's stretch (terminal): it stands on it while it crosses, and drives on along its own lane only.
  struct Entry {
    double lo, front, d;
    double hi = std::numeric_limits<double>::infinity();
    bool terminal = false;
  };
  std::unordered_map<LaneId, std::vector<Entry>> entries_;
};

/// The ego's own stream (SealedStretch): the ego lane whole (whoever is on it is ahead of the ego, beside it, passing
/// in its stream, or behind it: a follower reaches a conflict ahead after the ego, or passes it and is ahead), and
/// every path lane after it that it drives in its direction (a lane entered by a lane change from the station where
/// the path enters it: traffic behind the entry is not the ego's). Lanes driven against their direction (overtaking:
/// a transition driven against, or an AOI lane typed ChangingOncoming) are not in it; nothing is when the ego lane is
/// not on the path.
std::vector<SealedStretch> egoStream(const AreaOfInterest& aoi);

/// Step 8 of the characterizer (issue 16, stamped frames): every cell's earliest_arrival becomes the minimum of the
/// hidden space's (already in it) and every matched tracked road user's (out.objects says on which lane and station
/// each stands); cells with an arrival of 0 are left as they are. The same for decision_arrival, with the tracked road
/// users' reach through the ego's own stream `sealed` as the decision view has it (LaneReach::compute's `sealed`).
/// `slabs`: the characterizer's hidden-space tracker, for the overlaps' sub-stretches (LaneReach::compute()).
void trackedArrivals(const LaneMap& map, const std::vector<TrackedObject>& objects, const ArrivalParams& params,
                     double default_speed_limit_mps, LaneGridResult& out, const std::vector<SealedStretch>& sealed = {},
                     const HiddenSpaceTracker* slabs = nullptr);

/// The ego's time to clear `distance_m` [m] from its current speed `speed_mps` (params: acceleration, top speed) [s].
double egoClearTime(double distance_m, double speed_mps, const ArrivalParams& params);

/// Step 9: per AOI(1) lane that gives way (merging, crossing, oncoming) and is its own interaction lane: the earliest
/// arrival at the conflict area (the cells of the lane over the map's overlap with the path lane, or within
/// conflict_half_length_m of the interaction point) of the road users outside the ego's own stream (the cells'
/// decision_arrival), and of any road user (earliest_arrival), the ego's time to clear the conflict and go / no-go
/// with the margin (GridLane::conflict_*).
void decideConflicts(const LaneMap& map, const AreaOfInterest& aoi, const ArrivalParams& params, LaneGridResult& out);

}  // namespace core
}  // namespace interaction_lane_grid
