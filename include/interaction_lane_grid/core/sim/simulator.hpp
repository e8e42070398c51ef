#pragma once

/// @file
/// Scenario simulator core (no ROS): moves the ego and the other road users along their lanes, builds the LiDAR world
/// of every scan (ground, static obstacles, road-user boxes moving during the sweep), scans it with the project's one
/// LiDAR model, and gives the ground truth (road users as TrackedObjects, the exact world for visibility).
///
/// Time: `t` arguments are seconds since the scenario start (t = 0); absolute stamps are int64 nanoseconds,
/// Scenario::start_stamp_ns + t. Scan k starts at t = k / rotation_rate and sweeps for one revolution; there are
/// scanCount() scans, every sweep ending within the scenario duration.
/// Frames: map frame = the lane map's metric frame (x east, y north, z up); base_link = ego rear axle centre on the
/// ground, x forward; the LiDAR sits on base_link by Scenario::sensor.mount.
/// Determinism: nothing is cached between calls and scan k's noise is seeded from (scenario seed, k) only, so frames
/// can be generated in any order, or concurrently from several threads, with identical results.

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "interaction_lane_grid/core/common/geometry.hpp"
#include "interaction_lane_grid/core/map/lane_map.hpp"
#include "interaction_lane_grid/core/perception/objects.hpp"
#include "interaction_lane_grid/core/sim/lidar_model.hpp"
#include "interaction_lane_grid/core/sim/lidar_world.hpp"
#include "interaction_lane_grid/core/sim/scenario.hpp"

namespace interaction_lane_grid {
namespace core {

/// The path a road user follows: the concatenated centerlines of a lane sequence. Path station u = 0 is the start of
/// the first lane, so a start station on the first lane is also a path station. A step into a successor appends the
/// successor's centerline; a step into a left/right neighbour is a lane change, driven during the last
/// `lane_change_length` metres of the current lane (not before the start station), blending smoothly onto the
/// neighbour, whose remainder then follows. Positions are shifted by a constant lateral offset (left positive).
class LanePath {
 public:
  /// One point of the path.
  struct Sample {
    Point2 position{0.0, 0.0};  ///< Map frame, lateral offset applied [m].
    double heading = 0.0;       ///< Direction of travel [rad].
    double curvature = 0.0;     ///< d heading / d u [1/m] (yaw rate = curvature * speed).
    LaneId lane = 0;            ///< Lane the point belongs to (a lane change switches halfway).
    double lane_s = 0.0;        ///< Station on that lane's centerline [m]; negative before the path's start.
  };

  LanePath() = default;
  /// @param field  Field path for error messages (e.g. "actors[1].lanes").
  /// @throws ConfigError naming @p field when a lane is unknown or two lanes are not successive (successor or
  ///         neighbour); the checks of validateScenario().
  LanePath(const LaneMap& map, const std::vector<LaneId>& lanes, double start_station_m, double lateral_offset_m,
           double lane_change_length_m, const std::string& field = "lanes");

  /// A path along a polyline of waypoints (map frame [m], >= 2 distinct points); lane 0, lane_s = path station.
  /// @throws ConfigError naming @p field when the points give a path of zero length.
  LanePath(const std::vector<Point2>& waypoints, double start_station_m, double lateral_offset_m,
           const std::string& field = "waypoints");
  /// The centerline of one lane walked against its direction (path station 0 = the lane's end; lane_s counts down
  /// from the lane's length). @throws ConfigError naming @p field when the lane is unknown.
  static LanePath reversedLane(const LaneMap& map, LaneId lane, double start_station_m, double lateral_offset_m,
                               const std::string& field = "lanes");

  /// Length of the path from u = 0 to its end [m].
  double length() const { return line_.length(); }
  /// Path station of the start point [m].
  double startStation() const { return start_s_; }
  /// The point at path station @p u [m], clamped to length(); u < 0 lies on the straight extension of the start,
  /// |u| before it (lane_s negative), with curvature 0.
  Sample at(double u) const;
  /// The centre line (without the lateral offset) [m].
  const Polyline& centreLine() const { return line_; }

