#pragma once

/// @file
/// Road-user detection from the non-ground points of one LiDAR scan (ground removal happens upstream):
///  1. each point is moved to the fixed frame with the sensor pose at the scan's stamp (the cloud comes deskewed to
///     that pose: core/perception/deskew.hpp, done once upstream for every consumer) and kept if it lies in a height
///     band above the base_link ground plane (flat-ground assumption);
///  2. 2D Euclidean clustering: connected components (8-neighbours) of the occupied cells of a grid;
///  3. an L-shape box fit per cluster: a search over headings maximising the closeness criterion of Zhang et al.,
///     "Efficient L-Shape Fitting for Vehicle Detection Using Laser Scanners", IV 2017;
///  4. class from size (and, for a two-wheeler seen side-on, its height profile); pieces of one vehicle that the grid
///     split (sparse roof rows, occlusion) are merged back; people the grid joined are parted (vru_split);
///     clusters too large for a road user, or standing under a tall structure, are reported as static;
///  5. the box grown to its class's size away from the sensor when only part of the object was seen.
///
/// Frames: points arrive in the sensor frame; boxes leave in the fixed frame (odom or map) given by the sweep pose.
/// Units: metres, radians, seconds.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "interaction_lane_grid/core/common/geometry.hpp"
#include "interaction_lane_grid/core/perception/objects.hpp"
#include "interaction_lane_grid/core/perception/point_cloud_view.hpp"

namespace interaction_lane_grid {
namespace core {

/// Parameters of Clusterer. Defaults suit a VLP-32C on a car roof in urban traffic.
struct ClusteringParams {
  double cell_size = 0.25;   ///< grid cell edge [m], > 0; occupied cells touching (8-neighbours) form one cluster
  double min_height = 0.2;   ///< lowest kept point above the base_link ground plane [m] (drops ground remnants)
  double max_height = 2.5;   ///< highest kept point above it [m], > min_height (drops branches, bridges, signs)
  double max_range = 100.0;  ///< horizontal range from the sensor beyond which points are dropped [m], > cell_size
  /// Ego footprint in base_link [m]: points with ego_min_x <= x <= ego_max_x and |y| <= ego_half_width are the ego's
  /// own body (mirrors, roof rack) and are dropped. Set ego_half_width = 0 to keep everything.
  double ego_min_x = -0.8;
  double ego_max_x = 3.5;
  double ego_half_width = 1.0;
  /// Structure check: a cluster with points between structure_min_height and structure_max_height above the ground
  /// plane over at least structure_cell_fraction of its cells stands below something taller than any vehicle (a
  /// facade, a wall cut into pieces by the shadows of cars): it is static. Overhanging branches above a car can trip
  /// it; set reject_structures = false where trees overhang lanes below structure_max_height.
  bool reject_structures = true;
  double structure_min_height = 4.2;     ///< [m], > max_height (above every vehicle: EU trucks are <= 4 m)
  double structure_max_height = 6.0;     ///< [m], > structure_min_height
  double structure_cell_fraction = 0.5;  ///< in (0, 1]
  std::size_t min_points = 4;            ///< smaller clusters are noise and dropped, >= 1
  std::size_t max_points = 30000;        ///< larger clusters are static structure (not a road user), >= min_points
  double min_extent = 0.15;              ///< clusters whose longer box side is shorter are dropped as noise [m], >= 0
  double max_length = 20.0;  ///< longer box side above which a cluster is static (wall, hedge) [m], > min_extent
  double max_width = 3.5;    ///< shorter box side above which a cluster is static (building, parked row) [m], > 0
  /// L-shape heading search: a grid over [0, 90 deg) with coarse_heading_step [rad], in (0, pi/4], then refinements
  /// around the best heading at max(fine, coarse / 4) and at fine_heading_step [rad], in (0, coarse].
  double coarse_heading_step = 5.0 * M_PI / 180.0;
  double fine_heading_step = 0.25 * M_PI / 180.0;
  std::size_t fit_max_points = 160;  ///< the heading search uses at most this many points per cluster, >= 8
  /// Zhang's d0: floor of a point's distance to its edge [m], > 0. About twice the range noise, so that the noise of
  /// a single visible side does not pick the heading (0.01, the paper's value, tilts end-on cars by 2 deg).
  double closeness_min_distance = 0.05;
  /// Pedestrians and cyclists beside a pole, a bin or one another (issue 17): the grid joins points up to two cells
  /// apart (0.5 m), so a compact cluster, at most vru_split_max_extent [m] (> 0) on either map axis, is
  /// clustered again on a finer grid of cell max(vru_split_cell, vru_split_cell_per_m * its range) [m] (> 0,
  /// >= 0): points closer than one fine cell on both axes stay together, pieces further apart than 2 sqrt(2) fine
  /// cells part (a 0.3 m gap up to ~13 m, 0.5 m up to ~23 m with the defaults; the fine cell follows the azimuth
  /// spacing of the returns, about two 0.2 deg steps, so one person is not cut). Pieces of at least min_points
  /// become clusters of their own when two or more of them have points spanning at least vru_split_min_height [m]
  /// (>= 0) in height (people, poles, posts; a vehicle's fragments, a roof row behind its rear, a bumper, are not
  /// both that tall and stay one cluster) and the gap between the two largest of them is seen (no other cluster's
  /// cell on the line of sight to it: a car's rear cut in two by the shadow of the car in front stays whole); the
  /// structure check then looks at each piece's own cells. Beyond the
  /// range where the fine cell reaches cell_size nothing is split. People shoulder to shoulder (0.5 m apart, no
  /// gap the fine grid parts) are then cut between their heads: a person-high piece (no point within
  /// kPedestrianBandTopMargin of max_height) with a face 0.75 to 2.6 m long and at most 0.8 m deep is cut where its
  /// height profile along the face (the highest point per bin of the fine cell) dips 0.12 m or more between two
  /// peaks at least 1.2 m high (heads); a dip with no point at all is cut only when it is seen (gapSeen: a shadow
  /// cutting a car's face is no gap). vru_split = false: off (both).
  bool vru_split = true;
  double vru_split_max_extent = 2.5;
  double vru_split_cell = 0.1;
  double vru_split_cell_per_m = 0.0075;
  double vru_split_min_height = 1.0;

