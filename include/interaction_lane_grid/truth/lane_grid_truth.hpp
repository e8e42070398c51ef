#pragma once

/// @file
/// Simulation-only ground truth of the interacting lane grid (library interaction_lane_grid_truth; the core and the
/// nodelets never link it). It shares no code with the characterizer (core/lane_grid.cpp, core/grid_coverage.cpp):
/// its inputs are the AOI cells it is asked to judge (polygons, ids, stations), the lane map's geometry and graph,
/// the true world of the scan and the sensor's specification; every rule below is coded here, in exact 2D geometry
/// (GEOS), with no raster.
///
/// Field of view (docs/ground_truth.md, the rule agreed for issue 14 §2), from the sensor at s (2D, scan start),
/// height H over the ground under it, beam elevations e_i, range R, minimum range R0, h_min:
///   r_far  = max_i { H / tan(-e_i) : e_i < 0, hypot(H / tan(-e_i), H) <= R }   (R if there is no such beam)
///   r_near = max(R0, (H - h_min) / tan(-e_min))                                   (R0 if H <= h_min)
///   FOV    = { p : r_near <= |p - s| <= r_far, azimuth not in a blind sector }.
/// Visibility of the road surface: V = FOV minus the ground shadow of every occluder. An occluder is every world box
/// and prism whose vertical extent, measured from the ground at its footprint, overlaps the blocking band
/// [occluder_min_top, H): it reaches at least `occluder_min_top` above the ground (kerbs do not hide a road user) and
/// starts below the sensor (an overhang above the sensor cannot cut a downward ray). Its ground shadow is its
/// footprint plus, for every edge (a, b) of its outline (so the middle of a long wall shadows what lies behind it, not
/// only its ends), the ground the face over that edge hides: the rays over the face's bottom and top meet the ground at
/// the edge scaled about s by H / (H - bottom) and H / (H - top) (a homothety, exact for a planar ground with heights
/// measured from it); a face as high as the sensor or higher hides everything behind it out beyond the field of view.
/// So a 1.5 m car 10 m away hides the road from 10 to 52.9 m behind it (H = 1.85 m), not to the horizon.
/// Sweep (TruthSensor::sweep given; docs/ground_truth.md, 2026-12-18): the FOV and V above are built per azimuth
/// sector of the revolution from the sensor pose at the sector's middle time (road users' boxes moved to it); their
/// union is kept as disjoint per-sector pieces whose areas are summed per cell (never a GEOS union, which loses area
/// on wedges that share their boundary rays: docs/ground_truth.md "Pieces, not a union"); the ideal observer below
/// judges each outline point from the sector whose beam sweeps over it. Footprints (Occupied, safety areas, blockers)
/// stay at the scan start, the grid's stamp.
///
/// Ideal observer: a road user is KNOWN when at least `min_visible_outline` metres of the part of its outline that
/// faces the sensor are hit by a beam: for a point x of that outline at horizontal distance d, some beam e has its
/// height H + d tan(e) within the road user's vertical extent, a slant range d / cos(e) in [R0, R], x is not in a
/// blind sector, and the 3D ray from the sensor to that point crosses no other occluder's prism (exact segment-prism
/// test: the ray sees over a lower car). The outline is sampled every 5 cm; beams are not discretised in azimuth (an
/// ideal sensor). Only known road users have an effect: their footprints are Occupied (the whole box: an ideal tracker
/// knows it), they have a safety area, they can be Protected blockers. An unseen road user leaves its cells Hidden or
/// Unknown (its footprint is in shadow). Static obstacles only hide.
/// Ground heights: the sensor's height H is over the ground under it; the beams' heights at a target assume that
/// ground (flat within the scan, as the field-of-view rule says); occluders' and targets' extents are measured from
/// the ground at their own footprint centre.
///
/// Cell rules, per AOI cell of area A, with O = area under the footprints of known road users, F = area of V not
/// under them, Hd = the rest inside the FOV, U = the rest outside it (F + O + Hd + U = A):
///   base Occupied  when O >= occupied_min_area (and O > 0);
///   else base Free when F >= free_fraction * A;
///   else Hidden    when Hd >= U, otherwise Unknown.
/// Objects (paper section IV), for known road users only:
///   - lane: a road user drives on AOI lane L when its centre lies in one of L's cells grown by lane_match_margin and
///     its heading (of the velocity when moving, of the box otherwise, either way round when stopped) is within
///     lane_match_heading of the lane's direction at that cell; among several, the smallest heading difference.
///   - Safety (IV-A): a road user faster than moving_speed has a safety distance d = V^2 / (2 |deceleration|) ahead of
///     its front (the station of its front-centre point on its lane), along its lane and on through the lane's
///     successors (pedestrians and two-wheelers: their own moving speed and deceleration). Cells of AOI lanes whose
///     station interval overlaps that stretch are in S.
///   - Protected (IV-B, corrected in issue 16; docs/ground_truth.md rule 4): a vehicle (never a pedestrian or a
///     two-wheeler) on an AOI(2) lane (with
///     protect_with_primary_stopped, any AOI lane) blocks another AOI(1) lane L, not a path lane (Keeping), when it
///     has stood still (speed <= moving_speed) for blocker_min_stationary_s over the frames seen, its footprint
///     covers at least blocker_min_overlap_area of L's cells, it closes L alone or with others like it (a chain of
///     them, each closer than min_passing_width to the next, from one of L's bounds to the other: exact GEOS
///     distances of footprints and bound polylines), L permits no lane change,
///     and it stands before L's interaction point (when that lies on L). P: L's cells ending at or before the
///     lowest station it covers, then, transitively, the AOI predecessors of a lane in P none of whose other
///     successors is an AOI lane and which permit no lane change.
///   - Final state: Free and Occupied stay; otherwise Protected if in P, else Safety if in S, else the base Hidden or
///     Unknown (the paper: the properties only refine the unknown).

