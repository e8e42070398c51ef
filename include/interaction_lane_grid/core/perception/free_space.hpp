#pragma once

/// @file
/// Free space of one segmented LiDAR scan, the operational level of the paper (section III-C): an occupancy grid of
/// free F / occupied O / unknown U cells in a window around the ego, the free-space polygon, and the sensor's field
/// of view FOV, so that the hidden space H = U ∩ FOV can be derived from them.
///
/// Method (one ray per angular bin, then one linear pass over the cells):
///  1. Every point is moved to the fixed frame and binned by azimuth around the grid's polar origin (the lattice
///     point nearest the sensor, at most half a cell from it per axis). A bin keeps the nearest in-band obstacle
///     range and the farthest ground range.
///  2. The bin's free range is the nearest obstacle's range; without an obstacle the farthest ground return's
///     range; with neither 0 (nothing seen). Ground returns behind an obstacle do not extend the free range: what
///     is behind an obstacle stays unknown even when a beam passes over it.
///  3. A polar table (bin and range of every cell centre, built once for the grid geometry) turns the cell
///     classification into a lookup: free if min_range <= r < free range of its bin, otherwise unknown. Blocks of
///     16 x 16 cells whose range and bin bounds decide them are written whole, so only the cells along the free
///     border are looked up one by one. Cells holding an in-band obstacle point are then marked occupied.
///  4. Optional clean-up closes speckles of unknown cells inside free areas (morphological closing of the free
///     mask, OpenCV, on the bounding box of the free cells), never behind an obstacle of the cell's own bin (a
///     narrow shadow is hidden space, not a speckle); optional temporal fusion (log-odds with exponential decay)
///     runs on top.
///  5. The free polygon follows the per-bin free ranges (simplified inwards only); the field of view follows the
///     sensor model (below).
///
/// Field of view (docs/field_of_view.md; the same rule as the simulator's ground truth, implemented apart): from the
/// sensor's height H above the local ground (tf's sensor z minus the mean z of the ground returns within 1.5 times
/// the steepest beam's ground hit, else within near_ground_radius_m, else fallback_sensor_height_m; or the ground
/// function at the sensor), the beam elevation table, max_range_m R, min_range_m R0 and
/// min_road_user_height_m h_min (fieldOfViewLimits()):
///  - far limit r_far: the farthest ground hit H / tan(-e) of a downward beam whose slant range is <= R (R if none).
///    Per bin it is raised to the bin's farthest ground return when that lies more than a cell beyond r_far (ground
///    falling away, a crest): the road surface is observed there. Ground that is not reached closer than r_far
///    (rising ground) stays inside the FOV: the terrain occludes it.
///  - near limit r_near = max(R0, (H - h_min) / tan(-e_min)), e_min the steepest downward beam: closer, a road
///    user of height h_min is under every beam (the ego's own body mostly).
///  - near ring rule: between r_near and the steepest beam's ground hit no ground is seen, but a road user taller
///    than h_min would be hit; a bin with any return beyond the ring and no obstacle in it is free through it
///    ("free of road users taller than h_min"). A bin without any return stays unknown (a silent sensor is not
///    evidence of free space).
///  - blind sectors are out of the FOV.
/// FOV = { r_near <= r <= far limit of the bin, bin not blind }. Cells outside it are unknown and free ranges never
/// reach beyond it, so every unknown cell inside it is unknown because something (an obstacle, the terrain)
/// blocks the view: Hidden; outside it: Unknown.
///
/// Along the sweep (update() with the sensor's poses over the sweep, a deskewed cloud): a spinning sensor looks at
/// each azimuth from the pose it has when its beam points there, so the near disc, the near ring's end and the far
/// circle of a bin are those about the sensor at the bin's sweep time (each bin's limits are where its ray from the
/// polar origin leaves the circles about the sensor's offset at that time: the near disc moves ahead of a fast ego),
/// and a yawing ego that turns against the spin leaves a wedge of |yaw change| unswept just before the sweep's
/// first azimuth (out of the FOV; a turn with the spin sweeps a wedge twice: the union counts). The bin's sweep time
/// is linear in the azimuth swept from the first to the last ground return (their directions from the sensor at
/// their own times give the sweep's start, end and spin); docs/field_of_view.md.
///
/// Obstacle height band: a point of the obstacle cloud is an obstacle if its height above the local ground is in
/// [min_obstacle_height_m, max_obstacle_height_m]. The local ground is the mean z of the ground returns of the same
/// bin in the nearest range slice in front of the point (ground_slice_m), or a GroundHeightFn if one is set.
///
/// Units: metres, radians, nanoseconds for stamps. Frames: points in the sensor frame, everything else in the fixed
/// ("map") frame whose z is up; bins are fixed-frame azimuths, blind sectors sensor-frame azimuths.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "interaction_lane_grid/core/common/geometry.hpp"
#include "interaction_lane_grid/core/perception/deskew.hpp"
#include "interaction_lane_grid/core/perception/point_cloud_view.hpp"