  /// @throws InvalidArgument naming the first field out of its documented domain.
  void validate() const;
};

/// Where the sensor was at the scan's stamp. The points are in the sensor frame at the stamp: a moving sensor's
/// cloud is deskewed first (core::Deskewer); the clusterer itself does no motion compensation.
struct SweepPose {
  /// The mounting (static TF); base_link z = 0 is the ground plane the height band is measured from.
  Eigen::Isometry3d sensor_in_base = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d sensor_in_fixed = Eigen::Isometry3d::Identity();  ///< sensor in the fixed frame at the stamp

  /// A static sensor mounted at @p sensor_in_base on a vehicle whose base_link is at @p base_in_fixed.
  static SweepPose fromBase(const Eigen::Isometry3d& base_in_fixed, const Eigen::Isometry3d& sensor_in_base);
};

/// Optional per-point inputs of Clusterer::cluster(): each nullptr, or an array of cloud.count entries that must stay
/// valid during the call. They let a segmented cloud be clustered in place, without copying its non-ground points.
struct PointSelection {
  /// Only points with labels[i] == keep_label are clustered (e.g. GroundSegmenter's labels, keep = kNonGround = 2).
  const uint8_t* labels = nullptr;
  uint8_t keep_label = 2;
  /// Height of each point above the local ground [m] (e.g. from GroundSegmenter::heightAboveGround()): replaces the
  /// height above the flat base_link plane in the height band and the structure check, so slopes do not cut objects.
  const float* height_above_ground = nullptr;
};

/// One cluster: a road-user candidate (or, in ClusteringResult::statics, a structure too large to be one).
struct Detection {
  /// Footprint in the fixed frame, grown to at least defaultSize(cls) away from the sensor so that the sides seen
  /// stay put (not grown for Unknown and statics). yaw is the length axis, known modulo pi (no front/back), in
  /// (-pi/2, pi/2]. When the length was not seen (longer side < 2.6 m, or a single face under 3 m wide and 0.6 m
  /// deep: a truck's rear) it is taken along the line of sight, unless the face has a side-on two-wheeler's height
  /// profile (classifyBySize): then it runs along the face.
  OrientedBox2 box;
  /// Tight box around the points, same axes as box [m].
  OrientedBox2 observed;
  Point2 viewpoint{0.0, 0.0};              ///< sensor position in the fixed frame when the cluster was seen [m]
  double z_bottom = 0.0;                   ///< lowest point, fixed frame [m]
  double height = 0.0;                     ///< highest minus lowest point [m]
  ObjectClass cls = ObjectClass::Unknown;  ///< guess from the observed size
  /// Mean firing time of the points after the scan stamp [s] (0 without a time field; negative when the driver stamps
  /// the sweep's end): where in the sweep a moving object was seen, for the tracker.
  double time_offset = 0.0;
  uint32_t first_point = 0;  ///< this cluster's points: ClusteringResult::point_indices[first_point, + num_points)
  uint32_t num_points = 0;
};

/// Output of Clusterer::cluster(), owned by the clusterer and overwritten by the next call.
struct ClusteringResult {
  std::vector<Detection> objects;       ///< road-user candidates, the tracker's input
  std::vector<Detection> statics;       ///< clusters too large for a road user (walls, facades): reported, not tracked
  std::vector<uint32_t> point_indices;  ///< input indices of the clustered points, grouped per detection
  std::size_t input_points = 0;
  std::size_t invalid_points = 0;   ///< NaN or infinite coordinates (ignored)
  std::size_t filtered_points = 0;  ///< outside the height band or range, or on the ego
  std::size_t noise_clusters = 0;   ///< below min_points or min_extent (dropped)
};

/// Rotates @p box by the multiple of 90 deg that brings its yaw closest to @p yaw (length and width swap on odd
/// quarter turns). The footprint is unchanged; only its labelling of axes is.
OrientedBox2 alignBoxAxes(const OrientedBox2& box, double yaw);

/// Grows @p observed to at least @p length x @p width [m] along its own axes, away from @p viewpoint: on each axis the
/// side nearer to the viewpoint (the one the sensor saw) stays fixed. Sides already long enough are unchanged.
OrientedBox2 expandBoxFromViewpoint(const OrientedBox2& observed, const Point2& viewpoint, double length, double width);

/// Road-user class from a footprint: @p length along the heading, @p width across it, @p height [m].
/// Truck (or bus): length >= 6.5, or height >= 2.0 over a footprint with a side >= 1.5 (a truck's rear: cars are
/// lower); car: width >= 1.3 or length >= 2.6; two-wheeler: length >= 1.2; pedestrian: footprint under 1.2 x 1.2
/// with its longer side at least kPedestrianMinExtent and height 1.0..kPedestrianMaxHeight (a post is thinner, and
/// spans the whole height band: 0.2 to 2.5 m); otherwise unknown. The clusterer adds that a cluster whose points
/// reach within kPedestrianBandTopMargin of ClusteringParams::max_height is taller than a person (a pole, a post, a
/// trunk): not a pedestrian; and that a face 1.0 to 2.6 m long whose length was not seen (read as the end of
/// something long along the line of sight: a car's rear, or no class) is a two-wheeler seen side-on, its length
/// along the face, when its height profile is one's: the outer 15 % at both ends (the wheels) no higher than 1.0 m
/// and 0.55 of the middle half's top, which is at least 1.2 m (the rider). The tracker adds speed
/// (TrackingParams::max_pedestrian_speed).
ObjectClass classifyBySize(double length, double width, double height);
/// Narrowest a pedestrian's points are on their longer side [m]: a torso seen from the side is 0.25 m deep and
/// 0.45 m wide with the arms; a pole or a post is thinner.
constexpr double kPedestrianMinExtent = 0.25;
/// Tallest span of a pedestrian's points [m]: a 2 m person's points from the 0.2 m band floor span 1.8 m; a post
/// fills the band (2.3 m).
constexpr double kPedestrianMaxHeight = 2.1;
/// A pedestrian's points stay this far below the height band's top [m]: 2.2 m with the default 2.5 m band.
constexpr double kPedestrianBandTopMargin = 0.3;

/// Euclidean clusterer with preallocated scratch: after the first scans of a given size cluster() does not allocate.
/// Not thread-safe (one instance per thread).
class Clusterer {
 public:
  /// @throws InvalidArgument if @p params is invalid.
  explicit Clusterer(const ClusteringParams& params = ClusteringParams());

