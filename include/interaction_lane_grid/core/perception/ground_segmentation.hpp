#pragma once

/// @file
/// Ground segmentation of one rotating-LiDAR scan (Velodyne VLP-16 / VLP-32C / HDL-64E, or any unorganised cloud):
/// a label per point (ground / non-ground / invalid) and a piecewise-planar ground model for height-above-ground
/// queries, fast enough to run on every scan inside the perception nodelet.
///
/// Design (in the spirit of Himmelsbach et al. 2010 and Patchwork's concentric zones, written from scratch):
///  1. Gravity: every point is moved to the base frame (x forward, y left, z up, the ground under the car at z = 0)
///     by the given sensor-to-base transform, so a tilted mount is corrected before anything is fitted.
///  2. Polar grid around the sensor's foot: `sectors` equal azimuth sectors times range bins whose length grows with
///     the range (max(min_bin_length_m, bin_growth * r)), so far cells, hit by few sparse rings, still hold points.
///     Points are bucketed per cell with one counting sort (no per-point allocation, buffers reused across scans).
///  3. Vertical structures: each cell is split into small pillars (pillar_subsectors x pillar_length_m); a pillar
///     whose points rise more than pillar_step_m (counting up to pillar_cap_m above its lowest point) holds a wall or
///     vehicle side, and its points from the range of its first raised point on are that structure's foot: excluded
///     from the fit and labelled non-ground. Without this the one ring that hits a wall or a car just above the road
///     is indistinguishable from ground, and the fit climbs onto it.
///  4. Outward propagation, one range bin at a time: each cell starts from a prior plane, the plane of the cell just
///     inside it in the same sector with its radial slope replaced by the slope between the sector's successive
///     ground heights (a near cell holds one ring, which shows its height but not its slope; the first height is
///     measured from the base plane under the car). Candidates are the points in a band around the prior that widens
///     with the distance since the sector last saw ground (slope changes, crests, shadows behind cars). Seeds are the
///     candidates near the lowest few; a plane is fitted to them by least squares, then refitted on its inliers. The
///     fit is a correction of the prior, ridge-regularised so a direction the points do not span keeps the prior.
///  5. A fit is accepted as ground when it has enough inliers and its slope, and its change of slope, are plausible.
///     Then, per range bin, an accepted cell clearly above most of its azimuth neighbours is rejected (a car roof or a
///     truck bed that slipped through), and cells without ground take the mean plane of their accepted neighbours.
///  6. A point is ground when its height above its cell's plane is <= ground_threshold_m and it is no structure's
///     foot (points below the plane, e.g. multipath, count as ground: they are no obstacle). Kerbs (~0.15 m), cambers
///     and sidewalks stay ground.
/// The ring field, when present, is only used for per-ring statistics: the geometry needs x, y, z alone, so
/// unorganised clouds and clouds without ring get the same labels. The time field is not used: the cloud comes
/// deskewed (core/perception/deskew.hpp, in the ground-segmentation nodelet before this).
///
/// Units: metres, radians, seconds. Planes are in the base frame: z = a * x + b * y + c.

#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Geometry>

#include "interaction_lane_grid/core/perception/point_cloud_view.hpp"

namespace interaction_lane_grid {
namespace core {

/// Per-point result, one byte (values chosen to match PointLabel's kNone / kGround).
enum class GroundLabel : std::uint8_t {
  kInvalid = 0,    ///< NaN / inf coordinate, or 3D range outside [min_range_m, max_range_m].
  kGround = 1,     ///< At most ground_threshold_m above the local ground plane.
  kNonGround = 2,  ///< Higher: obstacle, wall, vegetation, overhang.
};

/// Parameters of GroundSegmenter. Defaults: Renault ZOE roof mount with a VLP-32C, urban roads.
struct GroundSegmentationParams {
  // --- Mounting: the sensor-to-base transform used by GroundSegmenter::segment(cloud, labels).
  double sensor_x_m = 1.0;        ///< Sensor forward of base_link (rear axle centre) [m].
  double sensor_y_m = 0.0;        ///< Sensor left of base_link [m].
  double sensor_height_m = 1.85;  ///< Sensor optical centre above the ground [m], > 0.
  double sensor_roll_rad = 0.0;   ///< Mount roll about x [rad], |.| < pi/4.
  double sensor_pitch_rad = 0.0;  ///< Mount pitch about y [rad], |.| < pi/4.
  double sensor_yaw_rad = 0.0;    ///< Mount yaw about z [rad], finite.