namespace interaction_lane_grid {
namespace core {

/// A 2D grid window in the fixed frame, laid out like nav_msgs/OccupancyGrid: info.origin.position =
/// (origin_x_m, origin_y_m, 0) with identity orientation, info.resolution, info.width, info.height, data = cells.
/// Wrap it for OpenCV without a copy as cv::Mat(height, width, CV_8SC1, cells.data()).
struct LocalOccupancyGrid {
  static constexpr std::int8_t kFree = 0;
  static constexpr std::int8_t kOccupied = 100;
  static constexpr std::int8_t kUnknown = -1;

  double origin_x_m = 0.0;         ///< Fixed-frame x of the outer corner of cell (0, 0) [m] (a multiple of resolution).
  double origin_y_m = 0.0;         ///< Fixed-frame y of the outer corner of cell (0, 0) [m] (a multiple of resolution).
  double resolution_m = 0.0;       ///< Cell edge [m].
  std::uint32_t width = 0;         ///< Cells along fixed-frame x (columns).
  std::uint32_t height = 0;        ///< Cells along fixed-frame y (rows).
  std::vector<std::int8_t> cells;  ///< Row-major, index = row * width + column; row 0 is the lowest y.

  std::size_t index(std::uint32_t column, std::uint32_t row) const {
    return static_cast<std::size_t>(row) * width + column;
  }
  std::int8_t at(std::uint32_t column, std::uint32_t row) const { return cells[index(column, row)]; }
  /// Cell holding fixed-frame point (x_m, y_m) [m]; false outside the window.
  bool cellAt(double x_m, double y_m, std::uint32_t* column, std::uint32_t* row) const;
  /// Value of the cell holding (x_m, y_m) [m]; kUnknown outside the window.
  std::int8_t valueAt(double x_m, double y_m) const;
  /// Fixed-frame centre of a cell [m].
  Point2 cellCenter(std::uint32_t column, std::uint32_t row) const {
    return {origin_x_m + (column + 0.5) * resolution_m, origin_y_m + (row + 0.5) * resolution_m};
  }
};

/// A sector of azimuths in the sensor frame (x forward, counter-clockwise), from start_rad counter-clockwise to
/// end_rad; it may cross ±pi (start 2.8, end -2.8 is the 0.68 rad behind the sensor).
struct AzimuthSector {
  double start_rad = 0.0;
  double end_rad = 0.0;
};

/// Parameters of FreeSpaceEstimator. validate() throws InvalidArgument naming the first bad field.
struct FreeSpaceParams {
  // --- grid window (centred on the sensor, snapped to the global cell lattice)
  double window_size_x_m = 200.0;  ///< Window extent along fixed-frame x [m], >= resolution_m.
  double window_size_y_m = 200.0;  ///< Window extent along fixed-frame y [m], >= resolution_m.
  double resolution_m = 0.2;       ///< Cell edge [m], > 0. At most 1e8 cells in all.