  const ClusteringParams& params() const { return params_; }

  /// Clusters the non-ground points of one scan. @p cloud is in the sensor frame; NaN points are ignored.
  /// @throws InvalidArgument if the pose is not finite.
  const ClusteringResult& cluster(const PointCloudView& cloud, const SweepPose& pose);
  /// Same, with per-point labels and/or heights above the ground (see PointSelection).
  const ClusteringResult& cluster(const PointCloudView& cloud, const SweepPose& pose, const PointSelection& selection);

  const ClusteringResult& result() const { return result_; }

 private:
  struct KeptPoint {
    float x, y, z;   // fixed frame [m]
    float t;         // after the stamp [s]
    float h;         // above the ground (the height band's measure) [m]
    uint32_t cell;   // index into occupied_
    uint32_t index;  // input index
  };

  enum class FitKind : uint8_t { Noise, Object, Static };
  struct Fit {
    Detection det;
    uint32_t first = 0, count = 0;  // the component's run in order_
    uint32_t rank = 0;              // position in grid order
    FitKind kind = FitKind::Noise;
    int32_t host = -1;                            // index of the fit that absorbed this one, -1 when none
    uint32_t merged_first = 0, merged_count = 0;  // own + absorbed points in merge_buf_ when it absorbed any
  };

  void labelComponents();
  /// Splits a compact component's run of order_ [first, first + count) into pieces on a finer grid (vru_split):
  /// reorders the run piece by piece and appends (first, count) of each piece of at least min_points to pieces_.
  /// Returns false (run untouched) when it does not part into two such pieces.
  bool splitCompact(uint32_t first, uint32_t count);
  Point2 viewpointOf(uint32_t point) const;
  void absorbFragments();
  /// Whether the line of sight to (mx, my) in the fixed frame crosses no cell of a component other than a and b.
  bool gapSeen(double mx, double my, int32_t a, int32_t b) const;
  /// Whether the gap between @p piece and the nearest point of @p host is seen (gapSeen).
  bool gapSeenBetween(const Fit& host, const Fit& piece) const;
  /// Fits one cluster given as indices into points_; fills @p det (without first_point).
  FitKind fitCluster(const uint32_t* idx, uint32_t count, const Point2& viewpoint, Detection& det);
  /// Zhang's closeness score of the fit sample on the axes (c, s) = (cos, sin) of a heading.
  double closeness(std::size_t n, float c, float s);

