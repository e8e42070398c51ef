#include "interaction_lane_grid/core/tracking.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "interaction_lane_grid/core/errors.hpp"
#include "interaction_lane_grid/core/geometry.hpp"

namespace interaction_lane_grid {
namespace core {

namespace {

constexpr double kHalfPi = 0.5 * M_PI;
// The velocity's direction is trusted to tell front from back (or to fix the axes) only below this uncertainty [rad].
constexpr double kVelocityHeadingMaxSigma = 0.35;
// Turning the box's axes by 90 deg on the velocity's word needs a velocity this sure of its direction [rad].
constexpr double kAxisResetMaxSigma = 0.1;
// Prior variance of a new heading's rate [rad^2/s^2] (0.5 rad/s: a tight urban turn).
constexpr double kInitialYawRateVariance = 0.25;
// Floor of the velocity heading noise: the velocity of a car is not exactly along its box (slip, lane change) [rad].
constexpr double kVelocityHeadingMinSigma = 1.0 * M_PI / 180.0;
// A cluster shorter than this has no usable shape for a heading (pedestrian, pole, far fragment) [m].
constexpr double kMinShapeForHeading = 1.0;
constexpr double kMinBoxSide = 0.1;  // [m]
// Gate of the L-shape heading innovation (1 dof, 99.7 %).
constexpr double kHeadingGateChi2 = 9.0;

void requireField(bool ok, const char* field, const std::string& rule) {
  if (!ok) throw InvalidArgument(std::string("TrackingParams.") + field + " " + rule);
}

bool positive(double v) { return std::isfinite(v) && v > 0.0; }

/// Detections from other sources may carry NaNs; one would poison a track's filter for good.
bool usable(const Detection& d) {
  return d.observed.centre.allFinite() && d.box.centre.allFinite() && d.viewpoint.allFinite() &&
         std::isfinite(d.observed.yaw) && std::isfinite(d.observed.length) && std::isfinite(d.observed.width) &&
         std::isfinite(d.time_offset) && std::isfinite(d.z_bottom) && std::isfinite(d.height);
}

/// Scalar Kalman update of the heading filter (state: yaw, yaw rate) with a yaw innovation.
void updateHeading(double innovation, double variance, double& yaw, double& yaw_rate, Eigen::Matrix2d& p) {
  const double s = p(0, 0) + variance;
  const Eigen::Vector2d k = p.col(0) / s;
  yaw = wrapAngle(yaw + k(0) * innovation);
  yaw_rate += k(1) * innovation;
  p -= k * p.row(0);
  p = 0.5 * (p + p.transpose()).eval();
}

}  // namespace

void TrackingParams::validate() const {
  requireField(positive(accel_sigma), "accel_sigma", "must be > 0 [m/s^2]");
  requireField(positive(position_sigma), "position_sigma", "must be > 0 [m]");
  requireField(std::isfinite(unseen_sigma_per_m) && unseen_sigma_per_m >= 0.0, "unseen_sigma_per_m",
               "must be >= 0 [m/m]");
  requireField(positive(init_velocity_sigma), "init_velocity_sigma", "must be > 0 [m/s]");
  requireField(positive(gate_chi2), "gate_chi2", "must be > 0");
  requireField(positive(max_gate_distance), "max_gate_distance", "must be > 0 [m]");
  requireField(birth_hits >= 1, "birth_hits", "must be >= 1");
  requireField(max_misses_tentative >= 1, "max_misses_tentative", "must be >= 1");
  requireField(max_misses >= 1, "max_misses", "must be >= 1");
  requireField(max_time_gap_ns > 0, "max_time_gap_ns", "must be > 0 [ns]");
  requireField(positive(moving_speed), "moving_speed", "must be > 0 [m/s]");
  requireField(std::isfinite(stopped_speed) && stopped_speed >= 0.0 && stopped_speed <= moving_speed, "stopped_speed",
               "must be in [0, moving_speed] [m/s]");
  requireField(positive(heading_speed), "heading_speed", "must be > 0 [m/s]");
  requireField(positive(fit_heading_sigma), "fit_heading_sigma", "must be > 0 [rad]");
  requireField(positive(yaw_accel_sigma), "yaw_accel_sigma", "must be > 0 [rad/s^2]");
  requireField(std::isfinite(merge_distance) && merge_distance >= 0.0, "merge_distance", "must be >= 0 [m]");
  requireField(std::isfinite(size_grow_gain) && size_grow_gain >= 0.0 && size_grow_gain <= 1.0, "size_grow_gain",
               "must be in [0, 1]");
  requireField(std::isfinite(size_shrink_gain) && size_shrink_gain >= 0.0 && size_shrink_gain <= 1.0,
               "size_shrink_gain", "must be in [0, 1]");
}

const char* toString(TrackerStatus s) {
  switch (s) {
    case TrackerStatus::Ok:
      return "ok";
    case TrackerStatus::FirstUpdate:
      return "first update";
    case TrackerStatus::ResetTimeBackwards:
      return "reset: time went backwards";
    case TrackerStatus::ResetTimeGap:
      return "reset: time gap";
  }
  return "?";
}

Tracker::Tracker(const TrackingParams& params) : params_(params) { params_.validate(); }

void Tracker::reset() {
  tracks_.clear();
  objects_.clear();
  has_stamp_ = false;
}

void Tracker::predict(Track& t, double dt) const {
  if (dt <= 0.0) return;
  t.x.head<2>() += dt * t.x.tail<2>();
  Eigen::Matrix4d f = Eigen::Matrix4d::Identity();
  f.topRightCorner<2, 2>() = dt * Eigen::Matrix2d::Identity();
  // Discrete white-noise acceleration, independent on x and y.
  const double qa = params_.accel_sigma * params_.accel_sigma;
  const double q11 = qa * dt * dt * dt * dt / 4.0, q12 = qa * dt * dt * dt / 2.0, q22 = qa * dt * dt;
  Eigen::Matrix4d q = Eigen::Matrix4d::Zero();
  q.topLeftCorner<2, 2>() = q11 * Eigen::Matrix2d::Identity();
  q.topRightCorner<2, 2>() = q12 * Eigen::Matrix2d::Identity();
  q.bottomLeftCorner<2, 2>() = q12 * Eigen::Matrix2d::Identity();
  q.bottomRightCorner<2, 2>() = q22 * Eigen::Matrix2d::Identity();
  t.p = f * t.p * f.transpose() + q;

  t.yaw = wrapAngle(t.yaw + dt * t.yaw_rate);
  Eigen::Matrix2d fy;
  fy << 1.0, dt, 0.0, 1.0;
  const double qy = params_.yaw_accel_sigma * params_.yaw_accel_sigma;
  Eigen::Matrix2d qyaw;
  qyaw << qy * dt * dt * dt * dt / 4.0, qy * dt * dt * dt / 2.0, qy * dt * dt * dt / 2.0, qy * dt * dt;
  t.yaw_p = fy * t.yaw_p * fy.transpose() + qyaw;
}

Eigen::Vector2d Tracker::boxSize(const Track& t) const {
  Eigen::Vector2d size(std::max(t.seen_length, kMinBoxSide), std::max(t.seen_width, kMinBoxSide));
  if (t.cls != ObjectClass::Unknown) {
    const Eigen::Vector3d def = defaultSize(t.cls);
    size = size.cwiseMax(def.head<2>());
  }
  return size;
}

Tracker::Measurement Tracker::measure(const Track& t, const Detection& d) const {
  Measurement m;
  m.aligned = alignBoxAxes(d.observed, t.yaw);
  const Eigen::Vector2d size = boxSize(t);
  const OrientedBox2 grown = expandBoxFromViewpoint(m.aligned, d.viewpoint, size.x(), size.y());
  m.z = grown.centre;
  // The guessed part of the box makes the centre uncertain along the axis it was grown on.
  const double sa = params_.position_sigma + params_.unseen_sigma_per_m * std::max(0.0, size.x() - m.aligned.length);
  const double sb = params_.position_sigma + params_.unseen_sigma_per_m * std::max(0.0, size.y() - m.aligned.width);
  const double c = std::cos(m.aligned.yaw), s = std::sin(m.aligned.yaw);
  Eigen::Matrix2d rot;
  rot << c, -s, s, c;
  m.r = rot * Eigen::Vector2d(sa * sa, sb * sb).asDiagonal() * rot.transpose();
  return m;
}

void Tracker::correct(Track& t, const Detection& d, const Measurement& m) const {
  // The cluster was seen time_offset after the stamp: it measures p + tau * v (H = [I, tau I]).
  const double tau = d.time_offset;
  const Eigen::Matrix<double, 2, 4> hp = t.p.topRows<2>() + tau * t.p.bottomRows<2>();
  const Eigen::Matrix2d s = hp.leftCols<2>() + tau * hp.rightCols<2>() + m.r;
  const Eigen::Matrix<double, 4, 2> k = hp.transpose() * s.inverse();
  const Eigen::Vector2d y = m.z - (t.x.head<2>() + tau * t.x.tail<2>());
  t.x += k * y;
  t.p -= k * hp;
  t.p = 0.5 * (t.p + t.p.transpose()).eval();

  correctHeading(t, d);

  // Sizes on the (possibly corrected) track axes.
  const OrientedBox2 aligned = alignBoxAxes(d.observed, t.yaw);
  auto smooth = [this](double& v, double obs) {
    v += (obs > v ? params_.size_grow_gain : params_.size_shrink_gain) * (obs - v);
  };
  smooth(t.seen_length, aligned.length);
  smooth(t.seen_width, aligned.width);
  smooth(t.height, d.height);
  t.z_bottom += 0.3 * (d.z_bottom - t.z_bottom);
  t.cls = classifyBySize(t.seen_length, t.seen_width, t.height);

  // The box model changed (axes turned, sizes grown, class changed): the same points now mean another centre, and
  // every past centre moves with it. Shift the state rather than let the next update read the step as motion.
  t.x.head<2>() += measure(t, d).z - m.z;
  ++t.hits;
  t.misses = 0;
}

void Tracker::correctHeading(Track& t, const Detection& d) const {
  // Velocity first: only it tells front from back, and when fast it fixes axes a one-sided view got wrong.
  const Eigen::Vector2d v = t.x.tail<2>();
  const double speed = v.norm();
  if (t.hits >= 2 && speed > 1e-3) {
    const Eigen::Vector2d across(-v.y() / speed, v.x() / speed);
    const double sigma = std::sqrt(std::max(0.0, across.dot(t.p.bottomRightCorner<2, 2>() * across))) / speed;
    const double heading = std::atan2(v.y(), v.x());
    if (sigma < kVelocityHeadingMaxSigma && (t.moving || speed >= params_.heading_speed)) {
      if (std::abs(wrapAngle(heading - t.yaw)) > kHalfPi) t.yaw = wrapAngle(t.yaw + M_PI);
    }
    // Small objects (pedestrians) have no shape to give a heading: their motion is all there is.
    const bool shapeless = std::max(d.observed.length, d.observed.width) < kMinShapeForHeading;
    if (sigma < kVelocityHeadingMaxSigma && (speed >= params_.heading_speed || (shapeless && t.moving))) {
      // A shapeless box has no axes worth keeping: it turns to its motion as soon as the motion is known.
      const double reset_sigma = shapeless ? kVelocityHeadingMaxSigma : kAxisResetMaxSigma;
      const bool across_axes = std::abs(wrapAngle(heading - t.yaw)) > 0.5 * kHalfPi;
      if (across_axes && sigma < reset_sigma) {
        t.yaw = heading;
        t.yaw_rate = 0.0;
        std::swap(t.seen_length, t.seen_width);
        t.yaw_p << sigma * sigma, 0.0, 0.0, kInitialYawRateVariance;
      }
      // Motion across the box's axes is not blended in (it would leave the box halfway): it waits until it is sure.
      if (!across_axes || sigma < reset_sigma) {
        const double r = std::max(sigma, kVelocityHeadingMinSigma);
        updateHeading(wrapAngle(heading - t.yaw), r * r, t.yaw, t.yaw_rate, t.yaw_p);
      }
    }
  }
  // The L-shape gives the axes (modulo 90 deg after alignment), not the direction.
  if (std::max(d.observed.length, d.observed.width) >= kMinShapeForHeading) {
    const double innovation = wrapAngle(alignBoxAxes(d.observed, t.yaw).yaw - t.yaw);
    const double r = params_.fit_heading_sigma * params_.fit_heading_sigma;
    // A fragment or a merged cluster gives a wild axis: ignore fits far outside the heading's uncertainty.
    if (innovation * innovation <= kHeadingGateChi2 * (t.yaw_p(0, 0) + r)) {
      updateHeading(innovation, r, t.yaw, t.yaw_rate, t.yaw_p);
    }
  }
}

void Tracker::startTrack(const Detection& d, int64_t stamp_ns) {
  Track t;
  t.yaw = d.observed.yaw;
  t.seen_length = d.observed.length;
  t.seen_width = d.observed.width;
  t.height = d.height;
  t.z_bottom = d.z_bottom;
  t.cls = d.cls;
  const Measurement m = measure(t, d);
  // The cluster was seen tau after the stamp, with the velocity unknown: the position at the stamp is z - tau v, so
  // its uncertainty includes tau^2 var(v) and is correlated with v. Dropping that correlation makes the second
  // update read the displacement over dt + tau2 - tau1 as one over dt + tau2 and halves the first speed estimate.
  const double tau = d.time_offset;
  const double vv = params_.init_velocity_sigma * params_.init_velocity_sigma;
  t.x << m.z, 0.0, 0.0;
  t.p.topLeftCorner<2, 2>() = m.r + tau * tau * vv * Eigen::Matrix2d::Identity();
  t.p.topRightCorner<2, 2>() = -tau * vv * Eigen::Matrix2d::Identity();
  t.p.bottomLeftCorner<2, 2>() = -tau * vv * Eigen::Matrix2d::Identity();
  t.p.bottomRightCorner<2, 2>() = vv * Eigen::Matrix2d::Identity();
  const double yaw_sigma =
      std::max(d.observed.length, d.observed.width) >= kMinShapeForHeading ? params_.fit_heading_sigma : 0.5 * kHalfPi;
  t.yaw_p << yaw_sigma * yaw_sigma, 0.0, 0.0, kInitialYawRateVariance;
  t.hits = 1;
  t.birth_ns = stamp_ns;
  tracks_.push_back(t);
}

TrackerReport Tracker::update(int64_t stamp_ns, const std::vector<Detection>& detections) {
  TrackerReport report;
  if (has_stamp_ && (stamp_ns < last_stamp_ns_ || stamp_ns - last_stamp_ns_ > params_.max_time_gap_ns)) {
    report.status = stamp_ns < last_stamp_ns_ ? TrackerStatus::ResetTimeBackwards : TrackerStatus::ResetTimeGap;
    report.cleared_tracks = tracks_.size();
    tracks_.clear();
    has_stamp_ = false;
  } else if (!has_stamp_) {
    report.status = TrackerStatus::FirstUpdate;
  }
  const double dt = has_stamp_ ? 1e-9 * static_cast<double>(stamp_ns - last_stamp_ns_) : 0.0;
  report.dt = dt;
  last_stamp_ns_ = stamp_ns;
  has_stamp_ = true;

  for (Track& t : tracks_) {
    predict(t, dt);
    t.matched = false;
  }

  // Gated candidate pairs; confirmed tracks choose first so a tentative track cannot steal a confirmed one's cluster.
  candidates_.clear();
  for (uint32_t i = 0; i < tracks_.size(); ++i) {
    const Track& t = tracks_[i];
    for (uint32_t j = 0; j < detections.size(); ++j) {
      const Detection& d = detections[j];
      if (!usable(d)) continue;
      const Eigen::Vector2d predicted = t.x.head<2>() + d.time_offset * t.x.tail<2>();
      if ((d.box.centre - predicted).norm() > params_.max_gate_distance) continue;
      const Measurement m = measure(t, d);
      const double tau = d.time_offset;
      const Eigen::Matrix<double, 2, 4> hp = t.p.topRows<2>() + tau * t.p.bottomRows<2>();
      const Eigen::Matrix2d s = hp.leftCols<2>() + tau * hp.rightCols<2>() + m.r;
      const Eigen::Vector2d y = m.z - predicted;
      if (y.norm() > params_.max_gate_distance) continue;
      const double d2 = y.dot(s.ldlt().solve(y));
      if (d2 <= params_.gate_chi2) candidates_.push_back({d2, i, j, t.id != 0});
    }
  }
  std::sort(candidates_.begin(), candidates_.end(), [](const Candidate& a, const Candidate& b) {
    return a.confirmed != b.confirmed ? a.confirmed : a.cost < b.cost;
  });
  detection_used_.assign(detections.size(), 0);
  for (const Candidate& c : candidates_) {
    Track& t = tracks_[c.track];
    if (t.matched || detection_used_[c.detection]) continue;
    t.matched = true;
    detection_used_[c.detection] = 1;
    const Detection& d = detections[c.detection];
    correct(t, d, measure(t, d));
    ++report.associated;
  }
  for (Track& t : tracks_) {
    if (!t.matched) ++t.misses;
  }
  for (uint32_t j = 0; j < detections.size(); ++j) {
    if (detection_used_[j]) continue;
    if (!usable(detections[j])) {
      ++report.ignored;
      continue;
    }
    startTrack(detections[j], stamp_ns);
    tracks_.back().matched = true;  // not a miss in this update
    ++report.created;
  }

  // Confirmation, moving flag (with hysteresis so a car at a stop does not flicker).
  for (Track& t : tracks_) {
    if (t.id == 0 && t.hits >= params_.birth_hits) {
      t.id = next_id_;
      next_id_ = next_id_ == INT32_MAX ? 1 : next_id_ + 1;
      ++report.confirmed;
    }
    const Eigen::Vector2d v = t.x.tail<2>();
    const double speed = v.norm();
    if (!t.moving && speed > params_.moving_speed) {
      const Eigen::Vector2d along = v / speed;
      const double sigma = std::sqrt(std::max(0.0, along.dot(t.p.bottomRightCorner<2, 2>() * along)));
      t.moving = speed > 2.0 * sigma;
    } else if (t.moving && speed < params_.stopped_speed) {
      t.moving = false;
    }
  }

  // Duplicates: one object split over two tracks for a while (the older, more often seen one survives).
  if (params_.merge_distance > 0.0) {
    for (std::size_t i = 0; i < tracks_.size(); ++i) {
      for (std::size_t j = i + 1; j < tracks_.size(); ++j) {
        Track& a = tracks_[i];
        Track& b = tracks_[j];
        if (a.id == 0 || b.id == 0 || a.misses == UINT32_MAX || b.misses == UINT32_MAX) continue;
        if ((a.x.head<2>() - b.x.head<2>()).norm() >= params_.merge_distance) continue;
        Track& loser = (a.hits > b.hits || (a.hits == b.hits && a.birth_ns <= b.birth_ns)) ? b : a;
        loser.misses = UINT32_MAX;  // marked for deletion below
      }
    }
  }
  const std::size_t before = tracks_.size();
  tracks_.erase(std::remove_if(tracks_.begin(), tracks_.end(),
                               [this](const Track& t) {
                                 return t.misses >= (t.id == 0 ? params_.max_misses_tentative : params_.max_misses);
                               }),
                tracks_.end());
  report.deleted = before - tracks_.size();

  publish(stamp_ns);
  return report;
}

void Tracker::publish(int64_t stamp_ns) {
  objects_.clear();
  for (const Track& t : tracks_) {
    if (t.id == 0) continue;
    TrackedObject o;
    o.id = t.id;
    o.cls = t.cls;
    const Eigen::Vector2d size = boxSize(t);
    o.box.centre = t.x.head<2>();
    o.box.yaw = t.yaw;
    o.box.length = size.x();
    o.box.width = size.y();
    o.z_bottom = t.z_bottom;
    o.height = t.height;
    o.velocity = t.x.tail<2>();
    o.yaw_rate = t.yaw_rate;
    o.covariance = t.p;
    const double seen = std::min(1.0, static_cast<double>(t.hits) / (2.0 * params_.birth_hits));
    const double fresh = 1.0 - static_cast<double>(t.misses) / static_cast<double>(params_.max_misses);
    o.quality = std::clamp(seen * fresh, 0.0, 1.0);
    o.age = 1e-9 * static_cast<double>(stamp_ns - t.birth_ns);
    o.hits = t.hits;
    o.moving = t.moving;
    objects_.push_back(o);
  }
}

}  // namespace core
}  // namespace interaction_lane_grid
