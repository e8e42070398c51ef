#pragma once

/// @file
/// Scenario description of the simulator: the ego's route and speed, other road users driving along lanes, static
/// obstacles, the ground, the LiDAR and its mounting, and timing. Loaded from YAML (format: scenarios/README.md).
///
/// Units: metres, seconds, metres per second, radians in memory (the YAML file gives angles in degrees, `*_deg`).
/// Loading checks every field that can be checked without the map; checks against the map (lanes exist, lanes are
/// successive, start stations on the first lane) are done by validateScenario(), which the Simulator calls.
/// Every problem is reported as a ConfigError whose message names the field path, e.g.
/// `t.yaml: actors[2].lanes[1]: lane 9999 does not exist in map builtin:t_intersection`.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "interaction_lane_grid/core/map/lane_map.hpp"
#include "interaction_lane_grid/core/perception/objects.hpp"
#include "interaction_lane_grid/core/sim/lidar_model.hpp"
#include "interaction_lane_grid/core/sim/lidar_world.hpp"

namespace interaction_lane_grid {
namespace core {

/// Farthest a road user may start before its first lane (a negative start_station) [m].
constexpr double kMaxActorLeadInM = 1000.0;

/// Longitudinal speed law of a road user, a function of the time since the scenario start. Speeds are never negative:
/// a braking road user stops and stays stopped.
struct SpeedProfile {
  enum class Type : std::uint8_t {
    kStopped = 0,   ///< v(t) = 0.
    kConstant = 1,  ///< v(t) = speed_mps.
    kBraking = 2,   ///< v(t) = speed_mps until start_time_s, then decreases by deceleration_mps2 down to 0.
    /// v(t) = speed_mps until start_time_s, then increases by acceleration_mps2 up to max_speed_mps (issue 16: a
    /// waiting car or a blocker that drives off).
    kAccelerating = 3,
  };
  Type type = Type::kStopped;
  double speed_mps = 0.0;          ///< Constant speed, or initial speed of kBraking [m/s], >= 0.
  double deceleration_mps2 = 0.0;  ///< kBraking only [m/s^2], > 0.
  double start_time_s = 0.0;  ///< kBraking / kAccelerating: when the ramp begins, after the scenario start [s], >= 0.
  double acceleration_mps2 = 0.0;  ///< kAccelerating only [m/s^2], > 0.
  double max_speed_mps = 0.0;      ///< kAccelerating only: the speed reached [m/s], >= speed_mps.

  static SpeedProfile stopped() { return SpeedProfile{}; }
  static SpeedProfile constant(double v_mps) { return SpeedProfile{Type::kConstant, v_mps, 0.0, 0.0}; }
  static SpeedProfile braking(double v0_mps, double deceleration_mps2, double start_time_s) {
    return SpeedProfile{Type::kBraking, v0_mps, deceleration_mps2, start_time_s};
  }
  static SpeedProfile accelerating(double v0_mps, double acceleration_mps2, double start_time_s, double v_max_mps) {
    return SpeedProfile{Type::kAccelerating, v0_mps, 0.0, start_time_s, acceleration_mps2, v_max_mps};
  }