  // --- polar bins
  /// Width of an angular bin [rad], in [1e-4, 0.1]; rounded so that 2 pi is a whole number of bins. The default is
  /// the VLP-32C column spacing (0.2 deg): finer bins than the sensor's columns leave empty bins.
  double azimuth_step_rad = 0.2 * 3.14159265358979323846 / 180.0;
  /// A bin without any return between two bins with returns takes the shorter free range of its two neighbours
  /// (bins and sensor columns alias when their spacings are equal). false: such a bin stays unknown.
  bool fill_single_bin_gaps = true;

  // --- obstacle height band, relative to the local ground
  double min_obstacle_height_m = 0.2;  ///< Obstacle points lower above the ground are ignored [m] (kerbs, debris).
  double max_obstacle_height_m = 2.5;  ///< Higher obstacle points are ignored [m] (branches, bridges), > min.
  /// Range slice of the local ground estimate [m], >= max_range_m / 63: an obstacle point's ground is the mean z of
  /// the ground returns of its bin in the nearest non-empty slice at or in front of its range (else the nearest one
  /// behind it; a bin without ground return uses the near-ground fallback below).
  double ground_slice_m = 2.0;
  /// Ground returns closer than this [m] (>= 0) give the fallback ground of bins without any ground return.
  double near_ground_radius_m = 15.0;
  /// Sensor height above the ground [m] (> 0), the last fallback when the scan has no near ground return at all.
  double fallback_sensor_height_m = 1.85;

  // --- field of view (also limits which points are used)
  /// Minimum range [m], >= 0: closer points are ignored and closer cells are outside the FOV (unknown). The FOV's
  /// near limit is the larger of this and the sensor model's r_near.
  double min_range_m = 0.0;
  double max_range_m = 100.0;  ///< Range limit [m], > min_range_m (100 m: VLP-32C); R of the far limit.
  /// Beam elevations of the sensor [rad] (negative: down), any order, each finite in (-pi/2, pi/2), at least one.
  /// Default: the VLP-32C table (LidarSpec::vlp32c()).
  std::vector<double> beam_elevations_rad = vlp32cElevationsRad();
  /// Smallest road user the FOV's near limit must still see [m] (h_min), finite, >= 0.
  double min_road_user_height_m = 0.5;
  std::vector<AzimuthSector> blind_sectors;  ///< Sensor-frame azimuths the sensor cannot see (mount, roof rack).
  double fov_vertex_step_rad = 3.14159265358979323846 / 180.0;  ///< Arc vertex spacing of the FOV ring [rad], > 0.

  // --- clean-up
  /// Side of the square closing kernel [cells]: 0 (off) or odd in [1, 31]. Only unknown cells become free.
  int speckle_kernel_cells = 3;

  // --- free-space polygon
  double free_polygon_tolerance_m = 0.2;  ///< Vertices whose removal moves the border less stay removed [m], >= 0.
  std::size_t free_polygon_max_vertices = 400;  ///< Beyond the tolerance, simplify further down to this, >= 16.

  // --- temporal fusion (off: the paper's characterisation is instantaneous)
  /// grid() becomes the thresholded log-odds: what was seen free stays free for about
  /// fusion_decay_time_s * ln(|log_odds_free| / log_odds_threshold) (0.69 s by default), also outside the current
  /// FOV. The window's moves shift the log-odds by whole cells. Costs ~1.5 ms per frame on the default grid.
  bool temporal_fusion = false;
  double fusion_decay_time_s = 1.0;  ///< Log-odds decay to 0 with this time constant [s], > 0.
  double log_odds_free = -1.0;       ///< Added for a cell seen free [-], < 0.
  double log_odds_occupied = 2.0;    ///< Added for a cell seen occupied [-], > 0.
  double log_odds_limit = 4.0;       ///< Clamp |log-odds| [-], > 0.
  double log_odds_threshold = 0.5;   ///< |log-odds| above this is free / occupied, else unknown [-], in (0, limit).

  void validate() const;

