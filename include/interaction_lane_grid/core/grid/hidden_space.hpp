#pragma once

// Hidden space tracked in time (issue 16): per lane, the stations where a road user that nobody has seen could be
// now, and the earliest time one could reach any station. Lane-level reachability, conservative by construction:
// - a hypothetical road user moves only downstream along lanes (through every successor), at most at v_max = the
//   lane's speed limit times a factor, from the moment it is anywhere (no acceleration bound is used: assuming it
//   already drives at v_max only makes arrivals earlier); it may also stop, so the set never shrinks by itself;
// - it may change into a same-direction neighbour at any time, instantly (lane-change permissions are not trusted);
//   a lane with a same-direction neighbour that is not tracked may take one in anywhere, at any time (it is in the
//   set whole, but for what is seen free now);
// - a lane that wrong-way traffic may use (the reverse of a two-way lanelet, an oncoming neighbour from which a change
//   is permitted: overtaking) is in the set whole, but for what is seen free now (the model drives downstream only);
// - a road user on a lane whose area overlaps another's (a conflict: crossing, merging, diverging) is on both, over
//   the sub-stretch where they overlap: a bin of one lane's overlap stretch may hold one where the other lane's set
//   meets the stations that the bin's slab overlaps (overlapStations(); an untracked other lane: the whole stretch,
//   always); such a road user does not couple straight back into the lane it came from (it is the same one);
// - it may enter a tracked lane wherever that lane's start is not fed only by tracked lanes (a predecessor outside
//   the tracked set, or none: the map's edge), and it may be anywhere on a lane or a stretch that has just become
//   tracked (its history is unknown);
// - only stations seen free in the current frame leave the set;
// - a lane closed by stopped blockers (LaneHold, the characterizer's Protected chain) lets nobody from upstream of
//   the chain pass it before the chain could have opened a gap (the hold's release): the set upstream grows no further
//   than the chain's far end, and fronts from upstream pass it at the release at the earliest.
// The set is kept exactly, as station ranges (growth by v_max * dt does not accumulate rounding from frame to
// frame); arrival times are computed over bins of `bin_length_m` from the ranges' exact ends, and a lane change is
// placed up to a metre early, so arrivals err only on the early (safe) side.

#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "interaction_lane_grid/core/common/geometry.hpp"
#include "interaction_lane_grid/core/map/lane_map.hpp"