#include <cstdint>
#include <memory>
#include <unordered_map>
#include <utility>
#include <vector>

#include "interaction_lane_grid/core/aoi/area_of_interest.hpp"
#include "interaction_lane_grid/core/common/geometry.hpp"
#include "interaction_lane_grid/core/map/lane_map.hpp"
#include "interaction_lane_grid/core/perception/objects.hpp"
#include "interaction_lane_grid/core/sim/lidar_world.hpp"

namespace interaction_lane_grid {
namespace truth {

using core::LaneId;
using core::Point2;
using core::Ring2;

/// The sensor at one scan, as the simulator knows it.
struct TruthSensor {
  Point2 position{0.0, 0.0};           ///< 2D position at the scan start, map frame [m]
  double yaw = 0.0;                    ///< heading of the sensor's x axis, map frame [rad] (for blind sectors)
  double height = 1.85;                ///< above the ground under it [m], > 0
  std::vector<double> elevations_rad;  ///< beam elevations [rad], negative = down; at least one
  double max_range = 100.0;            ///< R [m], > min_range
  double min_range = 0.0;              ///< R0 [m], >= 0
  /// Azimuth intervals [from, to] the sensor does not see, counter-clockwise from `from` to `to`, in the sensor
  /// frame [rad] (empty: none).
  std::vector<std::pair<double, double>> blind_sectors;