  /// The VLP-32C beam table [rad] (the same as LidarSpec::vlp32c(), kept here so the header needs no sensor model).
  static std::vector<double> vlp32cElevationsRad();
};

/// Field-of-view limits of a sensor over flat local ground (docs/field_of_view.md). Distances are horizontal, from
/// the sensor [m].
struct FieldOfViewLimits {
  double sensor_height_m = 0.0;  ///< H, the input [m].
  double near_m = 0.0;           ///< r_near: closer is out of the FOV [m].
  double ring_end_m = 0.0;       ///< Ground hit of the steepest downward beam, min(.., far_m); near_m when none [m].
  double far_m = 0.0;            ///< r_far: farthest ground hit within range, max_range_m when none [m].
};

/// The rule of FreeSpaceEstimator's field of view: r_far = max_i { H / tan(-e_i) : e_i < 0, hypot(H / tan(-e_i), H)
/// <= max_range_m }, else max_range_m; r_near = max(min_range_m, (H - h_min) / tan(-e_min)) with e_min the steepest
/// downward beam (min_range_m when H <= h_min or there is no downward beam); both capped at max_range_m.
/// A height <= 0 (the sensor at or below the ground estimate) has no ground hit: r_far = max_range_m.
/// @throws InvalidArgument naming the argument: non-finite values, an empty table or an elevation outside
/// (-pi/2, pi/2), max_range_m <= min_range_m, min_range_m or h_min < 0.
FieldOfViewLimits fieldOfViewLimits(const std::vector<double>& elevations_rad, double sensor_height_m,
                                    double max_range_m, double min_range_m, double min_road_user_height_m);

/// Counters of the last update() (diagnostics; also what the tests look at).
struct FreeSpaceStats {
  std::size_t ground_points_used = 0;
  std::size_t obstacle_points_in_band = 0;
  std::size_t obstacle_points_below_band = 0;
  std::size_t obstacle_points_above_band = 0;
  std::size_t points_ignored = 0;  ///< Non-finite, outside [min_range, max_range] or in a blind sector.
  std::size_t bins_with_obstacle = 0;
  std::size_t bins_ground_only = 0;
  std::size_t bins_empty = 0;  ///< Visible bins with no return (after gap filling).
  std::size_t bins_gap_filled = 0;
  std::size_t speckle_cells_filled = 0;
  std::size_t free_polygon_vertices = 0;
  bool fusion_reset = false;        ///< The stamp went backwards: the fused grid was reset.
  FieldOfViewLimits fov;            ///< Limits of this frame (flat ground at the estimated sensor height).
  std::size_t bins_far_raised = 0;  ///< Bins whose far limit was raised to a farther ground return.
  bool sweep_followed = false;      ///< The FOV followed the sweep (poses given, a moving sensor, timed ground).
  std::size_t bins_unswept = 0;     ///< Bins the sweep never pointed at (a yawing ego): out of the FOV.
  double sweep_travel_m = 0.0;      ///< Largest offset of the sensor from its stamp position over the sweep [m].
};

/// Ground height [m] at fixed-frame (x_m, y_m) [m], e.g. from a map; replaces the per-bin ground estimate.
using GroundHeightFn = std::function<double(double x_m, double y_m)>;

/// Closes speckles of unknown cells inside free areas: the free mask is closed with a kernel_cells square, and the
/// unknown cells it covers become free. Occupied cells never change. kernel_cells: 0 or 1 (no-op), or odd <= 31.
/// Allocates scratch masks (FreeSpaceEstimator keeps its own). @throws InvalidArgument on a bad kernel.
void closeUnknownSpeckles(LocalOccupancyGrid& grid, int kernel_cells);

/// Computes free space, occupancy grid and field of view from segmented scans. Construct once (it allocates the
/// grid, the polar table and every scratch buffer, ~10 MB and ~0.1 s for the default grid), then update() per scan
/// without allocating (except OpenCV's small row buffers, once if an obstacle cloud exceeds 131072 points, and a
/// thread's first update: its ~0.3 MB of thread-local scratch for the block pass). Not thread-safe.
class FreeSpaceEstimator {
 public:
  /// @throws InvalidArgument (from params.validate()).
  explicit FreeSpaceEstimator(const FreeSpaceParams& params = FreeSpaceParams());

