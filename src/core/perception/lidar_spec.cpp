#include "interaction_lane_grid/core/perception/lidar_spec.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>
#include <utility>
#include <vector>

#include "interaction_lane_grid/core/common/errors.hpp"

namespace interaction_lane_grid {
namespace core {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kTwoPi = 2.0 * kPi;
constexpr double kDegToRad = kPi / 180.0;

void require(bool ok, const std::string& message) {
  if (!ok) throw InvalidArgument(message);
}

}  // namespace

// ---------------------------------------------------------------- spec

void LidarSpec::validate() const {
  const std::string who = "LidarSpec '" + name + "': ";
  require(!elevations_rad.empty(), who + "empty elevation table");
  require(elevations_rad.size() <= std::numeric_limits<std::uint16_t>::max(), who + "too many rings");
  for (std::size_t i = 0; i < elevations_rad.size(); ++i) {
    const double e = elevations_rad[i];
    require(std::isfinite(e) && std::fabs(e) < 0.5 * kPi, who + "elevations must be finite, within (-90, 90) deg");
    require(i == 0 || e >= elevations_rad[i - 1], who + "elevations must be ascending (ring 0 = lowest beam)");
  }
  require(std::isfinite(azimuth_step_rad) && azimuth_step_rad > 0.0 && azimuth_step_rad <= kTwoPi,
          who + "azimuth step must be in (0, 2 pi]");
  require(std::isfinite(rotation_rate_hz) && rotation_rate_hz > 0.0, who + "rotation rate must be > 0");
  require(std::isfinite(min_range_m) && min_range_m >= 0.0, who + "min range must be >= 0");
  require(std::isfinite(max_range_m) && max_range_m > 0.0 && max_range_m > min_range_m,
          who + "max range must be > 0 and > min range");
  require(std::isfinite(range_noise_sigma_m) && range_noise_sigma_m >= 0.0, who + "range noise sigma must be >= 0");
  require(std::isfinite(dropout_probability) && dropout_probability >= 0.0 && dropout_probability <= 1.0,
          who + "dropout probability must be in [0, 1]");
  require(ring_time_offsets_s.empty() || ring_time_offsets_s.size() == elevations_rad.size(),
          who + "ring time offsets: one per ring or none");
  for (double t : ring_time_offsets_s) require(std::isfinite(t) && t >= 0.0, who + "ring time offsets must be >= 0");
  require(std::isfinite(start_azimuth_rad), who + "start azimuth must be finite");
}

std::size_t LidarSpec::columns() const {
  return static_cast<std::size_t>(std::floor(kTwoPi / azimuth_step_rad + 1e-9));
}

double LidarSpec::columnAzimuth(std::size_t column) const {
  const double delta = static_cast<double>(column) * azimuth_step_rad;
  return clockwise ? start_azimuth_rad - delta : start_azimuth_rad + delta;
}

double LidarSpec::columnTime(std::size_t column) const {
  return static_cast<double>(column) * azimuth_step_rad / (kTwoPi * rotation_rate_hz);
}

double LidarSpec::firingTime(std::size_t column, std::size_t ring) const {
  return columnTime(column) + (ring_time_offsets_s.empty() ? 0.0 : ring_time_offsets_s.at(ring));
}

LidarSpec LidarSpec::fromDegrees(std::string name, std::vector<double> elevations_deg, double azimuth_step_deg,
                                 double rotation_rate_hz, double min_range_m, double max_range_m,
                                 std::vector<double> ring_time_offsets_s) {
  require(ring_time_offsets_s.empty() || ring_time_offsets_s.size() == elevations_deg.size(),
          "LidarSpec::fromDegrees: ring time offsets: one per ring or none");
  std::vector<std::size_t> order(elevations_deg.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return elevations_deg[a] < elevations_deg[b]; });
  LidarSpec spec;
  spec.name = std::move(name);
  for (std::size_t i : order) {
    spec.elevations_rad.push_back(elevations_deg[i] * kDegToRad);
    if (!ring_time_offsets_s.empty()) spec.ring_time_offsets_s.push_back(ring_time_offsets_s[i]);
  }
  spec.azimuth_step_rad = azimuth_step_deg * kDegToRad;
  spec.rotation_rate_hz = rotation_rate_hz;
  spec.min_range_m = min_range_m;
  spec.max_range_m = max_range_m;
  spec.validate();
  return spec;
}

LidarSpec LidarSpec::vlp32c() {
  // VLP-32C user manual table. Firing offsets inside a column (pairs every 2.304 us) are left at 0: they move a
  // point by ~1 mm at 20 m/s.
  return fromDegrees("VLP-32C", {-25.0, -15.639, -11.31, -8.843, -7.254, -6.148, -5.333, -4.667, -4.0,   -3.667, -3.333,
                                 -3.0,  -2.667,  -2.333, -2.0,   -1.667, -1.333, -1.0,   -0.667, -0.333, 0.0,    0.333,
                                 0.667, 1.0,     1.333,  1.667,  2.333,  3.333,  4.667,  7.0,    10.333, 15.0},
                     0.2, 10.0, 0.5, 100.0);
}

LidarSpec LidarSpec::vlp16() {
  // Lasers fire in id order every 2.304 us; id 2k is -15 + 2k deg, id 2k+1 is +1 + 2k deg.
  std::vector<double> elevations;
  std::vector<double> offsets;
  for (int id = 0; id < 16; ++id) {
    elevations.push_back(id % 2 == 0 ? -15.0 + id : id);
    offsets.push_back(id * 2.304e-6);
  }
  return fromDegrees("VLP-16", elevations, 0.2, 10.0, 0.5, 100.0, offsets);
}

LidarSpec LidarSpec::hdl64e() {
  // Approximate table (no per-unit calibration): upper block 32 beams from +2 deg down by 1/3 deg, lower block 32
  // beams from -8.87 to -24.9 deg evenly; 2083 columns per revolution at 10 Hz (~0.173 deg), ~133k rays.
  std::vector<double> elevations;
  for (int i = 0; i < 32; ++i) elevations.push_back(2.0 - i / 3.0);
  for (int i = 0; i < 32; ++i) elevations.push_back(-8.87 - i * (24.9 - 8.87) / 31.0);
  return fromDegrees("HDL-64E", elevations, 360.0 / 2083.0, 10.0, 0.9, 120.0);
}

}  // namespace core
}  // namespace interaction_lane_grid