  ClusteringParams params_;
  ClusteringResult result_;
  int grid_side_ = 0;                                       // cells per side of the square grid centred on the sensor
  std::vector<int32_t> grid_;                               // grid cell -> occupied cell index, -1 when empty
  std::vector<uint8_t> tall_;                               // grid cell -> has points in the structure band
  std::vector<uint32_t> tall_cells_;                        // grid cells set in tall_ (the list to clear)
  std::vector<uint32_t> component_cells_, component_tall_;  // component -> cells, cells under a structure
  std::vector<uint32_t> occupied_;                          // occupied cell -> grid cell index (also the list to clear)
  std::vector<int32_t> cell_cluster_;                       // occupied cell -> component
  std::vector<uint32_t> stack_;                             // flood-fill stack
  std::vector<uint32_t> cluster_size_;   // component -> points, then the write cursor of the counting sort
  std::vector<uint32_t> cluster_start_;  // component -> first slot in order_
  std::vector<KeptPoint> points_;        // the first kept_ are this scan's
  uint32_t kept_ = 0;
  std::vector<uint32_t> order_;  // kept points grouped by component
  Eigen::Matrix<float, 3, 4> sensor_to_fixed_ = Eigen::Matrix<float, 3, 4>::Identity();  // at the stamp
  Eigen::ArrayXf fit_x_, fit_y_;                // heading-search sample, relative to the cluster's first point
  Eigen::ArrayXf proj_a_, proj_b_;              // its projections on the candidate axes
  std::vector<float> coarse_cos_, coarse_sin_;  // the coarse search's headings
  std::vector<Fit> fits_;
  std::vector<uint32_t> merge_buf_;  // point runs of the clusters that absorbed fragments
  // vru_split scratch: the fine grid of one compact component, its labels, the pieces' runs, a reorder buffer.
  std::vector<int32_t> fine_grid_;
  std::vector<int32_t> fine_label_;
  std::vector<uint32_t> fine_cell_of_, fine_stack_, fine_size_, split_buf_;
  std::vector<float> fine_z_;  // per piece: lowest, highest point [m]
  std::vector<std::pair<uint32_t, uint32_t>> pieces_;
};

}  // namespace core
}  // namespace interaction_lane_grid