  /// Ground height used for the obstacle band instead of the per-bin estimate; an empty function restores the
  /// estimate. It is called once per obstacle point.
  void setGroundHeightFunction(GroundHeightFn ground_height);

  /// Processes one scan. @p obstacles and @p ground are the segmented points in the sensor frame (either may be
  /// empty; non-finite points are skipped); @p sensor_in_map maps sensor to fixed frame; @p stamp_ns [ns] is used by
  /// temporal fusion only (a stamp earlier than the previous one resets it).
  /// @p sweep: the sensor's poses in the fixed frame over the sweep (times in s after the stamp, strictly
  /// increasing, as for Deskewer::deskew, covering the ground points' times; e.g. at poseKnotTimes() of the ground
  /// cloud's span), for deskewed clouds whose ground points carry their firing time: the field of view then follows
  /// the sweep (file comment). Empty, a sensor that did not move, or a ground cloud without times: the FOV about
  /// the stamp pose, bit for bit as without it.
  /// @throws InvalidArgument for a non-finite pose or a view with points but no data.
  void update(const PointCloudView& obstacles, const PointCloudView& ground, const Eigen::Isometry3d& sensor_in_map,
              std::int64_t stamp_ns = 0, const std::vector<PoseKnot>& sweep = std::vector<PoseKnot>());

  /// Forgets the fused history (the next update starts afresh). No-op without temporal fusion.
  void reset();

  const FreeSpaceParams& params() const { return params_; }
  /// The grid of the last update (all unknown before the first one).
  const LocalOccupancyGrid& grid() const { return grid_; }
  /// Free-space polygon, fixed frame, counter-clockwise, simple: per bin the free range, as a star around the polar
  /// origin. Simplified inwards only (runs of bins within half the tolerance drawn at their shortest range, then
  /// convex vertices cut while within half the tolerance, or beyond it down to free_polygon_max_vertices), so it
  /// lies inside the per-bin free region and inside fieldOfViewOuter(). It always contains the disc of radius
  /// max(near limit, resolution_m) about the polar origin (the ego, out of the FOV: subtract fieldOfViewHole(); it
  /// keeps the ring simple where nothing is free). Instantaneous even with temporal fusion.
  const Ring2& freeSpacePolygon() const { return free_polygon_; }
  /// The field of view as ONE ring (what the free-space nodelet publishes and the characterizer reads, even-odd
  /// rule): without a near limit it is fieldOfViewOuter(); with one, every visible run of bins is a loop from the
  /// near limit out to its far limits and back along the near circle, the loops joined by zero-width bridges
  /// (chords inside the near disc, each walked once either way), so the near disc and the blind sectors are
  /// outside it. Weakly simple (GEOS calls it invalid): use fieldOfViewOuter() minus fieldOfViewHole() for GEOS.
  const Ring2& fieldOfView() const { return fov_ring_; }
  /// Outer ring of the field of view, fixed frame, counter-clockwise, simple: per run of at most
  /// fov_vertex_step_rad of visible bins, the largest far limit among them (a staircase where the far limit
  /// changes; a circle of r_far on flat ground); blind sectors (quantised to bins) cut down to the radius
  /// max(near limit, resolution_m). Vertices pushed out so the chords circumscribe the arcs (+1e-6 against
  /// rounding): the free polygon is strictly inside. Not clipped to the grid window.
  const Ring2& fieldOfViewOuter() const { return fov_outer_; }
  /// The near disc (radius: the near limit), to subtract from fieldOfViewOuter() (clockwise; empty when the near
  /// limit is 0). With blind sectors the difference is several pieces; fieldOfView() joins them into one ring.
  const Ring2& fieldOfViewHole() const { return fov_hole_; }
  /// True if the fixed-frame point is in the field of view of the last update (exact: range and bin test).
  bool inFieldOfView(const Point2& p) const;
  /// True if the centre of grid cell @p index is in the field of view of the last update.
  bool cellInFieldOfView(std::size_t index) const;
  /// Near limit of the last update [m]: max(min_range_m, r_near), about the sensor.
  double nearLimit() const { return near_limit_; }
  /// Near limit of every bin in the last update, from the polar origin [m]: nearLimit(), or where the bin's ray
  /// leaves the near disc about the sensor at the bin's sweep time (stats().sweep_followed).
  const std::vector<float>& binNearLimit() const { return near_lo_; }
  /// Bins the last update's sweep never pointed at (1) or not (0), indexed like binAzimuth().
  const std::vector<std::uint8_t>& binUnswept() const { return unswept_; }
  /// Far limit of every bin in the last update [m] (0 for blind bins), indexed like binAzimuth().
  const std::vector<float>& binFarLimit() const { return far_limit_; }