  /// The sweep (docs/ground_truth.md, addition of 2026-12-18): with at least two poses the observer follows the
  /// spinning sensor instead of standing at `position`: the revolution is split into TruthParams::sweep_sectors
  /// azimuth sectors of equal duration, each seen from the sensor pose at its middle time. Empty: a sensor that does
  /// not move during the sweep (the observer at `position`, `yaw`).
  struct Pose {
    double t_s = 0.0;           ///< after the scan start [s], ascending, covering [0, sweep_period_s]
    Point2 position{0.0, 0.0};  ///< 2D, map frame [m]
    double yaw = 0.0;           ///< heading of the sensor's x axis [rad]
  };
  std::vector<Pose> sweep;          ///< sensor poses during the sweep (interpolated linearly between them)
  double sweep_period_s = 0.1;      ///< one revolution [s], > 0 (LidarSpec::sweepPeriod())
  double start_azimuth_rad = M_PI;  ///< sensor-frame azimuth of the first beam column [rad] (LidarSpec)
  bool clockwise = true;            ///< the head spins clockwise seen from above (azimuth decreases) (LidarSpec)
};

/// Numbers of the rules (the same values as the stack's parameters may be passed in; the code is separate).
struct TruthParams {
  double min_road_user_height = 0.5;  ///< h_min of the near limit [m], >= 0
  double min_visible_outline = 0.5;   ///< unshadowed outline length in view for a road user to be known [m], > 0
  double occluder_min_top = 0.3;      ///< an obstacle lower than this above the ground does not hide [m], >= 0
  double occupied_min_area = 0.01;    ///< Occupied from this footprint area in a cell [m^2], >= 0
  double free_fraction = 0.9;         ///< Free from this visible share of the cell, (0, 1]
  double deceleration = -6.0;         ///< safety distance d = V^2 / (2 |a|) [m/s^2], < 0
  double moving_speed = 0.5;          ///< road users faster than this have a safety area [m/s], >= 0
  /// Pedestrians' and two-wheelers' own deceleration [m/s^2] (< 0) and moving speed [m/s] (>= 0) for their safety
  /// area (the stack's CharacterizerParams::pedestrian / two_wheeler numbers). They never block (Protected comes
  /// from vehicles only).
  double pedestrian_deceleration = -1.5;
  double pedestrian_moving_speed = 0.3;
  double two_wheeler_deceleration = -6.0;
  double two_wheeler_moving_speed = 0.5;
  double lane_match_margin = 0.5;             ///< a centre this close to a lane's cells is on it [m], >= 0
  double lane_match_heading = 0.6;            ///< max heading difference to be on a lane [rad], (0, pi]
  bool protect_with_primary_stopped = false;  ///< stopped road users on AOI(1) lanes also block
  double blocker_min_stationary_s = 1.0;      ///< a blocker has stood still this long [s], >= 0
  double min_passing_width = 1.0;             ///< a gap this wide beside a blocker lets a road user pass [m], > 0
  double blocker_min_overlap_area = 0.5;      ///< a blocker covers this much of the lane's cells [m^2], > 0
  double arc_step = 0.25 * M_PI / 180.0;      ///< angular step of the FOV's circles and the shadows' far arcs [rad]
  /// Azimuth sectors of a sweep (TruthSensor::sweep), each seen from the pose at its middle time, in [4, 3600]. A
  /// point is judged from a pose at most v T / (2 N) from the true firing pose: 1.4 cm at 20 m/s, 10 Hz, N = 72.
  int sweep_sectors = 72;
  /// @throws core::InvalidArgument naming the field.
  void validate() const;
};

enum class TruthState : uint8_t { Free = 0, Occupied = 1, Protected = 2, Safety = 3, Hidden = 4, Unknown = 5 };
const char* toString(TruthState s);

struct TruthCell {
  std::size_t index = 0;
  double s_begin = 0.0, s_end = 0.0, distance = 0.0;                   ///< as the AOI cell [m]
  double area = 0.0;                                                   ///< [m^2]
  double free = 0.0, occupied = 0.0, hidden = 0.0, out_of_view = 0.0;  ///< fractions of the area [0..1]
  TruthState base = TruthState::Unknown;                               ///< Free, Occupied, Hidden or Unknown
  TruthState state = TruthState::Unknown;
  int32_t occupying_object = -1;  ///< known road user covering most of an Occupied cell
  int32_t cause_object = -1;      ///< road user whose safety area / blocking made it Safety / Protected
};

struct TruthLane {
  LaneId lane = 0;
  int order = 1;
  core::InteractionType type = core::InteractionType::Keeping;
  std::vector<TruthCell> cells;
};

/// What the ideal observer made of one road user.
struct TruthObject {
  int32_t id = 0;
  double visible_outline = 0.0;  ///< [m]
  bool known = false;
  LaneId lane = 0;  ///< AOI lane it drives on (0: none)
  bool moving = false;
  double safety_length = 0.0;  ///< [m]
  std::vector<LaneId> blocks;  ///< AOI(1) lanes it protects
};

struct TruthGrid {
  double r_near = 0.0, r_far = 0.0;  ///< the field of view's limits [m]
  std::vector<TruthLane> lanes;      ///< in the AOI's lane order
  std::vector<TruthObject> objects;  ///< in the input's order
  const TruthLane* find(LaneId id) const;
};

/// Far limit r_far of the field of view [m] (see the file comment). @throws core::InvalidArgument on bad input.
double farLimit(const std::vector<double>& elevations_rad, double height, double max_range);
/// Near limit r_near of the field of view [m]. @throws core::InvalidArgument on bad input.
double nearLimit(const std::vector<double>& elevations_rad, double height, double min_range,
                 double min_road_user_height);

/// The truth of one scan. Holds a GEOS context: build once, call per frame (not thread-safe).
class LaneGridTruth {
 public:
  /// @throws core::InvalidArgument naming the bad parameter.
  explicit LaneGridTruth(const TruthParams& params = {});
  ~LaneGridTruth();
  LaneGridTruth(const LaneGridTruth&) = delete;
  LaneGridTruth& operator=(const LaneGridTruth&) = delete;