  /// Speed [m/s] at @p t_s seconds after the scenario start (t < 0 counts as 0).
  double speedAt(double t_s) const;
  /// Distance travelled [m] from the scenario start to @p t_s (0 for t <= 0); non-decreasing in t.
  double distanceAt(double t_s) const;
  /// Throws ConfigError naming @p field when a value is out of its domain.
  void validate(const std::string& field) const;
};

/// Name of a profile type as written in YAML ("stopped", "constant", "braking", "accelerating").
const char* toString(SpeedProfile::Type type);

/// The ego vehicle: its base_link (rear axle centre on the ground) follows the route's lane centerlines.
struct EgoSpec {
  std::vector<LaneId> route;      ///< Lanes driven, in order (each a successor or lane-change neighbour of the last).
  double start_station_m = 0.0;   ///< Station of base_link on route[0] at t = 0 [m], in [0, length of route[0]].
  double lateral_offset_m = 0.0;  ///< Offset from the centerline, left positive [m].
  double lane_change_length_m = 30.0;  ///< Distance over which a lane change to a neighbour is driven [m], > 0.
  SpeedProfile speed;
};

/// A halt of a road user on its path: it stands for wait_s when it reaches path station station_m.
struct ActorStop {
  double station_m = 0.0;  ///< Path station [m], after the start station (stops in increasing order).
  double wait_s = 0.0;     ///< [s], > 0
};

/// A road user moving along a lane sequence (vehicle lanes, or the centerline of a crosswalk, walkway or cycle lane)
/// or along a polyline of waypoints. Its footprint centre follows the path.
/// Motion: it stands at its start until start_delay_s, then moves by its speed profile, whose clock starts at the
/// delay and pauses while it waits at a stop (a braking profile's start_time counts from the delay too).
struct ActorSpec {
  std::int32_t id = 0;  ///< Object id in the truth and in the LiDAR returns; unique, > 0.
  ObjectClass cls = ObjectClass::Car;
  /// How the LiDAR sees it: a box (vehicles, `two_wheeler`), a person (`pedestrian`) or a bicycle and rider
  /// (`cyclist`, class TwoWheeler). See RoadUserShape.
  RoadUserShape shape = RoadUserShape::kBox;
  std::vector<LaneId> lanes;  ///< Lanes followed, in order (same rule as EgoSpec::route); empty with waypoints.
  /// The path as a polyline in map coordinates [m] instead of lanes (>= 2 distinct points); station 0 is the first.
  std::vector<Eigen::Vector2d> waypoints;
  /// Walk the single lane of `lanes` against its direction (a crosswalk crossed the other way): station 0 is then
  /// the lane's end.
  bool reverse = false;
  double start_delay_s = 0.0;    ///< [s], >= 0
  std::vector<ActorStop> stops;  ///< Halts on the path, by increasing station.
  /// Station of the footprint centre on lanes[0] at t = 0 [m], in [-kMaxActorLeadInM, length of lanes[0]]: a
  /// negative station starts the road user that far before the lane, on the straight extension of its first
  /// segment (off the map), driving onto it.
  double start_station_m = 0.0;
  double lateral_offset_m = 0.0;       ///< Left positive [m].
  double length_m = 0.0;               ///< Footprint along the heading [m] (default: defaultSize(cls)).
  double width_m = 0.0;                ///< [m]
  double height_m = 0.0;               ///< [m]
  double lane_change_length_m = 30.0;  ///< As EgoSpec::lane_change_length_m [m].
  SpeedProfile speed;
};

/// A static obstacle placed in map coordinates.
struct StaticObstacleSpec {
  enum class Type : std::uint8_t {
    kParkedCar = 0,  ///< A vehicle box labelled road user; appears in the truth as a stopped Car.
    kBox = 1,        ///< A building or other static box (label static).
    kWall = 2,       ///< A straight wall between two points (label static).
    kPolygon = 3,    ///< An extruded footprint polygon (label static).
  };
  Type type = Type::kBox;
  std::int32_t id = 0;                                 ///< Object id in the LiDAR returns; unique, > 0.
  Eigen::Vector2d position = Eigen::Vector2d::Zero();  ///< Box centre (parked car, box) [m], unless `lane` is set.
  double yaw_rad = 0.0;  ///< Box heading (parked car, box) [rad]; with `lane`: added to the lane heading.
  /// Alternative placement of a parked car or box: on this lane's centerline at `station_m`, shifted by
  /// `lateral_offset_m` (left positive), heading along the lane.
  std::optional<LaneId> lane;
  double station_m = 0.0;         ///< [m], in [0, lane length]
  double lateral_offset_m = 0.0;  ///< [m]
  double length_m = 0.0;          ///< Box size [m].
  double width_m = 0.0;
  double height_m = 0.0;                           ///< Every type [m], > 0.
  Eigen::Vector2d from = Eigen::Vector2d::Zero();  ///< Wall centre line start [m].
  Eigen::Vector2d to = Eigen::Vector2d::Zero();    ///< Wall centre line end [m].
  double thickness_m = 0.3;                        ///< Wall thickness [m].
  std::vector<Eigen::Vector2d> points;             ///< Polygon footprint [m], >= 3 vertices.
  /// Bottom face height [m]; default: the lowest ground height under the footprint (the obstacle stands on the
  /// ground, its top kept at least height_m above the highest ground under it).
  std::optional<double> z_bottom_m;
};

/// Ground model parameters. The map lanes used by road_profile are resolved when the simulator is built.
struct GroundSpec {
  enum class Type : std::uint8_t { kFlat = 0, kSlope = 1 };
  Type type = Type::kFlat;
  double z_m = 0.0;                                  ///< Flat height, or slope height at origin [m].
  double grade = 0.0;                                ///< kSlope: rise per metre towards uphill_heading_rad [m/m].
  double uphill_heading_rad = 0.0;                   ///< kSlope: world heading of steepest ascent [rad].
  Eigen::Vector2d origin = Eigen::Vector2d::Zero();  ///< kSlope: where the height is z_m [m].