  /// Centre of the polar bins, fixed frame [m]: the lattice point nearest the sensor.
  const Point2& polarOrigin() const { return polar_origin_; }
  std::size_t binCount() const { return bins_; }
  /// Fixed-frame azimuth of the centre of bin @p bin [rad].
  double binAzimuth(std::size_t bin) const;
  /// Free range of every bin [m] (0: nothing seen or blind), indexed like binAzimuth().
  const std::vector<float>& binFreeRange() const { return free_range_; }
  const FreeSpaceStats& stats() const { return stats_; }

  /// Range [m] at which the steepest beam (elevation @p lowest_elevation_rad < 0) meets flat ground from a sensor
  /// @p sensor_height_m above it; infinity for a beam at or above the horizon. VLP-32C on the ZOE: ~3.97 m (the end
  /// of the near ring).
  static double groundShadowRadius(double lowest_elevation_rad, double sensor_height_m);

 private:
  /// A square block of cells: bounds of its polar table entries, so that most blocks are classified whole.
  struct PolarBlock {
    std::uint16_t r_min_q = 0, r_max_q = 0;  // quantised range bounds of its cell centres
    std::uint16_t bin_lo = 0;                // first bin (counter-clockwise) of its cells
    std::uint16_t bin_count = 0;             // bins spanned; 0: too many (the block around the origin)
  };

  std::size_t binOf(double azimuth_rad) const;
  struct BinCache;  // bin of consecutive points without an atan per point (free_space.cpp)
  float localGround(std::size_t bin, float range_m, double x_m, double y_m) const;
  void prepareFrame(const Eigen::Isometry3d& sensor_in_map);
  void binGround(const PointCloudView& ground, const Eigen::Isometry3d& sensor_in_map,
                 const std::vector<PoseKnot>& sweep);
  void binObstacles(const PointCloudView& obstacles, const Eigen::Isometry3d& sensor_in_map);
  void finishBins();
  void classifyCells();
  void classifyBlockRow(std::uint32_t block_row);
  void cleanUp();
  void fuse(std::int64_t stamp_ns);
  void shiftLogOdds(long long dx_cells, long long dy_cells);
  void computeLimits(const Eigen::Isometry3d& sensor_in_map, const std::vector<PoseKnot>& sweep);
  bool followSweep(const std::vector<PoseKnot>& sweep, const FieldOfViewLimits& l);
  void buildFieldOfView();
  void buildFreePolygon();
  double removalKey(std::uint32_t v) const;
  void simplifyFreePolygon(std::uint32_t vertices);

  FreeSpaceParams params_;
  GroundHeightFn ground_height_;

  // Geometry fixed at construction.
  std::uint32_t nx_ = 0, ny_ = 0;
  std::size_t bins_ = 0;
  double bin_step_ = 0.0, inv_bin_step_ = 0.0;
  double range_quantum_ = 0.0;        // metres per unit of the quantised polar ranges
  std::vector<std::uint32_t> polar_;  // per cell: bin | quantised range << 16
  std::uint32_t bnx_ = 0, bny_ = 0;   // blocks along x, y
  std::vector<PolarBlock> blocks_;
  std::vector<double> edge_cos_, edge_sin_;  // bin edge e at azimuth -pi + e * bin_step_
  std::size_t slices_ = 0;                   // ground range slices per bin
  double inv_ground_slice_ = 0.0;