  // --- Validity.
  double min_range_m = 1.0;    ///< Returns closer to the sensor (3D range) are invalid [m], >= 0.
  double max_range_m = 120.0;  ///< Returns farther (3D range) are invalid [m], > min_range_m, <= 1000.

  // --- Polar grid.
  int sectors = 180;              ///< Azimuth sectors [-], in [8, 4096] (180: 2 deg).
  double min_bin_length_m = 1.0;  ///< Shortest range bin [m], in [0.1, 50].
  double bin_growth = 0.1;        ///< Bin length = max(min_bin_length_m, bin_growth * inner edge) [-], in [0, 1].

  // --- Ground fit per cell.
  double band_above_m = 0.3;       ///< Candidates are at most this above the prior plane [m], > 0 ...
  double band_below_m = 0.4;       ///< ... and at most this below it [m], > 0 ...
  double band_growth = 0.02;       ///< ... both widened by this times the distance since ground was seen [m/m], >= 0.
  int lowest_points = 3;           ///< Seeds: within seed_band_m of the mean of this many lowest candidates, [1, 16].
  double seed_band_m = 0.15;       ///< [m], > 0.
  double inlier_band_m = 0.1;      ///< Refit on points within this of the seed plane [m], > 0.
  double regularization_m = 0.2;   ///< Ridge length: a cell narrower than this keeps the prior's slope [m], >= 0.
  double max_slope = 0.35;         ///< Steepest ground plane, |grad z| [m/m], > 0 (0.35 ~ 19 deg).
  double max_slope_change = 0.15;  ///< Largest |grad z - prior's grad z| of a fit [m/m], > 0.
  int min_ground_points = 3;       ///< Fewer inliers: no ground in the cell [-], >= 1.
  double neighbour_step_m = 0.3;   ///< A cell this much above its azimuth neighbours is rejected [m], > 0.

  // --- Vertical structures (wall and vehicle feet).
  int pillar_subsectors = 4;      ///< Pillars across one sector [-], in [1, 64] (4: 0.5 deg pillars).
  double pillar_length_m = 0.25;  ///< Radial length of a pillar [m], in [0.05, 10].
  double pillar_step_m = 0.3;     ///< A pillar whose points rise more than this is a vertical structure [m], > 0 ...
  double pillar_cap_m = 2.0;      ///< ... counting points up to this above its lowest (not a tree canopy) [m], > 0.

  // --- Classification.
  double ground_threshold_m = 0.2;  ///< Ground: height above the cell plane <= this [m], > 0.

  /// Throws InvalidArgument naming the first field outside its documented domain.
  void validate() const;

  /// Sensor pose in the base frame from the mounting fields: translation (x, y, height), rotation Rz Ry Rx.
  Eigen::Isometry3d sensorToBase() const;
};

/// How the plane of a cell was obtained.
enum class GroundCellState : std::uint8_t {
  kEmpty = 0,     ///< No points: plane propagated from the inner cell or filled from neighbours.
  kGround = 1,    ///< Plane fitted to this cell's ground points.
  kNoGround = 2,  ///< Points, but none qualified as ground (obstacle only, or rejected): plane propagated / filled.
};

/// Ground plane of one polar cell, base frame: z = a * x + b * y + c.
struct GroundCell {
  float a = 0.0f;  ///< dz/dx [m/m]
  float b = 0.0f;  ///< dz/dy [m/m]
  float c = 0.0f;  ///< [m]
  GroundCellState state = GroundCellState::kEmpty;
  double height(double x_m, double y_m) const { return a * x_m + b * y_m + c; }
};

/// Counts and timing of the last segment() call.
struct GroundSegmentationStats {
  std::size_t points = 0;        ///< Input points.
  std::size_t non_finite = 0;    ///< Invalid: a NaN / inf coordinate.
  std::size_t out_of_range = 0;  ///< Invalid: 3D range outside [min_range_m, max_range_m].
  std::size_t ground = 0;
  std::size_t non_ground = 0;
  std::size_t cells_ground = 0;     ///< Cells with a fitted ground plane.
  std::size_t cells_no_ground = 0;  ///< Cells with points but no ground.
  double time_ms = 0.0;             ///< Wall time of segment() [ms].
  /// Ground points per ring (index = ring value); empty when the cloud has no ring field.
  std::vector<std::uint32_t> ground_per_ring;

