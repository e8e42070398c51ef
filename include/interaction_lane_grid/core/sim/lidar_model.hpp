#pragma once

/// @file
/// Rotating multi-beam LiDAR sensor model (Velodyne-like) for the simulator: roof mount and the scan generator
/// that ray casts a LidarWorld during a sweep of a possibly moving sensor.
/// Units: metres, radians, seconds. Point times are seconds relative to the scan start (the velodyne driver's `time`);
/// absolute stamps, where callers need them, are int64 nanoseconds.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <random>
#include <string>
#include <type_traits>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "interaction_lane_grid/core/perception/lidar_spec.hpp"
#include "interaction_lane_grid/core/sim/lidar_world.hpp"

namespace interaction_lane_grid {
namespace core {

/// One return, in the sensor frame at its firing pose (no motion compensation), as the velodyne driver's XYZIRT
/// cloud plus ground truth. Misses in the organised layout have NaN x, y, z and label kNone.
struct LidarPoint {
  float x = 0.0f;                        ///< [m]
  float y = 0.0f;                        ///< [m]
  float z = 0.0f;                        ///< [m]
  float intensity = 0.0f;                ///< 0..255, plausible: reflectivity, incidence and range fall-off.
  std::uint16_t ring = 0;                ///< Beam index, 0 = lowest elevation.
  float time = 0.0f;                     ///< Firing time after the scan start [s].
  PointLabel label = PointLabel::kNone;  ///< Ground truth class (one byte: 0 none, 1 ground, 2 road user, 3 static).
  std::int32_t object_id = -1;           ///< Obstacle id, -1 for ground and misses.
};

static_assert(std::is_trivially_copyable<LidarPoint>::value, "LidarPoint is copied into message buffers as bytes");

/// Pose of the sensor in the world at @p t_s seconds after the scan start (the sweep's motion).
using SensorPoseAtTime = std::function<Eigen::Isometry3d(double t_s)>;

/// A sensor that does not move during the sweep.
SensorPoseAtTime staticPose(const Eigen::Isometry3d& sensor_in_world);

/// Motion from @p start (t = 0) to @p end (t = duration_s): translation interpolated linearly, rotation by slerp;
/// t is clamped to [0, duration_s]. Throws InvalidArgument if duration_s <= 0.
SensorPoseAtTime linearSweep(const Eigen::Isometry3d& start, const Eigen::Isometry3d& end, double duration_s);

/// Rigid transform from a planar pose: position (x, y, z) [m] and heading yaw [rad] about world z.
Eigen::Isometry3d planarPose(double x_m, double y_m, double z_m, double yaw_rad);

/// Mounting of the sensor on the vehicle, relative to base_link (rear axle centre on the ground, x forward, z up).
/// Defaults: the Renault ZOE roof mount, 1.0 m forward of base_link, 1.85 m above the ground, untilted.
struct LidarMount {
  double x_m = 1.0;
  double y_m = 0.0;
  double z_m = 1.85;
  double roll_rad = 0.0;   ///< About x (applied first).
  double pitch_rad = 0.0;  ///< About y.
  double yaw_rad = 0.0;    ///< About z (applied last).

  /// The Renault ZOE roof mount (the defaults above).
  static LidarMount renaultZoeRoof() { return LidarMount{}; }
  /// Sensor pose in base_link: translation (x, y, z), rotation Rz(yaw) Ry(pitch) Rx(roll).
  Eigen::Isometry3d baseToSensor() const;
  /// Sensor pose in the world for a base_link pose in the world.
  Eigen::Isometry3d sensorInWorld(const Eigen::Isometry3d& base_in_world) const {
    return base_in_world * baseToSensor();
  }
};

/// Options of scan().
struct ScanOptions {
  /// false: dense, only returns. true: organised, one entry per beam at index column * rings + ring, misses and
  /// dropouts as NaN points. Both are ordered column by column, each column ring 0 upwards.
  bool organized = false;
};

/// What happened to the rays of one scan (rays = points + misses + dropouts).
struct ScanStats {
  std::size_t rays = 0;
  std::size_t points = 0;    ///< Valid returns written.
  std::size_t misses = 0;    ///< Nothing within [min_range, max_range].
  std::size_t dropouts = 0;  ///< A surface was in range but the return was randomly lost.
};

/// Simulates one revolution. Every column is cast from the sensor pose at its start time (pose_at_time), the points
/// are written in that pose's frame. Range noise and dropouts come from @p rng, which is advanced by exactly
/// 3 * spec.raysPerScan() draws, so a fixed seed reproduces the scan bit for bit. @p out is cleared and reused
/// (reserve once, no per-point allocation).
/// Throws InvalidArgument for an invalid spec or a non-finite pose.
ScanStats scan(const LidarSpec& spec, const SensorPoseAtTime& pose_at_time, const LidarWorld& world,
               std::mt19937_64& rng, std::vector<LidarPoint>& out, const ScanOptions& options = ScanOptions());

/// scan() with a sensor static during the sweep.
ScanStats scan(const LidarSpec& spec, const Eigen::Isometry3d& sensor_in_world, const LidarWorld& world,
               std::mt19937_64& rng, std::vector<LidarPoint>& out, const ScanOptions& options = ScanOptions());

/// Intensity model (0..255) of a return: reflectivity in [0, 1], cosine of the incidence angle, range [m].
float lidarIntensity(float reflectivity, double cos_incidence, double range_m);

}  // namespace core
}  // namespace interaction_lane_grid