  // Per frame.
  LocalOccupancyGrid grid_;
  Point2 polar_origin_ = Point2::Zero();
  long long origin_ix_ = 0, origin_iy_ = 0;  // window origin in cells of the global lattice
  std::vector<std::uint8_t> blind_;
  std::vector<float> obstacle_range_, ground_range_, free_range_;
  std::vector<std::uint16_t> free_hi_q_;
  // Per bin: the closing fills no cell at or beyond this quantised range (the bin's free range when it ends at an
  // obstacle, or was filled from a neighbour that may; else 0xFFFF).
  std::vector<std::uint16_t> fill_limit_q_;
  std::vector<std::uint8_t> shadowed_;
  std::uint16_t free_lo_q_ = 0;       // near limit of the frame, quantised
  std::vector<float> far_limit_;      // per bin: far limit of the frame [m] (0: blind)
  std::vector<std::uint16_t> far_q_;  // the same, quantised
  double near_limit_ = 0.0;           // [m]
  double ring_end_ = 0.0;             // end of the near ring [m]
  // Along the sweep (followSweep): per bin the near limit [m] and quantised, the near ring's end and the far
  // circle from the polar origin [m], and whether the sweep missed the bin; the first, last and quarter-time
  // ground returns (time [s], offset from the polar origin [m]) that place the sweep.
  std::vector<float> near_lo_, ring_end_bin_, far_base_;
  std::vector<std::uint16_t> near_lo_q_;
  std::vector<std::uint8_t> unswept_;
  std::vector<double> center_cos_, center_sin_;  // bin centres
  struct SweepMark {
    double t = 0.0;
    float dx = 0.0f, dy = 0.0f;
  };
  SweepMark first_, last_, quarter_;
  bool sweep_followed_ = false;
  double near_floor_min_ = 0.0;   // smallest per-bin near floor of the frame [m] (blind runs of the rings)
  std::vector<float> slice_sum_;  // per bin and range slice: sum of ground z
  std::vector<std::uint16_t> slice_count_;
  std::vector<std::uint64_t> slice_bits_;  // per bin: bit s set when slice s holds ground returns
  double near_ground_sum_ = 0.0;
  std::size_t near_ground_count_ = 0;
  double fallback_ground_z_ = 0.0;
  double under_radius_ = 0.0;                  // ground returns closer than this give the sensor's height [m]
  double ground_under_sensor_z_ = 0.0;         // their mean z, else fallback_ground_z_
  std::vector<std::uint32_t> occupied_cells_;  // grows to the largest obstacle cloud seen, then stays
  std::size_t occupied_count_ = 0;
  std::vector<std::uint8_t> block_state_;  // per block and frame: all unknown, all free, or mixed
  std::vector<std::uint8_t> mask_a_, mask_b_;

  // Temporal fusion.
  std::vector<float> log_odds_, log_odds_scratch_;
  bool fusion_primed_ = false;
  std::int64_t last_stamp_ns_ = 0;
  long long fused_origin_ix_ = 0, fused_origin_iy_ = 0;

  // Polygons.
  std::vector<std::uint32_t> run_start_;  // free polygon: first bin of each run of similar bins
  std::vector<double> run_radius_;
  std::vector<double> poly_x_, poly_y_, poly_angle_;  // vertices relative to the polar origin
  std::vector<std::uint32_t> poly_prev_, poly_next_;
  std::vector<std::uint32_t> poly_key_;  // float bits of the current removal key; kNoKey when not removable
  std::vector<std::uint8_t> poly_removed_;
  std::vector<std::uint64_t> heap_;  // key bits << 32 | vertex: integer order = key order
  Ring2 free_polygon_, fov_outer_, fov_hole_, fov_ring_;
  std::vector<std::pair<std::size_t, std::size_t>> fov_runs_;  // visible runs of bins (first edge, count)
  std::vector<Point2> fov_anchors_;                            // their loops' first vertices

  FreeSpaceStats stats_;
};

}  // namespace core
}  // namespace interaction_lane_grid