  std::size_t invalid() const { return non_finite + out_of_range; }
  /// Ground points over all input points (invalid ones included).
  double groundFraction() const { return points == 0 ? 0.0 : static_cast<double>(ground) / points; }
};

/// Ground segmenter. Construct once (per nodelet), call segment() per scan: every buffer is kept and reused, so after
/// the largest scan has been seen a call allocates nothing. Not thread-safe (one instance per thread).
class GroundSegmenter {
 public:
  /// Throws InvalidArgument (via params.validate()).
  explicit GroundSegmenter(const GroundSegmentationParams& params = GroundSegmentationParams());

  /// Replaces the parameters and rebuilds the grid (allocates). Throws InvalidArgument; on throw nothing changes.
  void setParams(const GroundSegmentationParams& params);
  const GroundSegmentationParams& params() const { return params_; }

  /// Segments @p cloud (sensor frame) with the mounting of params(). See the other overload.
  const GroundSegmentationStats& segment(const PointCloudView& cloud, std::vector<std::uint8_t>& labels);

  /// Segments @p cloud, given in the sensor frame, with @p sensor_to_base (p_base = sensor_to_base * p_sensor; base z
  /// up, the ground under the car at z = 0). @p labels is resized to cloud.count and filled with GroundLabel values.
  /// The ground model (cells(), heightAboveGround()) is replaced. An empty cloud gives empty labels.
  /// Throws InvalidArgument when cloud.data is null with count > 0, the stride is < 12 bytes, a field offset does not
  /// fit in the stride, or the transform is not finite; labels and the model are then left unchanged.
  const GroundSegmentationStats& segment(const PointCloudView& cloud, const Eigen::Isometry3d& sensor_to_base,
                                         std::vector<std::uint8_t>& labels);

  /// Statistics of the last segment() call.
  const GroundSegmentationStats& stats() const { return stats_; }

  /// Height [m] of base-frame point (x, y, z) [m] above the ground model of the last scan (before any scan: above
  /// z = 0). Points beyond the grid use its outermost cell in their sector; under the car, the innermost.
  double heightAboveGround(double x_m, double y_m, double z_m) const { return z_m - groundHeight(x_m, y_m); }

  /// Ground height [m] (base frame) at base-frame (x, y) [m]; see heightAboveGround().
  double groundHeight(double x_m, double y_m) const;

  /// Index into cells() of the cell holding base-frame (x, y) [m] (clamped to the grid as in heightAboveGround()).
  std::size_t cellIndex(double x_m, double y_m) const;

  /// Per-cell planes of the last scan, index = range_bin * sectors + sector. Sector s spans azimuths
  /// [-pi + s * 2 pi / sectors, -pi + (s + 1) * 2 pi / sectors) around the sensor's foot (base frame).
  const std::vector<GroundCell>& cells() const { return cells_; }
  /// Range bin edges [m] (horizontal distance from the sensor's foot): bin k is [edges[k], edges[k + 1]).
  const std::vector<double>& rangeEdges() const { return range_edges_; }
  std::size_t rangeBins() const { return range_edges_.size() - 1; }
  std::size_t sectors() const { return static_cast<std::size_t>(params_.sectors); }

