#pragma once

/// @file
/// The steps of LaneGridCharacterizer::characterize(), one function each, in the paper's order (sections III-C,
/// IV): coverage and base state; object matching (and the cells under each footprint); Safety; Protected;
/// precedence; the per-lane summaries. Exposed for their unit tests; LaneGridCharacterizer is the API.

#include <cstdint>
#include <optional>
#include <unordered_map>
#include <vector>

#include "interaction_lane_grid/core/grid/lane_grid.hpp"

namespace interaction_lane_grid {
namespace core {
namespace detail {

/// Per-cell marks of one kind (Safety or Protected) with the object that set each: the first object wins.
struct CellMarks {
  std::vector<std::vector<uint8_t>> flag;
  std::vector<std::vector<int32_t>> by;
  /// One unset mark per cell of `r`.
  void reset(const LaneGridResult& r);
  /// Marks the cells of lane li whose stations overlap (s0, s1) [m], unless already marked.
  void mark(const LaneGridResult& r, std::size_t li, double s0, double s1, int32_t id);
};

/// AOI lane id -> index in aoi.lanes (and LaneGridResult::lanes, which follows it).
using LaneIndex = std::unordered_map<LaneId, std::size_t>;

/// Step 1 (III-C): one GridLane per AOI lane with every cell's class fractions and base state (Free, Occupied,
/// Hidden or Unknown) from the grid and the field of view; state = base state. Fills `lane_index`.
void coverageAndBaseState(const LaneMap& map, const AreaOfInterest& aoi, const GridView& grid, const Ring2& fov,
                          const CharacterizerParams& params, CoverageBuffers& buffers, LaneGridResult& out,
                          LaneIndex& lane_index);

/// An object matched to the AOI lane it drives on.
struct MatchedObject {
  std::size_t lane_index = 0;  ///< index of its lane in aoi.lanes
  double s = 0.0;              ///< its centre's station on that lane [m]
  bool moving = false;         ///< as params.moving_source reads it
  bool vulnerable = false;     ///< a pedestrian or a two-wheeler (isVulnerable): never a blocker
};

/// Pedestrians and two-wheelers (issue 17): their own Safety numbers, never blockers.
bool isVulnerable(ObjectClass c);
/// The Safety numbers of an object's class (CharacterizerParams::pedestrian, two_wheeler, or the vehicles').
ClassSafetyParams safetyParamsOf(ObjectClass c, const CharacterizerParams& params);

/// Whether an object moves, as params.moving_source says (the tracker's flag or its speed above its class's
/// moving speed).
bool isMoving(const TrackedObject& o, const CharacterizerParams& params);

/// Step 2a (IV): the AOI lane an object drives on: centre on the lane (within lane_match_margin), heading along it
/// (lane_match_heading; either way round when it does not move), inside the lane's pruned range; the best score
/// wins. Empty when it is on no AOI lane (it is then ignored). `reach` (prepareMatchReach() of this frame, optional)
/// passes over the lanes whose centreline is farther from the object's centre than their largest half width and
/// the margin, without projecting onto them (the same result).
std::optional<MatchedObject> matchObject(const LaneMap& map, const AreaOfInterest& aoi, const TrackedObject& o,
                                         const CharacterizerParams& params,
                                         const std::vector<CoverageBuffers::MatchReach>* reach = nullptr);
/// One CoverageBuffers::MatchReach per AOI lane of `aoi`, recomputed for a lane whose map lane changed.
void prepareMatchReach(const LaneMap& map, const AreaOfInterest& aoi, std::vector<CoverageBuffers::MatchReach>& reach);

/// Per AOI lane, the farthest any cell's vertex lies from its centre [m] (cells grow with distance).
std::vector<double> cellReach(const AreaOfInterest& aoi);

/// Step 2b: cells under an object's footprint (any lane). An Occupied cell under its box gets the object's id; with
/// occupied_from_objects a Hidden or Unknown cell that the box's SEEN part (TrackedObject::seenBox(seen_margin),
/// CharacterizerParams::seen_margin [m]) covers by at least `occupied_min_area` [m^2] becomes Occupied, and with
/// `over_free` (pedestrians and two-wheelers: the ground beside a person is seen) a Free one too. `chunks` (of this
/// AOI, optional) skips the runs of cells away from the footprint.
void occupyUnderFootprint(const LaneMap& map, const AreaOfInterest& aoi, const TrackedObject& o,
                          const std::vector<double>& cell_reach, double occupied_min_area, bool from_objects,
                          Ring2& clip_a, Ring2& clip_b, LaneGridResult& out, bool over_free = false,
                          const CellChunks* chunks = nullptr, double seen_margin = 0.0);

/// Step 3 (IV-A): the Safety area d = V^2 / (2|a|) ahead of a moving object's front, along its lane and successors
/// (a: its class's deceleration, safetyParamsOf()).
/// @return d [m] (0 when it does not move).
double markSafety(const LaneMap& map, const LaneIndex& lane_index, const TrackedObject& o, const MatchedObject& m,
                  const LaneGridResult& r, const CharacterizerParams& params, CellMarks& safety);

/// Whether a matched object may block at all: a vehicle (not vulnerable), on an AOI(2) lane (or, with
/// protect_with_primary_stopped, any AOI lane), not moving, and stationary for at least blocker_min_stationary_s
/// (`stationary_s` [s]).
bool mayBlock(const MatchedObject& m, double stationary_s, const AreaOfInterest& aoi,
              const CharacterizerParams& params);

/// A road user that may block (mayBlock) and the lane it is on.
struct Blocker {
  const TrackedObject* object = nullptr;
  MatchedObject match;
};

/// The blocker hold (issue 16): the least distance [m] that the points of a stopped blocker's `box` must move before
/// its link to a lane bound (closer than w = min_passing_width) could become a gap of w: w - gap where the box does
/// not cross the bound; where it does, w plus the box's shallower depth on either side of the bound line (it must
/// get back over the line and w beyond, or all the way over it); less `margin` (blocker_box_margin_m: the true box
/// may be smaller), at least 0. markProtected() takes the least over every link of a closing chain (a link between
/// two members needs half of w - gap less the margin: both may move): no gap opens before one link breaks.
/// `bound`: the link's bound, `other_bound`: the lane's other one, `polygon`: the lane's area (the side of a corner).
double blockerBoundRelease(const OrientedBox2& box, const std::vector<Point2>& bound,
                           const std::vector<Point2>& other_bound, const Ring2& polygon, double w, double margin);
/// The earliest time [s] a blocker could have moved `distance_m` [m]: after blocker_start_delay_s, from up to
/// blocker_max_acceleration_mps2 x blocker_moving_lag_s (started unnoticed) at blocker_max_acceleration_mps2.
double blockerReleaseTime(double distance_m, const CharacterizerParams& params);

/// Step 4 (IV-B): the Protected areas (docs/ground_truth.md rule 4). Per AOI(1) lane that is not a path lane and
/// permits no lane change, its members are the blockers not on it that cover at least blocker_min_overlap_area of its
/// cells; the lane is closed when a chain of members, each closer than min_passing_width to the next, runs from one
/// bound to the other (nobody passes, a two-wheeler included: one car across the lane, or two side by side). A
/// closed lane is Protected before the chain's first station (if that lies before the lane's interaction point) and
/// on through the AOI predecessors whose traffic must all go on into the protected lane (no other successor in the
/// AOI, no lane change permitted); the cause is the member standing first. `blocks[k]`: the lanes blocker k closes.
/// `closed` (optional): per closed lane, the chain's stretch and how long it stays closed at least (ClosedLane).
void markProtected(const LaneMap& map, const AreaOfInterest& aoi, const LaneIndex& lane_index,
                   const std::vector<Blocker>& blockers, const std::vector<double>& cell_reach,
                   const CharacterizerParams& params, const LaneGridResult& r, CellMarks& protect, Ring2& clip_a,
                   Ring2& clip_b, std::vector<std::vector<LaneId>>& blocks, std::vector<ClosedLane>* closed = nullptr);

/// Step 5: the final state, Free > Occupied > Protected > Safety > Hidden > Unknown.
void applyPrecedence(const CellMarks& protect, const CellMarks& safety, LaneGridResult& out);

/// Step 6: the per-lane summary for the planner (length by state; for AOI(1) lanes the visible distance from the
/// interaction point, the worst-case arrival, the first Occupied cell).
void summarizeLanes(const AreaOfInterest& aoi, const LaneIndex& lane_index, const std::vector<TrackedObject>& objects,
                    LaneGridResult& out);

/// Step 7 (issue 16, stamped frames only): feeds `tracker` this frame's seen-free stations of every AOI lane (cells
/// whose base state is Free, observed, and entirely free: free share >= 1 - 1e-6) at the AOI's ego position, then
/// fills every cell's earliest_arrival and provably_empty (state Hidden or Unknown and no station of it in the set).
/// Stations without a cell (of AOI lanes, and of the vehicle lanes outside the AOI that overlap one) are probed in
/// `grid`: a slab every grid cell of which is free evidence (0..free_threshold) counts as seen free.
/// AOI lanes not in `map` are left out (their cells keep the defaults: arrival 0, not provably empty).
/// `sealed`: the ego's own stream (egoStream()); the cells' decision_arrival is the tracker's decision view.
/// `objects` (the frame's tracked road users, optional): a cell explained by one of them (LaneObservation::explained)
/// is one the grid observed entirely (no hidden or unknown share), Occupied by its own evidence with the object's
/// id (GridCell::occupying_object), the object matched to the cell's lane (out.objects), and whose share that is not
/// free evidence lies inside the object's box grown by kExplainedBoxMarginM: no unseen road user is there now.
/// `closed` (markProtected()'s): a lane a chain closes is held (LaneObservation::hold, released at
/// ClosedLane::release_s) when no road user can be in the closed stretch ahead of the chain: in every cell over
/// [s_begin, s_end] that is not entirely free, the part neither under a member's box nor on the chain's upstream
/// side (a lattice flooded from upstream through every point farther than `min_passing_width` from a member: no gap
/// under that width lets it through) is no larger than the cell's free share. The stretch is then explained too.
void trackHiddenSpace(const LaneMap& map, const AreaOfInterest& aoi, uint64_t map_generation, int64_t stamp_ns,
                      const GridView& grid, int8_t free_threshold, HiddenSpaceTracker& tracker, LaneGridResult& out,
                      const std::vector<SealedStretch>& sealed = {},
                      const std::vector<TrackedObject>* objects = nullptr,
                      const std::vector<ClosedLane>* closed = nullptr, double min_passing_width = 1.0);
/// How far around a tracked road user's box the occupied evidence of a cell it explains may lie [m] (the grid's
/// raster and the box's fit).
constexpr double kExplainedBoxMarginM = 0.5;

}  // namespace detail
}  // namespace core
}  // namespace interaction_lane_grid
