#include "interaction_lane_grid/core/sim/lidar_model.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <utility>

#include "interaction_lane_grid/core/common/errors.hpp"

namespace interaction_lane_grid {
namespace core {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kTwoPi = 2.0 * kPi;

void require(bool ok, const std::string& message) {
  if (!ok) throw InvalidArgument(message);
}

/// Uniform in [0, 1) from one 64-bit draw (53 bits: every double exactly representable).
double unitUniform(std::uint64_t bits) { return static_cast<double>(bits >> 11) * (1.0 / 9007199254740992.0); }

/// Standard normal from two draws (Box-Muller), written out so the sequence does not depend on the standard library's
/// distribution implementation.
double standardNormal(std::uint64_t bits1, std::uint64_t bits2) {
  const double u1 = 1.0 - unitUniform(bits1);  // (0, 1]: log is finite
  const double u2 = unitUniform(bits2);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(kTwoPi * u2);
}

}  // namespace

// ---------------------------------------------------------------- poses

SensorPoseAtTime staticPose(const Eigen::Isometry3d& sensor_in_world) {
  return [sensor_in_world](double) { return sensor_in_world; };
}

SensorPoseAtTime linearSweep(const Eigen::Isometry3d& start, const Eigen::Isometry3d& end, double duration_s) {
  require(std::isfinite(duration_s) && duration_s > 0.0, "linearSweep: duration must be > 0");
  const Eigen::Quaterniond q0(start.rotation());
  const Eigen::Quaterniond q1(end.rotation());
  const Eigen::Vector3d p0 = start.translation();
  const Eigen::Vector3d p1 = end.translation();
  return [q0, q1, p0, p1, duration_s](double t_s) {
    const double s = std::clamp(t_s / duration_s, 0.0, 1.0);
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = q0.slerp(s, q1).toRotationMatrix();
    pose.translation() = (1.0 - s) * p0 + s * p1;
    return pose;
  };
}

Eigen::Isometry3d planarPose(double x_m, double y_m, double z_m, double yaw_rad) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = Eigen::Vector3d(x_m, y_m, z_m);
  pose.linear() = Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return pose;
}