  /// @param road_users  the true road users at the scan start; their footprints must be among the world's boxes
  ///                    (matched by object id; a pedestrian or a cyclist may be several boxes with its id, none of
  ///                    which hides it) to hide anything, as the simulator builds it.
  /// @throws core::InvalidArgument on a bad sensor (no beam, height <= 0, ranges), a non-finite cell vertex or road
  ///         user; core::GeometryError when GEOS fails.
  TruthGrid compute(const core::LaneMap& map, const core::AreaOfInterest& aoi, const TruthSensor& sensor,
                    const core::LidarWorld& world, const std::vector<core::TrackedObject>& road_users);
  /// The scan at `stamp_ns` [ns] of a sequence: how long each road user (by id) has stood still counts over the
  /// frames given (the history restarts when time runs back or jumps by more than kMaxGapNs). Without a stamp
  /// (above) every road user standing still has just stopped.
  TruthGrid compute(const core::LaneMap& map, const core::AreaOfInterest& aoi, const TruthSensor& sensor,
                    const core::LidarWorld& world, const std::vector<core::TrackedObject>& road_users,
                    int64_t stamp_ns);
  static constexpr int64_t kMaxGapNs = 2'000'000'000;  ///< [ns]

  /// Area [m^2] of the visible region V of the last compute() inside the ring (for tests and pictures).
  double visibleArea(const Ring2& ring) const;
  /// Area [m^2] of the field of view of the last compute() inside the ring.
  double fieldOfViewArea(const Ring2& ring) const;

 private:
  struct Impl;
  TruthGrid computeFrame(const core::LaneMap& map, const core::AreaOfInterest& aoi, const TruthSensor& sensor,
                         const core::LidarWorld& world, const std::vector<core::TrackedObject>& road_users,
                         const std::unordered_map<int32_t, int64_t>& still_since, int64_t now_ns);
  TruthParams params_;
  std::unique_ptr<Impl> impl_;
  std::unordered_map<int32_t, int64_t> still_since_;  // road user id -> stamp since which it stands still [ns]
  bool have_last_ = false;
  int64_t last_ns_ = 0;
};

}  // namespace truth
}  // namespace interaction_lane_grid
