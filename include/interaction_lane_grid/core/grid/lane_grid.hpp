#pragma once

// The grid characterizer (sections III-C, IV and Table II of the paper): every AOI cell Free, Occupied,
// Protected, Safety, Hidden or Unknown, with the per-lane figures a planner needs at a give-way line.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "interaction_lane_grid/core/aoi/area_of_interest.hpp"
#include "interaction_lane_grid/core/common/geometry.hpp"
#include "interaction_lane_grid/core/grid/earliest_arrival.hpp"
#include "interaction_lane_grid/core/grid/grid_coverage.hpp"
#include "interaction_lane_grid/core/grid/hidden_space.hpp"
#include "interaction_lane_grid/core/map/lane_map.hpp"
#include "interaction_lane_grid/core/perception/objects.hpp"

namespace interaction_lane_grid {
namespace core {

/// Cell states in the paper's precedence, most informative first (values match LaneGridCell.msg). Hidden: unknown
/// in the grid and inside the field of view, i.e. not observed because something occludes it (the free-space stage
/// leaves nothing in its FOV unknown but what is blocked); Unknown: unknown and outside the field of view.
enum class CellState : uint8_t { Free = 0, Occupied = 1, Protected = 2, Safety = 3, Hidden = 4, Unknown = 5 };
const char* toString(CellState s);

/// Where the characterizer reads whether a road user moves (CharacterizerParams::moving_source).
enum class MovingSource : uint8_t { Flag, Speed };

/// A road-user class's own Safety numbers (issue 17): a pedestrian stops within a step, a cyclist brakes softer
/// than a car; a slow walker moves at speeds a car would be called stopped at.
struct ClassSafetyParams {
  double deceleration = -6.0;  ///< of its safety distance d = V^2 / (2|a|) [m/s^2], < 0
  double moving_speed = 0.5;   ///< with MovingSource::Speed: faster than this it is moving [m/s], >= 0
};

struct CharacterizerParams {
  int8_t occupied_threshold = 65;  ///< grid values >= this are occupied evidence (0..100)
  int8_t free_threshold = 25;      ///< grid values in [0, this] are free evidence
  /// A tracked road user's footprint makes a Hidden or Unknown cell Occupied from this fraction of one grid cell's
  /// area under it (occupied_from_objects; default a quarter of one 0.2 m grid cell, 0.01 m^2, the truth's "any").
  double occupied_min_grid_cells = 0.25;
  /// Occupied from the grid's own evidence (issue 15): at least this much of the cell's area [m^2] is occupied grid
  /// cells, in [0, 2]. An area, not a number of grid cells: a few stray returns (the side returns of a truck on the
  /// next lane, a smeared corner) stay below it whatever the grid's resolution, a road user's face in the lane does
  /// not. Less occupied evidence than this (but at least occupied_min_grid_cells grid cells' area) keeps the cell
  /// from being Free: it is Hidden (or Unknown), so that a tracked footprint still fills it and nothing is called
  /// free on a few returns. 0.04 m^2: one whole 0.2 m grid cell (docs/ground_truth.md "The sliver rule" has the
  /// measurements over the shipped scenarios: 0.12 cost up to 10 points of Occupied recall).
  double occupied_min_area = 0.04;
  double free_fraction = 0.9;  ///< Free when the free share of the cell passes this [0..1]
  double deceleration = -6.0;  ///< emergency braking of the safety distance d = V^2 / (2|a|) [m/s^2] (< 0)
  /// What makes a road user moving (a Safety area ahead; its heading from its velocity; not a stopped blocker).
  /// Flag: TrackedObject::moving, as the tracker decides it (speed 2 sigma above zero, with hysteresis) or a
  /// detector declares it; velocity noise on a stopped car then changes nothing. Speed: speed() > moving_speed, a
  /// fallback for detectors that do not set the flag.
  MovingSource moving_source = MovingSource::Flag;
  double moving_speed = 0.5;  ///< with MovingSource::Speed only: objects faster than this are moving [m/s], >= 0
  /// Pedestrians' and two-wheelers' own deceleration and moving speed, in place of `deceleration` and
  /// `moving_speed` above (which vehicles and unknown objects keep): 1.4 m/s walking at -1.5 m/s^2 gives 0.65 m.
  /// Two-wheelers default to the vehicles' numbers: the class holds motorcycles, which brake like cars; a bicycle
  /// brakes at about -3 m/s^2 (7 m/s: 8.2 m), set it where the two-wheelers are bicycles. (With -3 the Karlsruhe
  /// scenario's two-wheeler, tracked 30-70 % too fast, doubled its overshoot: Safety precision 9 % over 109 cells.)
  /// Pedestrians and two-wheelers never block (Protected comes from vehicles only), and their footprint occupies the
  /// cells of every AOI lane it covers (by the occupied evidence threshold), whether or not it moves along one (a
  /// pedestrian crossing a road), Free cells too: a person's few returns leave the ground beside the body seen, and the
  /// grid calls the edge of the footprint free.
  ClassSafetyParams pedestrian{-1.5, 0.3};
  ClassSafetyParams two_wheeler{-6.0, 0.5};
  /// A road user classed a pedestrian but faster than this [m/s] (> 0) gets the two-wheeler's Safety numbers: a
  /// runner tops out about here, a cyclist taken for a pedestrian by its size does not (at 6 m/s the pedestrian's
  /// -1.5 m/s^2 would stretch its Safety area to 12 m ahead).
  double pedestrian_max_speed = 3.0;
  double lane_match_margin = 0.5;   ///< an object's centre may lie this far outside a lane and still be on it [m]
  double lane_match_heading = 0.6;  ///< max heading difference to be on a lane [rad] (stopped: either direction)
  bool protect_with_primary_stopped = false;  ///< stopped objects on AOI(1) lanes also protect upstream cells
  /// Protected (IV-B) needs a blocker that really blocks (docs/ground_truth.md "Protected"): not moving for at least
  /// this long [s], >= 0, as the characterizer sees it per object id over the frames it is given a stamp for.
  double blocker_min_stationary_s = 1.0;
  /// Narrowest gap beside a blocker, within the lane's bounds, through which a road user still passes [m], > 0: a
  /// two-wheeler (0.8 m) with a margin. A blocker protects a lane only where it leaves less on both sides.
  double min_passing_width = 1.0;
  /// Footprint area on a lane's cells from which an object stands on the lane as a blocker [m^2], > 0: a box's noise
  /// or a sliver of a corner (0.01 m^2 counted before) blocks nothing.
  double blocker_min_overlap_area = 0.5;
  /// The blocker hold (issue 16, docs/earliest_arrival.md "Blocker hold"): a lane closed by stopped blockers holds
  /// back the hidden road users behind them only until the chain could have opened a gap of min_passing_width.
  /// A blocker, from standstill, moves every point of its box at most at this acceleration [m/s^2], in (0, 15] ...
  double blocker_max_acceleration_mps2 = 3.0;
  /// ... and may have started this long before the frame without the tracker's moving flag showing it [s], in
  /// [0, 3] (it moves at up to the acceleration times this already) ...
  double blocker_moving_lag_s = 0.3;
  /// ... after at least this start delay [s], in [0, 10] (0: a driver may release the brake at any instant; set more
  /// only where blockers are known to need it) ...
  double blocker_start_delay_s = 0.0;
  /// ... and its true box may be this much smaller than the tracked one on each side [m], in [0, 2] (a gap is then
  /// wider than it looks).
  double blocker_box_margin_m = 0.2;
  /// Hidden or Unknown cells that an AOI road user's footprint covers by at least the occupied evidence threshold
  /// (occupied_min_grid_cells grid cells' area) are Occupied: the tracker knows the car is there where the grid
  /// cannot see (its far side; borders the scan hits only now and then). The fractions stay the grid's.
  bool occupied_from_objects = true;
  /// Only the part of a box its detector vouches for (TrackedObject::seen_length, seen_width, seen_offset; issue 15)
  /// fills unseen cells: a truck's length prior beyond what was seen may be empty road (a parked van under a 10 m
  /// truck prior made the crosswalk ramp behind it Occupied, where a pedestrian came out), and Occupied claims a
  /// static occupant where a road user could be hidden. The seen part is grown by seen_margin [m], in [0, 2], at
  /// each end towards the prior part: the returns at a face's far end fall short of its edge by up to one return
  /// spacing (0.4 m along a side at a 10 deg grazing angle 20 m away). The full box still gives the Safety area (its
  /// front: the farthest the road user may reach, the conservative side), lane matching and Protected (hold16's
  /// rules), and the hidden-space explanation (it explains only cells the grid observed Occupied).
  double seen_margin = 0.5;
  double default_speed_limit = 50.0 / 3.6;  ///< for the worst-case arrival when a lane has none [m/s]
  /// Hidden space tracked in time (issue 16, core/grid/hidden_space.hpp), with the stamped characterize() only: per AOI
  /// lane the stations where an unseen road user may be, kept over frames; it fills GridCell::earliest_arrival and
  /// GridCell::provably_empty. A cell is seen free only when the grid observed it Free and entirely free (its free
  /// share 1, within rounding: any unseen or occupied part could hold a road user's corner).
  bool track_hidden_space = true;
  /// The tracker's parameters (speed_factor, bin_length_m, ...); its default_speed_limit_mps is taken from
  /// default_speed_limit above, whatever it holds.
  HiddenSpaceParams hidden_space;
  /// Tracked road users' earliest arrival and the go / no-go per conflict (issue 16, core/grid/earliest_arrival.hpp;
  /// with track_hidden_space and the stamped characterize() only). Its speed_factor is hidden_space's, whatever it
  /// holds.
  ArrivalParams arrival;
  void validate() const;  ///< @throws InvalidArgument naming the field
};

struct GridCell {
  std::size_t index = 0;
  CellState state = CellState::Unknown;
  CellState base_state = CellState::Unknown;  ///< Free, Occupied, Hidden or Unknown before object reasoning
  /// The grid observed it: Free or Occupied from its own evidence (not from a tracked footprint filling an unseen
  /// cell, nor from Protected or Safety).
  bool observed = false;
  double free = 0.0, occupied = 0.0, hidden = 0.0, unknown = 0.0;  ///< fractions of the cell's area [0..1]
  double s_begin = 0.0, s_end = 0.0, distance = 0.0;               ///< [m]
  int32_t occupying_object = -1;                                   ///< object overlapping an Occupied cell
  int32_t cause_object = -1;  ///< object whose safety area / protection made it Safety / Protected
  /// Earliest time from the frame's stamp at which a road user could be in the cell [s]: min of the hidden space's
  /// (unseen ones) and the tracked ones' prediction (earliest_arrival.hpp); 0 when one may be there already (Occupied,
  /// unseen, or no tracking: unstamped characterize(), track_hidden_space off), +infinity when none can reach it.
  double earliest_arrival = 0.0;
  /// As earliest_arrival, of the road users outside the ego's own stream only (HiddenSpaceTracker::decisionArrival,
  /// egoStream(): its lead vehicles and followers); >= earliest_arrival, +infinity on the stream's own lanes. Go /
  /// no-go is decided on it.
  double decision_arrival = 0.0;
  /// Hidden or Unknown now, yet no road user can have reached it since it was last seen free (state unchanged).
  bool provably_empty = false;
};

struct GridLane {
  LaneId lane = 0;
  int order = 1;
  InteractionType type = InteractionType::Keeping;
  double interaction_distance = 0.0;  ///< [m]
  double speed_limit = 0.0;           ///< [m/s]
  // Summary for AOI(1) lanes (section "Per lane, for the planner").
  /// From the interaction point upstream to the first cell the grid did not observe (GridCell::observed) [m]: what
  /// the sensor saw, whatever the objects tell about the rest.
  double visible_distance = 0.0;
  int first_occupied_index = -1;
  int32_t first_occupied_object = -1;
  double first_occupied_speed = 0.0;     ///< [m/s]
  double first_occupied_distance = 0.0;  ///< from the interaction point [m]
  /// Distance to the first cell left Hidden or Unknown (nothing known of it: not Protected, Safety or Occupied)
  /// over the lane's speed limit [s]; -1 when there is none (merging, crossing and oncoming lanes only).
  double worst_case_arrival = -1.0;
  double length_by_state[6] = {0, 0, 0, 0, 0, 0};  ///< [m], indexed by CellState
  // Go / no-go at the conflict (issue 16, decideConflicts()): give-way AOI(1) lanes that are their own interaction
  // lane, stamped frames with the hidden space tracked; otherwise conflict_evaluated is false.
  bool conflict_evaluated = false;
  /// Earliest time from the stamp at which a road user outside the ego's own stream (GridCell::decision_arrival)
  /// could be in the conflict area [s]; +infinity: never. Go / no-go is decided on it.
  double conflict_arrival = 0.0;
  /// The same for any road user, the ego's lead vehicles included (GridCell::earliest_arrival) [s].
  double conflict_arrival_all = 0.0;
  double conflict_s_begin = 0.0, conflict_s_end = 0.0;  ///< the conflict area on this lane: stations [m]
  double ego_clear_time = 0.0;                          ///< the ego's time to leave the conflict area behind it [s]
  double decision_margin = 0.0;  ///< conflict_arrival - ego_clear_time [s] (+infinity when nothing can come)
  bool go = false;               ///< decision_margin >= ArrivalParams::min_margin_s
  std::vector<GridCell> cells;
};

/// Which objects the characterizer used, and how (for tests and markers).
struct ObjectUse {
  int32_t id = 0;
  LaneId lane = 0;  ///< AOI lane it drives on (0: none, ignored)
  double s = 0.0;   ///< its centre's station on that lane [m]
  bool moving = false;
  double safety_length = 0.0;  ///< [m]
  std::vector<LaneId> blocks;  ///< AOI(1) lanes it stands across (protected area)
};

struct LaneGridResult {
  std::vector<GridLane> lanes;
  std::vector<ObjectUse> objects;
  std::size_t cellCount() const;
  const GridLane* find(LaneId id) const;
};

namespace detail {
/// A lane a chain of blockers closes (markProtected()), for the hidden space's blocker hold (LaneHold).
struct ClosedLane {
  std::size_t lane_index = 0;  ///< in aoi.lanes (and the result's lanes)
  int32_t cause = -1;          ///< the member standing first
  /// The stations of the lane's cells that the chain's members cover (the first cell's begin, the last one's end) [m].
  double s_begin = 0.0, s_end = 0.0;
  /// Least distance any point of a member must move before the chain could leave a gap of min_passing_width [m]
  /// (blockerReleaseDistance()), and the time that takes (blockerReleaseTime()) [s].
  double release_distance_m = 0.0;
  double release_s = 0.0;
  std::vector<OrientedBox2> boxes;  ///< the members' tracked boxes
};

/// Per AOI lane, the boxes of its cells in runs of kChunkCells (a footprint's box skips a run at a time).
struct CellChunks {
  static constexpr std::size_t kChunkCells = 16;
  std::vector<std::vector<Box2>> boxes;  ///< [lane][run]: the box of the run's cell polygons [m]
};

/// Scratch buffers of the coverage step, reused across frames.
struct CoverageBuffers {
  static constexpr std::size_t kBatchCells = 128;  ///< cells of a lane sharing one set of class counts
  /// A lane's cells are planned (LanePlan) once they have stayed the same over this many frames after the one that
  /// brought them: cells that change every frame or every other one (the ego-anchored cells of a moving ego's path
  /// lanes, an AOI updated at half the scan rate) would pay for a plan they use once; they take the integrator. A
  /// grid on another lattice than the frame before's counts as new cells: a window that moves off its lattice in
  /// every frame (a moving ego; the free-space grid's float32 resolution is not the double step its origin snaps
  /// to, so even whole-cell moves leave the lattice by ~1.5e-8 cells) would replan every lane in every frame.
  static constexpr int kPlanAfterFrames = 2;
  CoverageScratch scratch;
  ClassAreaIntegrator integrator;           ///< for cells not planned (yet)
  std::array<int, kBatchCells> in_batch{};  ///< each cell's index in the integrator's batch (-1: not held)
  std::vector<std::size_t> batch_scratch;   ///< stretches of a lane not planned
  std::array<uint8_t, 256> value_class{};   ///< grid value (as uint8) -> 0 free, 1 occupied, 2 unknown
  ClassCountTables tables;                  ///< table 0: in the field of view, 1: out of it (unknown not counted)
  ClassCountScratch counts;                 ///< the prefix counts of the stretch being evaluated
  std::vector<double> fov_xs;               ///< field-of-view row spans, reused across frames
  std::vector<int> fov_start;
  /// One AOI lane's cells planned on the grid's lattice (issue 20): kept across frames while the lane's cell
  /// polygons stay the same bit for bit and the grid stays on the lattice (same resolution, origin moved by whole
  /// grid cells), so a frame costs only the prefix counts and the planned reads.
  struct LanePlan {
    std::vector<Point2> points;      ///< the cells' polygons one after the other, then their centres (the key) ...
    std::vector<std::size_t> sizes;  ///< ... and the polygons' sizes
    double reach = 0.0;              ///< cellReach() of the lane [m]
    std::vector<Box2> chunk_boxes;   ///< CellChunks of the lane
    double resolution = 0.0;         ///< the lattice planned on [m]
    Point2 origin{0.0, 0.0};
    std::vector<std::size_t> batch_begin;  ///< stretch b holds cells [batch_begin[b], batch_begin[b + 1])
    std::vector<ClassAreaPlan> batches;
    std::vector<uint8_t> planned;  ///< per stretch: its plan exists (else the per-grid-cell path)
    int same_frames = 0;           ///< frames since remember() with these cells (and the grid on one lattice)
    double seen_resolution = 0.0;  ///< the lattice of the last frame's grid (0: none yet) [m]
    Point2 seen_origin{0.0, 0.0};
    /// The same cells (polygons and centres, bit for bit) as when remember() last ran.
    bool sameCells(const AoiLane& al) const;
    /// Keeps the cells as the key, their reach and chunk boxes; forgets the plans.
    void remember(const AoiLane& al);
    /// Planned on `grid`'s lattice.
    bool onLattice(const GridView& grid) const;
    /// `grid` on the lattice of the last frame's grid (same resolution, origin whole grid cells away).
    bool onSeenLattice(const GridView& grid) const;
    void replan(const AoiLane& al, const GridView& grid);
    /// The lane's cells in stretches (at most kBatchCells cells, 40 m): stretch b is [out[b], out[b + 1]).
    static void stretches(const AoiLane& al, std::vector<std::size_t>& out);
  };
  std::vector<LanePlan> plans;  ///< per AOI lane, by position
  /// Per AOI lane (by position), what object matching needs to pass over a lane no object centre can be on without
  /// projecting the centre onto it (matchObject): kept while the map lane's bounds and centreline stay the same bit
  /// for bit.
  struct MatchReach {
    std::vector<Point2> key;             ///< the lane's left bound, right bound and centreline points ...
    std::array<std::size_t, 3> sizes{};  ///< ... and how many of each
    double half_width = -1.0;            ///< the largest half width (Lane::boundsAt) anywhere on it [m]; < 0: none
    std::vector<Box2> chunks;            ///< boxes of its centreline, kChunkSegments segments each [m]
    static constexpr std::size_t kChunkSegments = 16;
  };
  std::vector<MatchReach> match;  ///< per AOI lane, by position (refreshed per frame with objects)
  CellChunks chunks;              ///< of the last frame's AOI
  std::vector<double> reach;      ///< cellReach() of the last frame's AOI [m]
  /// Fills value_class from the thresholds.
  void setThresholds(const CharacterizerParams& p);
};
}  // namespace detail

/// Characterizes the AOI's cells from an occupancy grid, the field of view and the road users.
/// Holds scratch buffers: build once, call per frame (not thread-safe).
class LaneGridCharacterizer {
 public:
  explicit LaneGridCharacterizer(const CharacterizerParams& params = {});
  const CharacterizerParams& params() const { return params_; }