Eigen::Isometry3d LidarMount::baseToSensor() const {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = Eigen::Vector3d(x_m, y_m, z_m);
  pose.linear() =
      (Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch_rad, Eigen::Vector3d::UnitY()) *
       Eigen::AngleAxisd(roll_rad, Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  return pose;
}

float lidarIntensity(float reflectivity, double cos_incidence, double range_m) {
  // Lambertian-ish with a floor (no surface is a perfect absorber at grazing incidence), fading with range.
  const double c = std::clamp(std::fabs(cos_incidence), 0.0, 1.0);
  const double value = 255.0 * reflectivity * (0.2 + 0.8 * c) * std::exp(-std::max(0.0, range_m) / 80.0);
  return static_cast<float>(std::clamp(value, 0.0, 255.0));
}

// ---------------------------------------------------------------- scan

ScanStats scan(const LidarSpec& spec, const SensorPoseAtTime& pose_at_time, const LidarWorld& world,
               std::mt19937_64& rng, std::vector<LidarPoint>& out, const ScanOptions& options) {
  spec.validate();
  require(static_cast<bool>(pose_at_time), "scan: empty pose callback");
  const std::size_t n_cols = spec.columns();
  const std::size_t n_rings = spec.rings();

  std::vector<double> cos_e(n_rings);
  std::vector<double> sin_e(n_rings);
  std::vector<float> ring_offset(n_rings, 0.0f);
  for (std::size_t r = 0; r < n_rings; ++r) {
    cos_e[r] = std::cos(spec.elevations_rad[r]);
    sin_e[r] = std::sin(spec.elevations_rad[r]);
    if (!spec.ring_time_offsets_s.empty()) ring_offset[r] = static_cast<float>(spec.ring_time_offsets_s[r]);
  }

  // Column frames first: the broad phase needs the disc holding every origin of the sweep.
  struct Column {
    Eigen::Vector3d origin;
    Eigen::Vector3d u;  // world direction of the column's horizontal (sensor-frame) beam
    Eigen::Vector3d w;  // world direction of the sensor z axis
    double cos_a, sin_a, time;
    double az_lo, az_span;  // world azimuth interval of the column's beams
  };
  std::vector<Column> cols(n_cols);
  Eigen::Vector2d lo_xy = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector2d hi_xy = -lo_xy;
  for (std::size_t c = 0; c < n_cols; ++c) {
    Column& col = cols[c];
    col.time = spec.columnTime(c);
    const Eigen::Isometry3d pose = pose_at_time(col.time);
    require(pose.matrix().allFinite(), "scan: non-finite sensor pose");
    const double a = spec.columnAzimuth(c);
    col.cos_a = std::cos(a);
    col.sin_a = std::sin(a);
    col.origin = pose.translation();
    col.u = pose.linear() * Eigen::Vector3d(col.cos_a, col.sin_a, 0.0);
    col.w = pose.linear().col(2);
    // The horizontal projection of a column's beams turns monotonically with elevation (a linear image of a
    // half-circle), so the lowest and highest beams bound it.
    const Eigen::Vector3d d_lo = cos_e.front() * col.u + sin_e.front() * col.w;
    const Eigen::Vector3d d_hi = cos_e.back() * col.u + sin_e.back() * col.w;
    if (d_lo.head<2>().norm() < 1e-9 || d_hi.head<2>().norm() < 1e-9) {
      col.az_lo = 0.0;
      col.az_span = kTwoPi;  // a vertical beam: every azimuth
    } else {
      const double a_lo = std::atan2(d_lo.y(), d_lo.x());
      const double delta = std::remainder(std::atan2(d_hi.y(), d_hi.x()) - a_lo, kTwoPi);
      col.az_lo = (delta >= 0.0 ? a_lo : a_lo + delta) - 1e-9;
      col.az_span = std::fabs(delta) + 2e-9;
    }
    lo_xy = lo_xy.cwiseMin(col.origin.head<2>());
    hi_xy = hi_xy.cwiseMax(col.origin.head<2>());
  }
  const Eigen::Vector2d centre = 0.5 * (lo_xy + hi_xy);
  double radius = 0.0;
  for (const Column& col : cols) radius = std::max(radius, (col.origin.head<2>() - centre).norm());
  SweepRayCaster caster(world, centre, radius, spec.sweepPeriod());

  const double sigma = spec.range_noise_sigma_m;
  // Cast a little beyond max range: noise may bring a farther surface back inside.
  const double cast_range = spec.max_range_m + 6.0 * sigma;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  ScanStats stats;
  stats.rays = n_cols * n_rings;
  out.clear();
  out.reserve(stats.rays);
  RayHit hit;
  for (std::size_t c = 0; c < n_cols; ++c) {
    const Column& col = cols[c];
    caster.beginColumn(col.origin, col.az_lo, col.az_span, col.time);
    const float col_time = static_cast<float>(col.time);
    for (std::size_t r = 0; r < n_rings; ++r) {
      // Fixed number of draws per ray: the random stream stays aligned whatever the scene.
      const std::uint64_t bits_drop = rng();
      const std::uint64_t bits_n1 = rng();
      const std::uint64_t bits_n2 = rng();
      const Eigen::Vector3d dir = cos_e[r] * col.u + sin_e[r] * col.w;
      bool valid = false;
      double range = 0.0;
      if (caster.cast(dir, cast_range, &hit)) {
        range = hit.range_m + (sigma > 0.0 ? sigma * standardNormal(bits_n1, bits_n2) : 0.0);
        if (range < spec.min_range_m || range > spec.max_range_m) {
          ++stats.misses;
        } else if (unitUniform(bits_drop) < spec.dropout_probability) {
          ++stats.dropouts;
        } else {
          valid = true;
        }
      } else {
        ++stats.misses;
      }
      if (!valid && !options.organized) continue;
      // Value-initialised in place: padding bytes are zero, so equal scans are byte-identical.
      LidarPoint& p = out.emplace_back();
      p.ring = static_cast<std::uint16_t>(r);
      p.time = col_time + ring_offset[r];
      if (valid) {
        ++stats.points;
        const double horizontal = range * cos_e[r];
        p.x = static_cast<float>(horizontal * col.cos_a);
        p.y = static_cast<float>(horizontal * col.sin_a);
        p.z = static_cast<float>(range * sin_e[r]);
        p.intensity = lidarIntensity(hit.reflectivity, hit.normal.dot(dir), range);
        p.label = hit.label;
        p.object_id = hit.object_id;
      } else {
        p.x = p.y = p.z = nan;
      }
    }
  }
  return stats;
}

ScanStats scan(const LidarSpec& spec, const Eigen::Isometry3d& sensor_in_world, const LidarWorld& world,
               std::mt19937_64& rng, std::vector<LidarPoint>& out, const ScanOptions& options) {
  return scan(spec, staticPose(sensor_in_world), world, rng, out, options);
}

}  // namespace core
}  // namespace interaction_lane_grid