namespace interaction_lane_grid {
namespace core {

struct HiddenSpaceParams {
  double bin_length_m = 0.5;  ///< station resolution of the set [m], in [0.05, 5]
  /// v_max = speed limit x this, in [1, 3]: 1.6 covers 80 km/h in a 50 km/h street (a shipped scenario has 79 km/h)
  double speed_factor = 1.6;
  double default_speed_limit_mps = 16.7;  ///< for lanes without a limit [m/s], in (0, 70]
  /// Unseen road users on a VRU lane (Lane::vru(), issue 17) move at their own worst case, not at the map's limit (a
  /// crosswalk's lanelet carries the street's): pedestrians (walkways, crosswalks) at pedestrian_speed_mps [m/s], in
  /// (0, 15] (a jogger, the AOI's jogger_speed_mps), bicycles at cyclist_speed_mps [m/s], in (0, 25] (the AOI's);
  /// speed_factor does not apply to them (they are worst cases already).
  double pedestrian_speed_mps = 3.0;
  double cyclist_speed_mps = 7.0;
  double max_frame_gap_s = 1.0;  ///< a longer gap between frames (or time going back) resets [s], in (0, 60]
  double max_ego_jump_m = 15.0;  ///< the ego moving farther between frames (a teleport) resets [m], in (0, 1000]
  /// The observations of a frame span this long after its stamp [s], in [0, 1] (a LiDAR sweep: 0.1 s): a range seen
  /// free loses v_max times this at its downstream end (a road user there at the stamp may have left it before
  /// that part was swept).
  double scan_duration_s = 0.1;
  /// A range seen free loses this much at both ends [m], in [0, 10]: points placed with the sweep-start pose are off
  /// by the ego's motion over the sweep (about 1.4 m at 50 km/h) and by the cell raster.
  double free_margin_m = 1.5;
  /// Stations of a tracked lane that have no grid cell (an AOI lane beyond its pruned stretch, a lane the AOI left
  /// out that overlaps an AOI lane) are probed directly in the occupancy grid this far beyond the gridded stretch
  /// (or upstream of the overlap) [m], in [0, 500]; 0 = off (they stay in the set for ever). Only stations that are
  /// in the set, or within the trims of it, are probed.
  double probe_length_m = 150.0;
  /// @throws InvalidArgument naming the first parameter out of its range.
  void validate() const;
};

/// Worst-case speed of a road user on @p lane [m/s] for arrival times: a VRU lane's own (the faster of its
/// participants': pedestrian_speed_mps, cyclist_speed_mps), else the lane's speed limit (default_speed_limit_mps
/// without one). The hidden-space tracker multiplies a vehicle lane's by speed_factor.
double worstCaseSpeedMps(const Lane& lane, const HiddenSpaceParams& params);

/// A station range on a lane [m], begin <= end.
struct StationInterval {
  double begin = 0.0;
  double end = 0.0;
};

/// A stretch of a lane closed by stopped blockers (the characterizer's Protected chain, markProtected()): nobody drives
/// along the lane from upstream of `s_begin` past `s_end` before `release_s` from the frame's stamp (the earliest time
/// the chain could have opened a gap; docs/earliest_arrival.md "Blocker hold"). Nothing may be in the stretch ahead of
/// the chain (give the stretch as LaneObservation::explained too: a hold takes nothing out of the set itself). Over
/// frames (HiddenSpaceTracker::update): while the same blocker (`id`) closes the lane again at the next frame and the
/// release was at least that frame's gap, what the set holds upstream of the chain grows no further than `s_end` (of
/// either frame), and what the stretch took out of the set is not put back (the blockers are still there). Held are
/// the road users known to be upstream of the chain: of the set, what ends before `s_begin` (or up to free_margin_m
/// past it: what the stretch's near trim leaves; the blockers' place has the same pose error), and what is in the
/// stretch once it was out of the set and only held growth came in since; in the arrival search, fronts along the lane
/// before it. What comes into the stretch sideways or through an overlap is not held.
struct LaneHold {
  int32_t id = 0;          ///< the blocker (tracked object id)
  double s_begin = 0.0;    ///< [m]
  double s_end = 0.0;      ///< [m], > s_begin
  double release_s = 0.0;  ///< [s], finite, >= 0
};

/// What one frame saw of one tracked lane.
struct LaneObservation {
  LaneId lane = 0;
  /// Station ranges seen free of road users in this frame (any order, may overlap); a bin leaves the hidden-space
  /// set only when a range covers it entirely.
  std::vector<StationInterval> seen_free;
  /// Station ranges without a grid cell that the tracker may probe (HiddenSpaceTracker::update's probe_free): a
  /// probed slab found entirely free counts as seen free.
  std::vector<StationInterval> probe;
  /// Station ranges explained by a tracked road user (its cells observed entirely, nothing unseen in them, the
  /// occupied evidence under its box): no unseen road user is there now (the tracked prediction covers the one that
  /// is). They leave the set like seen-free ranges, with them as one stretch (the trims apply at its far ends only),
  /// and what they took out of the set is put back at the next frame before it grows (the road user may be lost
  /// from tracking; a tracked road user's cells that were not in the set, where it drove into stretches seen free,
  /// are not put in).
  std::vector<StationInterval> explained;
  /// The stretch a stopped blocker closes (LaneHold), if any.
  std::optional<LaneHold> hold;
};

/// The ego's own stream on one lane (HiddenSpaceTracker::update's `sealed`): stations [from, the lane's end] of the
/// ego lane or a path lane ahead (egoStream()). Whoever is there is a lead vehicle of the ego's, which the planner
/// follows, or a follower. The decision view (decisionArrival()) does not count it where it stands on another lane
/// through a merge or a crossing with the path (it drives on along the path ahead of the ego), but keeps it
/// wherever it may leave the path (a successor or a diverging lane off the path, a lane change).
struct SealedStretch {
  LaneId lane = 0;
  double from = 0.0;  ///< [m]
};

/// The stations of `c.other` that the slab [s0, s1] of `lane` overlaps (c is one of `lane`'s conflicts) [m]: the
/// projections onto the other lane's centerline of the vertices of the slab cut with the other lane's polygon,
/// widened by 0.1 m at both ends (a curved centerline); nullopt when the slab does not touch the other lane.
/// @throws InvalidArgument when a lane is not in `map` or [s0, s1] is not a finite range of positive length.
std::optional<StationInterval> overlapStations(const LaneMap& map, LaneId lane, const Conflict& c, double s0,
                                               double s1);

/// Says whether the slab [s0, s1] of a lane is entirely seen free in this frame (the occupancy grid's evidence).
using ProbeFree = std::function<bool(LaneId lane, double s0, double s1)>;

/// Per-lane reachable set of unseen road users, kept over frames. Not thread-safe; one per characterizer.
class HiddenSpaceTracker {
 public:
  explicit HiddenSpaceTracker(const HiddenSpaceParams& params = {});