 private:
  struct Piece {  // path stations [u0, u1] lie on `lane`, lane stations [s0, s1] (linear in between)
    double u0, u1, s0, s1;
    LaneId lane;
  };
  double headingAt(double u) const;
  Polyline line_;
  std::vector<Piece> pieces_;
  double start_s_ = 0.0;
  double lateral_ = 0.0;
};

/// Distance a pedestrian walks per gait cycle (two steps) [m]: its legs' swing in the LiDAR world.
constexpr double kGaitCycleM = 1.4;

/// Ego state at one instant.
struct EgoPose {
  double t_s = 0.0;           ///< Since the scenario start [s].
  std::int64_t stamp_ns = 0;  ///< Absolute [ns].
  /// base_link in the map frame: on the ground (z = ground height), heading along the path, pitched and rolled with
  /// the base ground plane (road camber does not tilt the car).
  Eigen::Isometry3d base_in_world = Eigen::Isometry3d::Identity();
  Point2 position{0.0, 0.0};           ///< base_link x, y [m].
  double yaw = 0.0;                    ///< [rad]
  double speed = 0.0;                  ///< [m/s], >= 0
  Eigen::Vector2d velocity{0.0, 0.0};  ///< Map frame [m/s].
  double yaw_rate = 0.0;               ///< [rad/s]
  LaneId lane = 0;                     ///< Route lane under base_link.
  double lane_s = 0.0;                 ///< Station on that lane [m].
  double route_s = 0.0;                ///< Station on the route path (LanePath) [m].
  bool at_route_end = false;           ///< The ego ran off the end of its route and stopped there.
};

/// A moving road user at one instant.
struct ActorState {
  std::int32_t id = 0;
  ObjectClass cls = ObjectClass::Car;
  OrientedBox2 box;                    ///< Footprint in the map frame [m, rad].
  double z_bottom = 0.0;               ///< Lowest ground height under the footprint [m].
  double height = 0.0;                 ///< Box height, raised by the ground's variation under the footprint [m].
  double speed = 0.0;                  ///< [m/s], >= 0
  Eigen::Vector2d velocity{0.0, 0.0};  ///< [m/s]
  double yaw_rate = 0.0;               ///< [rad/s]
  LaneId lane = 0;
  double lane_s = 0.0;                        ///< Station of the footprint centre on `lane` [m].
  double path_s = 0.0;                        ///< Station on its LanePath [m].
  bool at_path_end = false;                   ///< Ran off the end of its lanes and stopped there.
  RoadUserShape shape = RoadUserShape::kBox;  ///< How the LiDAR world draws it (ActorSpec::shape).
  bool waiting = false;                       ///< Standing before its start delay or at a stop.
};

/// Everything about one scan.
struct Frame {
  std::int64_t index = 0;                                          ///< Scan index k.
  double t_s = 0.0;                                                ///< Scan start since the scenario start [s].
  std::int64_t stamp_ns = 0;                                       ///< Scan start, absolute [ns].
  EgoPose ego;                                                     ///< At the scan start.
  EgoPose ego_end;                                                 ///< At the end of the sweep (t_s + one revolution).
  Eigen::Isometry3d sensor_start = Eigen::Isometry3d::Identity();  ///< Sensor in the map frame at the scan start.
  Eigen::Isometry3d sensor_end = Eigen::Isometry3d::Identity();    ///< ... at the end of the sweep.
  /// Returns in the sensor frame of their firing pose (Simulator::sweepPose(k)(p.time)), with truth labels and
  /// object ids (actors and static obstacles keep their scenario ids).
  std::vector<LidarPoint> points;
  ScanStats stats;
  std::vector<TrackedObject> truth;  ///< Road users (actors and parked cars) at the scan start.
  std::vector<ActorState> actors;    ///< Moving actors at the scan start (lane attribution included).
  /// The world scanned: ground, static obstacles, and one box per road user at the scan start with its velocity.
  LidarWorld world;
};

/// The simulator. Construction validates the scenario against the map and builds the static world; every query is
/// const and recomputes from the scenario (no hidden state). The map is only read during construction.
class Simulator {
 public:
  /// @throws ConfigError (naming the field) when the scenario does not fit the map (see validateScenario()).
  Simulator(Scenario scenario, const LaneMap& map);

