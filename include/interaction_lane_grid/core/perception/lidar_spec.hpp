#pragma once

/// @file
/// What a rotating multi-beam LiDAR is: its beam table, column timing, ranges and noise (VLP-32C, VLP-16, HDL-64E).
/// Part of the product core (the free-space stage reads the beam table, deskewing the firing times); the simulator's
/// ray caster (core/sim/lidar_model.hpp) scans with it. Units: radians, metres, seconds.

#include <cstddef>
#include <string>
#include <vector>

namespace interaction_lane_grid {
namespace core {

/// Specification of a rotating LiDAR. Column c fires at azimuth start_azimuth_rad -/+ c * azimuth_step_rad (sensor
/// frame: x forward, y left, z up; azimuth counter-clockwise from x) and time c * azimuth_step_rad / (2 pi rate).
struct LidarSpec {
  std::string name;
  std::vector<double> elevations_rad;       ///< Beam elevations, ascending: index = ring (0 = lowest beam) [rad].
  double azimuth_step_rad = 0.0;            ///< Angle between consecutive columns [rad], > 0.
  double rotation_rate_hz = 10.0;           ///< Revolutions per second [Hz], > 0.
  double min_range_m = 0.5;                 ///< Returns closer than this are dropped [m], >= 0.
  double max_range_m = 100.0;               ///< Returns farther than this are dropped [m], > min_range_m.
  double range_noise_sigma_m = 0.02;        ///< Gaussian range noise, along the beam [m], >= 0.
  double dropout_probability = 0.0;         ///< Probability that a return is lost, in [0, 1].
  std::vector<double> ring_time_offsets_s;  ///< Firing delay of each ring after its column's start [s]; empty: 0.
  bool clockwise = true;                    ///< Velodyne heads spin clockwise seen from above (azimuth decreases).
  double start_azimuth_rad = 3.14159265358979323846;  ///< Azimuth of column 0 [rad] (default: behind, the seam).

  /// Throws InvalidArgument unless every field is in its documented domain.
  void validate() const;

  std::size_t rings() const { return elevations_rad.size(); }
  /// Columns per revolution: floor(2 pi / azimuth_step_rad).
  std::size_t columns() const;
  std::size_t raysPerScan() const { return rings() * columns(); }
  /// Duration of one revolution [s].
  double sweepPeriod() const { return 1.0 / rotation_rate_hz; }
  /// Sensor-frame azimuth of column @p column [rad], not wrapped.
  double columnAzimuth(std::size_t column) const;
  /// Start time of column @p column after the scan start [s].
  double columnTime(std::size_t column) const;
  /// Firing time of one beam after the scan start [s]: column time + ring offset.
  double firingTime(std::size_t column, std::size_t ring) const;

  /// Spec from an elevation table in degrees (any order: sorted so ring 0 is the lowest beam; ring_time_offsets_s,
  /// if given, are permuted along). Throws InvalidArgument like validate().
  static LidarSpec fromDegrees(std::string name, std::vector<double> elevations_deg, double azimuth_step_deg,
                               double rotation_rate_hz, double min_range_m, double max_range_m,
                               std::vector<double> ring_time_offsets_s = {});

  /// Velodyne VLP-32C: 32 rings on its real non-uniform table (-25..+15 deg), 0.2 deg = 1800 columns at 10 Hz, 100 m.
  static LidarSpec vlp32c();
  /// Velodyne VLP-16: 16 rings -15..+15 deg every 2 deg, 0.2 deg at 10 Hz, 100 m, real laser firing order.
  static LidarSpec vlp16();
  /// Velodyne HDL-64E (approximate table): 64 rings +2..-24.9 deg, 2083 columns (~0.173 deg) at 10 Hz, 120 m.
  static LidarSpec hdl64e();
};

}  // namespace core
}  // namespace interaction_lane_grid