  /// `fov`: the field-of-view polygon in the grid's frame, read with the even-odd rule (one ring may hold holes
  /// joined by zero-width bridges, as FreeSpaceEstimator::fieldOfView() publishes the near disc and blind sectors;
  /// empty: everything unknown is out of view). Unknown area inside it is Hidden, outside it Unknown.
  /// @throws InvalidArgument naming the input when the grid (checkGridView), a field-of-view or AOI cell vertex, or
  /// an object is not finite or beyond the limits of core/input_checks.hpp.
  LaneGridResult characterize(const LaneMap& map, const AreaOfInterest& aoi, const GridView& grid, const Ring2& fov,
                              const std::vector<TrackedObject>& objects);
  /// The same for the frame at `stamp_ns` [ns]: the characterizer remembers, per object id, since when it has not
  /// moved (for blocker_min_stationary_s). The history restarts when time runs backwards or jumps forwards by more
  /// than kMaxStampGapNs; an id missing from a frame or moving is forgotten. Without a stamp (the overload above)
  /// every object counts as stopped just now and the history is left alone.
  LaneGridResult characterize(const LaneMap& map, const AreaOfInterest& aoi, const GridView& grid, const Ring2& fov,
                              const std::vector<TrackedObject>& objects, int64_t stamp_ns);
  static constexpr int64_t kMaxStampGapNs = 2'000'000'000;  ///< a longer gap between frames restarts the history
  /// A new map: the hidden-space state restarts on the next stamped frame (call it whenever the map is replaced).
  void mapChanged() { ++map_generation_; }
  /// The hidden-space state after the last stamped frame (HiddenSpaceTracker::lastReset() says why it restarted).
  const HiddenSpaceTracker& hiddenSpace() const { return hidden_; }

 private:
  static void checkInputs(const GridView& grid, const Ring2& fov, const AreaOfInterest& aoi,
                          const std::vector<TrackedObject>& objects);
  LaneGridResult run(const LaneMap& map, const AreaOfInterest& aoi, const GridView& grid, const Ring2& fov,
                     const std::vector<TrackedObject>& objects, const std::vector<double>& stationary_s);
  CharacterizerParams params_;
  detail::CoverageBuffers coverage_;
  std::unordered_map<int32_t, int64_t> still_since_;  // object id -> stamp from which it has not moved [ns]
  std::optional<int64_t> last_stamp_;                 // [ns]
  Ring2 clip_a_, clip_b_;                             // footprint clipping buffers
  HiddenSpaceTracker hidden_;
  std::vector<detail::ClosedLane> closed_;  // this frame's lanes closed by blockers (markProtected)
  uint64_t map_generation_ = 0;
};

}  // namespace core
}  // namespace interaction_lane_grid
