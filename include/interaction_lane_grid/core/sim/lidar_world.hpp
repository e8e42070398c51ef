#pragma once

/// @file
/// The scene a simulated LiDAR sees: a ground model (plane, slope, cambered roads with kerbs) and obstacles (oriented
/// boxes, extruded polygons), all in the world (map) frame, plus exact ray casting against it.
/// Units: metres, radians, seconds (times relative to the scan start).

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace interaction_lane_grid {
namespace core {

/// Ground-truth class of a LiDAR return (the `label` field of LidarPoint; stored as one byte).
enum class PointLabel : std::uint8_t {
  kNone = 0,      ///< No return (only in the organised layout).
  kGround = 1,    ///< Road surface, sidewalk, kerb face.
  kRoadUser = 2,  ///< Vehicles, cyclists, pedestrians.
  kStatic = 3,    ///< Walls, buildings, poles, bridges, branches.
};

static_assert(sizeof(PointLabel) == 1, "PointLabel is written as one byte (the driver-style uint8 label field)");

/// Cross-section of one road, added on top of the base ground plane of a GroundModel.
/// At lateral distance d from the centre line the surface is `-cross_slope * d` for d < half_width (a crowned road,
/// highest on the centre line) and `-cross_slope * half_width + kerb_height` beyond (the raised sidewalk: a vertical
/// kerb step at d = half_width). Several roads combine by taking the lowest surface, so overlapping roads form a
/// junction and everything outside every road is sidewalk.
struct RoadProfile {
  std::vector<Eigen::Vector2d> centre_line;  ///< World x, y [m]; at least 2 distinct points.
  double half_width_m = 3.5;                 ///< Centre line to kerb [m], > 0.
  double cross_slope = 0.025;                ///< Camber [m/m]: drop per metre away from the centre line (< 0: dished).
  double kerb_height_m = 0.15;               ///< Kerb step [m] (0: no kerb, the shoulder stays at the edge height).
};

/// Height field of the ground: a plane z = z0 + grade * ((p - origin) . uphill_direction) plus optional roads.
/// Default-constructed: flat at z = 0.
class GroundModel {
 public:
  GroundModel() = default;

  /// Flat ground at height @p z_m [m].
  static GroundModel flat(double z_m = 0.0);

  /// Planar slope: rises by @p grade metres per metre (0.05 = 5 %) towards the world heading @p uphill_direction_rad,
  /// passing through height @p z_at_origin_m at @p origin. Throws InvalidArgument if not finite.
  static GroundModel slope(double grade, double uphill_direction_rad, double z_at_origin_m = 0.0,
                           const Eigen::Vector2d& origin = Eigen::Vector2d::Zero());

  /// Adds a cambered road with kerbs (see RoadProfile). Throws InvalidArgument on a degenerate profile.
  void addRoad(RoadProfile road);

  /// Ground height [m] at world (x, y) [m], including roads.
  double height(double x_m, double y_m) const;

  /// Height [m] of the base plane only (no roads).
  double planeHeight(double x_m, double y_m) const;

  /// Gradient of the base plane (dz/dx, dz/dy) [m/m].
  const Eigen::Vector2d& planeGradient() const { return gradient_; }

  /// Upward unit normal of the base plane.
  Eigen::Vector3d planeNormal() const;

  /// True when there are no roads: rays are then intersected in closed form.
  bool isPlanar() const { return roads_.empty(); }

  const std::vector<RoadProfile>& roads() const { return roads_; }

  /// Diffuse reflectivity in [0, 1] used for the intensity of ground returns (asphalt: ~0.1).
  float reflectivity() const { return reflectivity_; }
  void setReflectivity(float reflectivity);

 private:
  double z0_ = 0.0;
  Eigen::Vector2d origin_ = Eigen::Vector2d::Zero();
  Eigen::Vector2d gradient_ = Eigen::Vector2d::Zero();
  std::vector<RoadProfile> roads_;
  float reflectivity_ = 0.12f;
};

/// Surface offset [m] of @p road at lateral distance @p distance_m [m] from its centre line (see RoadProfile).
double roadSurfaceOffset(const RoadProfile& road, double distance_m);

/// Euclidean distance [m] from @p p to the polyline @p line (at least one point).
double distanceToPolyline(const std::vector<Eigen::Vector2d>& line, const Eigen::Vector2d& p);

/// Oriented box in the world frame: a vehicle, or with z_bottom above the ground an overhang (branch, bridge deck).
/// The box may translate at a constant velocity during the sweep: at time t [s] after the scan start its footprint is
/// centred at center_xy + t * velocity_xy.
struct BoxObstacle {
  Eigen::Vector2d center_xy = Eigen::Vector2d::Zero();    ///< Footprint centre at the scan start, world [m].
  double z_bottom_m = 0.0;                                ///< Lowest face, world z [m].
  double length_m = 4.5;                                  ///< Along the heading [m], > 0.
  double width_m = 1.8;                                   ///< Across the heading [m], > 0.
  double height_m = 1.5;                                  ///< Vertical extent [m], > 0.
  double yaw_rad = 0.0;                                   ///< Heading of the length axis, world [rad].
  Eigen::Vector2d velocity_xy = Eigen::Vector2d::Zero();  ///< Translation during the sweep, world [m/s].
  PointLabel label = PointLabel::kRoadUser;
  std::int32_t object_id = -1;  ///< Copied to the returns; -1 when none.
  float reflectivity = 0.6f;    ///< Diffuse reflectivity in [0, 1].

  /// True if world point @p p lies in the box at time @p time_s, the box grown by @p margin_m on every side.
  bool contains(const Eigen::Vector3d& p, double time_s = 0.0, double margin_m = 0.0) const;
};

/// Vertical prism: a 2D footprint polygon extruded from z_bottom to z_bottom + height (walls, buildings).
struct PrismObstacle {
  std::vector<Eigen::Vector2d> ring;  ///< Footprint, world [m]: >= 3 vertices, either orientation, closing optional.
  double z_bottom_m = 0.0;            ///< World z of the bottom face [m].
  double height_m = 3.0;              ///< > 0 [m].
  PointLabel label = PointLabel::kStatic;
  std::int32_t object_id = -1;
  float reflectivity = 0.35f;

  /// A straight wall of @p thickness_m from @p a to @p b (its centre line), standing on z_bottom_m.
  static PrismObstacle wall(const Eigen::Vector2d& a, const Eigen::Vector2d& b, double thickness_m, double height_m,
                            double z_bottom_m = 0.0, std::int32_t object_id = -1);
};

/// What a road user looks like to the LiDAR. kBox: one box (vehicles). The others are built from boxes inside the
/// road user's envelope (footprint and height), so that their returns look like people and bicycles, not like a
/// box of the footprint's size:
///  - kPedestrian: two legs (each a quarter of the footprint wide and long, half the height, swinging along the
///    heading with the gait), a torso (0.4 L x 0.8 W, from 0.5 to 0.84 of the height) and a head (0.3 L x 0.3 W,
///    the top 0.16 of the height). 0.6 x 0.6 x 1.75 m: legs 0.15 m square and 0.875 m tall, torso 0.24 x 0.48 m.
///  - kCyclist: a bicycle (two 0.36 L wheels 4 cm wide, a frame, a handlebar across the whole width) and its rider
///    (legs, torso, arms to the bar, head up to the full height). 1.8 x 0.6 x 1.8 m: 0.65 m wheels.
enum class RoadUserShape : std::uint8_t { kBox = 0, kPedestrian = 1, kCyclist = 2 };

/// The boxes of a road user of @p shape in the envelope @p envelope (footprint, z_bottom, height, velocity, label,
/// id and reflectivity are copied to every part). @p gait_phase_rad swings a pedestrian's legs (+-0.25 L along the
/// heading, opposite to each other; 0: side by side). Every part lies inside the envelope.
/// @throws InvalidArgument on a non-positive or non-finite envelope size.
std::vector<BoxObstacle> roadUserParts(RoadUserShape shape, const BoxObstacle& envelope, double gait_phase_rad = 0.0);

/// One ray–surface intersection.
struct RayHit {
  double range_m = 0.0;                               ///< Distance from the ray origin along the unit ray [m].
  Eigen::Vector3d point = Eigen::Vector3d::Zero();    ///< World [m].
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  ///< Unit surface normal, world (ground: base-plane normal).
  PointLabel label = PointLabel::kNone;
  std::int32_t object_id = -1;
  float reflectivity = 0.0f;
};

/// The scene: ground + obstacles. Value type; cheap to copy for small scenes.
class LidarWorld {
 public:
  LidarWorld() = default;
  explicit LidarWorld(GroundModel ground) : ground_(std::move(ground)) {}

  void setGround(GroundModel ground) { ground_ = std::move(ground); }
  const GroundModel& ground() const { return ground_; }

  /// Ground height [m] at world (x, y) [m].
  double groundHeight(double x_m, double y_m) const { return ground_.height(x_m, y_m); }

  /// Adds a box; returns its index in boxes(). Throws InvalidArgument on non-positive or non-finite sizes.
  std::size_t addBox(const BoxObstacle& box);

  /// Adds a prism; returns its index in prisms(). Throws InvalidArgument on a degenerate ring or height <= 0.
  std::size_t addPrism(PrismObstacle prism);

  const std::vector<BoxObstacle>& boxes() const { return boxes_; }
  const std::vector<PrismObstacle>& prisms() const { return prisms_; }

  /// Removes every obstacle (the ground stays).
  void clearObstacles();

  /// Nearest surface hit by the ray origin + t * dir, 0 < t <= max_range_m, with the obstacles at time @p time_s.
  /// Brute force (no culling): meant for single queries and for checking the per-scan caster. @p dir must be unit.
  /// A ray starting inside a box or below the ground does not hit that surface (inside a prism it hits the walls).
  std::optional<RayHit> castRay(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double max_range_m,
                                double time_s = 0.0) const;

 private:
  GroundModel ground_;
  std::vector<BoxObstacle> boxes_;
  std::vector<PrismObstacle> prisms_;
};

/// Ray caster for one sweep of a rotating sensor. It bins every obstacle (and road segment) by the world azimuth
/// interval under which it can be seen from anywhere in the sweep's origin disc, then, per column of rays, keeps only
/// the obstacles whose interval overlaps the column's. Built once per scan; not thread-safe (per-column scratch).
class SweepRayCaster {
 public:
  /// @param world             Scene; must outlive the caster and stay unchanged.
  /// @param sweep_centre_xy   Centre of a disc holding every ray origin of the sweep, world [m].
  /// @param sweep_radius_m    Radius of that disc [m] (0 for a static sensor).
  /// @param sweep_duration_s  Rays are cast at times in [0, sweep_duration_s] [s] (moving boxes are culled for it).
  SweepRayCaster(const LidarWorld& world, const Eigen::Vector2d& sweep_centre_xy, double sweep_radius_m,
                 double sweep_duration_s);
  ~SweepRayCaster();
  SweepRayCaster(const SweepRayCaster&) = delete;
  SweepRayCaster& operator=(const SweepRayCaster&) = delete;

  /// Starts a column: rays from @p origin (world [m], inside the sweep disc) at time @p time_s [s] whose world
  /// azimuths (atan2 of the horizontal projection) lie in [azimuth_lo_rad, azimuth_lo_rad + azimuth_span_rad].
  /// A span >= 2*pi selects every obstacle.
  void beginColumn(const Eigen::Vector3d& origin, double azimuth_lo_rad, double azimuth_span_rad, double time_s);

  /// Nearest hit along origin + t * dir for 0 < t <= max_range_m; @p dir unit, within the column's interval.
  /// Allocation-free. Returns false when nothing is hit within range.
  bool cast(const Eigen::Vector3d& dir, double max_range_m, RayHit* hit) const;

  /// Number of boxes + prisms the current column tests (for diagnostics and tests of the culling).
  std::size_t candidateObstacles() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace core
}  // namespace interaction_lane_grid