  /// One frame at `stamp_ns` (int64 ns): the set grows for the time since the last frame, then loses what
  /// `observed` saw free. The tracked lanes are those of `observed` (a lane absent from it is not tracked this
  /// frame, and its state is dropped). `map_generation` changes whenever the map does (a new map resets).
  /// @throws InvalidArgument when a lane is not in `map`, appears twice, or a range is not finite, or a hold is
  /// not a finite stretch of positive length with a finite release >= 0.
  /// `probe_free` (optional) tests the stations of LaneObservation::probe that the set holds (or that border it).
  /// A seen-free stretch loses free_margin_m at its upstream end and free_margin_m + v_max x scan_duration_s at its
  /// downstream end; where it runs on seen free into every successor (predecessor), the loss is taken at the far end
  /// of the joined stretch instead.
  /// `sealed`: the ego's own stream this frame (SealedStretch), for the decision view only; stretches of untracked
  /// lanes are ignored.
  void update(const LaneMap& map, uint64_t map_generation, int64_t stamp_ns, const Point2& ego_xy,
              const std::vector<LaneObservation>& observed, const ProbeFree& probe_free = {},
              const std::vector<SealedStretch>& sealed = {});

  /// Forgets everything: the next update starts from "anything unseen may be occupied".
  void reset();
  /// Why the last update started afresh ("first frame", "time went back 0.3 s", ...); empty when it continued.
  const std::string& lastReset() const { return last_reset_; }

  bool tracked(LaneId lane) const { return lanes_.count(lane) != 0; }
  /// The set on `lane` as sorted disjoint station ranges [m] (empty when the lane is not tracked).
  std::vector<StationInterval> reachable(LaneId lane) const;
  /// True when no unseen road user can be anywhere in [s0, s1] of `lane` now (the lane is tracked and no bin
  /// overlapping the range is in the set). False for an untracked lane.
  bool provablyEmpty(LaneId lane, double s0, double s1) const;
  /// Earliest time from now [s] at which an unseen road user could be in [s0, s1] of `lane`: 0 when it may be
  /// there already (or the lane is not tracked), +infinity when none can ever reach it through tracked lanes.
  double earliestArrival(LaneId lane, double s0, double s1) const;
  /// The decision view (go / no-go): earliestArrival() without the ego's lead vehicles. Kept over frames as the set
  /// is, with one difference: a road user in a sealed stretch (SealedStretch) does not stand on the other lane of a
  /// merge or a crossing there (nor does the crossing's or merge's stretch of the other lane take its arrival); it
  /// still leaves the path wherever the lanes let it. Never earlier than earliestArrival(); +infinity inside a
  /// sealed stretch (the ego follows what is there).
  double decisionArrival(LaneId lane, double s0, double s1) const;

  const HiddenSpaceParams& params() const { return params_; }

  /// An overlap per bin of a lane's stretch (from bin first_bin on): the part of the bin in the stretch [m], and the
  /// other lane's stations its slab overlaps (overlapStations(); begin > end: none) [m].
  struct OverlapSlabs {
    int first_bin = 0;
    std::vector<StationInterval> here, there;
  };
  /// The per-bin geometry of conflict `ci` of `lane` (map.relations(lane).conflicts[ci]) as the last update() coupled
  /// it (computed once per map for every pair of tracked lanes), for LaneReach; nullptr when the last update() was
  /// not on `map` or did not track both lanes.
  const OverlapSlabs* overlapSlabs(const LaneMap& map, LaneId lane, std::size_t ci) const {
    if (slabs_map_ != &map || slabs_generation_ != map_generation_) return nullptr;
    auto it = slabs_.find({lane, ci});
    return it == slabs_.end() ? nullptr : &it->second;
  }