  /// Camber and kerbs along the map's vehicle lanes: one RoadProfile per lane (centre line = lane centerline,
  /// half width = half the lane's widest width + extra_width_m).
  struct LaneRoadProfile {
    double cross_slope = 0.025;   ///< [m/m]
    double kerb_height_m = 0.15;  ///< [m]
    double extra_width_m = 0.0;   ///< Added to every lane's half width before the kerb [m], >= 0.
    std::vector<LaneId> lanes;    ///< Lanes that get a profile; empty: every vehicle lane of the map.
  };
  std::optional<LaneRoadProfile> road_profile;
  /// Explicit roads (camber + kerbs along a given centre line), added after the lane profiles.
  std::vector<RoadProfile> roads;
};

/// Sensor and mounting. `spec` is the chosen model with the scenario's overrides applied.
struct SensorSpec {
  std::string model = "vlp32c";  ///< vlp32c | vlp16 | hdl64e
  LidarSpec spec = LidarSpec::vlp32c();
  LidarMount mount = LidarMount::renaultZoeRoof();
};

/// A whole scenario, as loaded (map not yet checked).
struct Scenario {
  std::string name;         ///< Default: the file's stem.
  std::string description;  ///< Free text.
  std::string source;       ///< File the scenario came from (for messages); "<string>" when parsed from text.
  /// Map as given (`builtin:NAME` or a path) and as resolved: relative paths are relative to the YAML file's folder.
  std::string map;
  std::string map_source;
  double duration_s = 10.0;                                   ///< Simulated time span [s], > 0.
  std::uint64_t seed = 1;                                     ///< Seed of the sensor noise and dropouts.
  double tf_rate_hz = 50.0;                                   ///< Rate of ego poses for tf [Hz], >= 50.
  std::int64_t start_stamp_ns = 1609459200LL * 1000000000LL;  ///< Absolute time of t = 0 [ns] (default 2021-01-01).
  EgoSpec ego;
  std::vector<ActorSpec> actors;
  std::vector<StaticObstacleSpec> static_obstacles;
  GroundSpec ground;
  SensorSpec sensor;
};

/// Parses a scenario file. Relative map paths are resolved against the file's folder.
/// @throws ConfigError (naming the file and the field) for a missing or unreadable file, YAML syntax errors, missing
///         required fields, unknown fields, wrong types, out-of-domain values (negative speeds, unknown types, ...).
Scenario loadScenario(const std::string& path);

/// Parses scenario YAML text; @p base_dir resolves relative map paths, @p source names the text in messages.
/// @throws ConfigError like loadScenario().
Scenario parseScenario(const std::string& yaml_text, const std::string& base_dir = ".",
                       const std::string& source = "<string>");

/// Checks the scenario against its map: every lane exists; each lane of a sequence is a successor or a lane-change
/// neighbour (left/right) of the previous one; start stations lie on the first lane; road_profile lanes exist.
/// @throws ConfigError naming the field, e.g. `actors[2].lanes[1]: lane 9999 does not exist in map builtin:t_...`.
void validateScenario(const Scenario& scenario, const LaneMap& map);

/// A scenario with its loaded, validated map.
struct LoadedScenario {
  Scenario scenario;
  LaneMap map;
};

/// loadScenario() + loadMapSource(map_source) + validateScenario(). MapLoadError from the map passes through.
LoadedScenario loadScenarioWithMap(const std::string& path);

}  // namespace core
}  // namespace interaction_lane_grid