  const Scenario& scenario() const { return scenario_; }
  const LidarSpec& lidarSpec() const { return scenario_.sensor.spec; }
  const LidarMount& mount() const { return scenario_.sensor.mount; }
  /// Ground and static obstacles (no road users).
  const LidarWorld& staticWorld() const { return static_world_; }
  const LanePath& egoPath() const { return ego_path_; }
  const LanePath& actorPath(std::size_t actor_index) const { return actor_paths_.at(actor_index); }

  /// Number of scans: floor(duration * rotation_rate), so the last sweep ends by the scenario's end.
  std::int64_t scanCount() const;
  /// Start of scan k since the scenario start [s]: k / rotation_rate.
  double scanTime(std::int64_t k) const;
  /// Number of tf instants in [0, duration] at tf_rate (both ends included).
  std::int64_t tfCount() const;
  /// tf instant i [s]: i / tf_rate.
  double tfTime(std::int64_t i) const;
  /// Absolute stamp of time t [ns].
  std::int64_t stampAt(double t_s) const;
  /// Seed of scan k's noise and dropouts, derived from the scenario seed and k only.
  std::uint64_t scanSeed(std::int64_t k) const;

  /// Ego state at t (t < 0 counts as 0; beyond the duration the motion law goes on).
  EgoPose egoAt(double t_s) const;
  /// Sensor pose in the map frame at t.
  Eigen::Isometry3d sensorAt(double t_s) const;
  /// Sensor motion during scan k, time relative to the scan start: the exact poses every 10 ms, interpolated between
  /// (error well below a millimetre at road speeds; the ego pose lookup is not paid per column).
  SensorPoseAtTime sweepPose(std::int64_t k) const;

  /// Moving actors at t, in scenario order.
  std::vector<ActorState> actorsAt(double t_s) const;
  /// Ground-truth road users at t: actors then parked cars, ids stable, quality 1, moving = speed > 0.1 m/s,
  /// age = t, hits = scans started so far.
  std::vector<TrackedObject> truthAt(double t_s) const;
  /// The static world plus each road user at t (one box, or the parts of its shape: roadUserParts(), a pedestrian's
  /// legs at the gait phase of its path station, one cycle per kGaitCycleM), moving with its velocity during a sweep
  /// started at t.
  LidarWorld worldAt(double t_s) const;

  /// Simulates scan k (0 <= k < scanCount()). @throws InvalidArgument for k out of range.
  Frame frame(std::int64_t k, const ScanOptions& options = ScanOptions()) const;
  /// Same, reusing @p out's buffers.
  void frame(std::int64_t k, Frame* out, const ScanOptions& options = ScanOptions()) const;

 private:
  struct ParkedCar {
    std::int32_t id;
    OrientedBox2 box;
    double z_bottom, height;
  };
  ActorState actorAt(std::size_t i, double t_s) const;
  void footprintHeights(const OrientedBox2& box, double height, double* z_bottom, double* box_height) const;

  Scenario scenario_;
  LidarWorld static_world_;
  LanePath ego_path_;
  std::vector<LanePath> actor_paths_;
  /// Per actor and stop: its speed profile's clock when it reaches the stop [s] (+infinity: never).
  std::vector<std::vector<double>> stop_clocks_;
  std::vector<ParkedCar> parked_cars_;
};

/// Builds the scenario's ground: base plane (flat or slope), road_profile along the map lanes, explicit roads.
/// @throws ConfigError naming the ground field on a degenerate road.
GroundModel buildGround(const Scenario& scenario, const LaneMap& map);

}  // namespace core
}  // namespace interaction_lane_grid