 private:
  struct LaneState {
    LaneId id = 0;
    double length = 0.0;
    double vmax = 0.0;                       // [m/s]
    std::vector<StationInterval> set;        // sorted, disjoint, each of positive length
    std::vector<double> arrival;             // per bin: earliest arrival from the current set [s]
    std::vector<StationInterval> explained;  // last frame's explained ranges (put back before growing)
    std::vector<StationInterval> coupled;    // crossing occupancy now (not a source of growth)
    // The decision view (decisionArrival()): the same, without the lead vehicles on merges and crossings.
    std::vector<StationInterval> set_d, explained_d, coupled_d;
    std::vector<double> arrival_d;
    double sealed_from = std::numeric_limits<double>::infinity();  // this frame's sealed stretch [m]
    std::optional<LaneHold> hold;  // this frame's (LaneHold), kept for the next frame's growth
    // This frame's growth is held (a hold that continues from the last frame): ranges ending at or before
    // held_from grow no further than held_to [m] (+infinity: not held).
    double held_begin = std::numeric_limits<double>::infinity();  // the held stretch's start (either frame's) [m]
    double held_from = -std::numeric_limits<double>::infinity();
    double held_to = std::numeric_limits<double>::infinity();
    // What the set holds of the hold's stretch can only be road users from upstream of it (the stretch was out of
    // the set, and since then only held growth from upstream came in): they are held too.
    bool zone_upstream = false;
    bool zone_added = false;  // this frame's growth brought something else into the stretch (sideways, overlaps)
  };
  // Which of the two kept sets an operation works on: the published one (every unseen road user) or the decision
  // view's (what is in a sealed stretch does not couple through merges and crossings).
  struct View {
    std::vector<StationInterval> LaneState::*set;
    std::vector<StationInterval> LaneState::*coupled;
    std::vector<double> LaneState::*arrival;
    bool decision;
  };
  static const View kAll;
  static const View kDecision;
  // Whether `view`'s set of `l` reaches into [a, b], what lies in l's sealed stretch left out when `no_sealed`.
  bool meets(const View& view, const LaneState& l, double a, double b, bool no_sealed) const;
  // This frame's seen-free (and explained) stretches per lane, sorted and merged, before the trims.
  // `near`: ranges to probe beyond those around the set (the neighbouring lanes' trims reach into them).
  std::vector<StationInterval> accounted(const LaneObservation& o, const LaneState& l,
                                         const std::vector<StationInterval>& near, const ProbeFree& probe_free) const;
  // Free length joined to a lane's start downstream (its first stretch from station 0, on into every successor), and
  // to its end upstream, up to `need` [m].
  double freeDownstream(const LaneMap& map, LaneId lane, double need, int depth) const;
  double freeUpstream(const LaneMap& map, LaneId lane, double need, int depth) const;
  std::unordered_map<LaneId, std::vector<StationInterval>> free_;
  int bins(double length) const;
  int binOf(double s, const LaneState& l) const;
  // Lanes whose start takes road users from outside the tracked set (a predecessor not tracked, or none).
  bool openStart(const LaneMap& map, LaneId lane) const;
  // Lanes a road user may enter anywhere at any time, from outside the model (see the file comment).
  bool openEverywhere(const LaneMap& map, LaneId lane) const;
  // Conflict stretches: per tracked lane, (its range, the other lane, the other lane's range) of every overlap.
  struct Overlap {
    StationInterval here;
    LaneId other = 0;
    StationInterval there;
    bool crossing = false;                // a Crossing conflict: occupancy only (see coupleCrossings())
    bool merging = false;                 // a Merging conflict (both lanes lead into the same lane)
    const OverlapSlabs* slabs = nullptr;  // when both lanes are tracked
  };
  std::vector<Overlap> overlaps(const LaneMap& map, LaneId lane) const;
  // The per-bin geometry of conflict `ci` of `lane` (computed once per map: slabs_).
  const OverlapSlabs& slabs(const LaneMap& map, LaneId lane, std::size_t ci, const Overlap& o) const;
  mutable std::map<std::pair<LaneId, std::size_t>, OverlapSlabs> slabs_;
  uint64_t slabs_generation_ = ~uint64_t{0};
  const LaneMap* slabs_map_ = nullptr;
  // Adds every lane's overlap stretches that the other lane's set may reach (or that an untracked lane overlaps).
  void coupleOverlaps(const LaneMap& map, const View& view);
  // Crossings couple occupancy only: a road user of the other lane on its stretch of a crossing stands on this
  // lane's stretch too, but drives on along its own lane, not along this one (road users follow the lane graph).
  // Recomputes every lane's `coupled` from the other lanes' sets.
  void coupleCrossings(const LaneMap& map, const View& view);
  // The set after dt [s] of driving: along lanes into successors, in at open starts, across to neighbours.
  void grow(const LaneMap& map, double dt, const View& view);
  // Earliest arrival of every tracked bin from the current set and the open lane starts (multi-source Dijkstra).
  void computeArrivals(const LaneMap& map, const View& view);
  double arrivalIn(const View& view, LaneId lane, double s0, double s1) const;
  bool emptyIn(const View& view, LaneId lane, double s0, double s1) const;

  // computeArrivals()'s lateral moves (boundary k of lane i to a boundary of neighbour to_lane), cached while the
  // map (generation and object) and the tracked lanes (sorted ids) stay the same.
  struct Lateral {
    std::size_t to_lane;
    std::vector<std::size_t> to_boundary;  // per boundary of this lane
  };
  std::vector<std::vector<Lateral>> lateral_;
  std::vector<LaneId> lateral_ids_;
  uint64_t lateral_generation_ = ~uint64_t{0};
  const LaneMap* lateral_map_ = nullptr;

  HiddenSpaceParams params_;
  std::unordered_map<LaneId, LaneState> lanes_;
  std::optional<int64_t> last_stamp_ns_;
  Point2 last_ego_{0.0, 0.0};
  uint64_t map_generation_ = 0;
  std::string last_reset_;
};

}  // namespace core
}  // namespace interaction_lane_grid