 private:
  struct Moments;

  void buildGrid();
  std::size_t cellOf(float dx, float dy) const;
  void markVerticalStructures(std::size_t cell);
  void fitRangeBin(std::size_t bin);
  void updateSector(std::size_t sector, float r_mid, const GroundCell& plane);
  void classifyRangeBin(std::size_t bin, std::uint8_t* labels);
  bool fitCell(std::size_t cell, const GroundCell& prior, double gap_m, GroundCell* out);

  GroundSegmentationParams params_;
  GroundSegmentationStats stats_;
  bool avx2_ = false;  ///< This scan takes the AVX2 paths (the CPU has AVX2, ILG_GROUND_SEGMENTATION_NO_AVX2 unset).

  // Grid geometry.
  std::vector<double> range_edges_;
  std::vector<std::uint16_t> range_lut_;    ///< Range bin per lut step of horizontal range.
  std::vector<std::uint64_t> range_steps_;  ///< The same with the bin's inner edge and last pillar row (AVX2 binning).
  float lut_inv_step_ = 0.0f;
  std::vector<float> bin_inner_;                ///< Inner edge of each range bin [m] (float copy for the point loop).
  std::vector<std::uint16_t> bin_pillar_rows_;  ///< Radial pillars per cell of each range bin.
  std::vector<float> bin_rows_last_;            ///< The same less one, as float (the last row's index).
  float pillar_inv_length_ = 0.0f;
  float sector_scale_ = 0.0f;                   ///< sectors / (2 pi)
  std::vector<float> sector_cos_, sector_sin_;  ///< Unit vector of each sector's centre azimuth.
  float origin_x_ = 0.0f, origin_y_ = 0.0f;     ///< Sensor foot in the base frame (grid centre) [m].

  // Ground model.
  std::vector<GroundCell> cells_;
  std::vector<GroundCell> bin_scratch_;  ///< One range bin of fitted planes, before the neighbour check.
  std::vector<std::uint8_t> bin_flags_;  ///< One range bin: rejected by the neighbour check.
  std::vector<float> support_range_;     ///< Per sector: range where ground was last seen [m] ...
  std::vector<float> sector_height_;     ///< ... its height there (base frame) [m] ...
  std::vector<float> sector_slope_;      ///< ... and the smoothed ground slope along the sector [m/m].

  /// A valid point in the base frame with its pillar inside its cell (16 bytes: one copy in the sort).
  struct BinnedPoint {
    float x, y, z;         ///< Base frame [m].
    std::uint16_t pillar;  ///< Pillar index inside the cell.
    std::uint8_t foot;     ///< 1: part of a vertical structure.
    std::uint8_t pad;
  };
  static_assert(sizeof(BinnedPoint) == 16 && offsetof(BinnedPoint, pillar) == 12,
                "the binning pass stores a BinnedPoint as four floats, the pillar in the fourth's low 16 bits");

  // Per-point scratch, indexed by input point (size >= the largest cloud seen).
  std::vector<std::uint32_t> point_cell_;
  std::vector<BinnedPoint> points_;
  std::vector<std::uint16_t> point_ring_;
  // The same points bucketed by cell (counting sort).
  std::vector<std::uint32_t> cell_begin_;   ///< cells + 1 entries.
  std::vector<std::uint32_t> cell_cursor_;  ///< Write position per cell during the sort.
  std::vector<std::uint32_t> sorted_index_;
  std::vector<BinnedPoint> sorted_;
  // Per-pillar scratch of one cell: lowest point, face (nearest raised point's squared range) and the rising ones.
  std::vector<float> pillar_min_, pillar_front_;
  std::vector<std::uint16_t> raised_pillars_;
  std::vector<std::uint32_t> ring_hist_;  ///< Ground points per ring, four interleaved copies.
  // Per-cell scratch: residuals of one cell's points to the prior.
  std::vector<float> du_, dv_, dd_;
};

}  // namespace core
}  // namespace interaction_lane_grid
