#include "interaction_lane_grid/core/perception/tracking.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <tuple>
#include <utility>

#include "interaction_lane_grid/core/common/errors.hpp"
#include "interaction_lane_grid/core/common/geometry.hpp"

namespace interaction_lane_grid {
namespace core {

namespace {

bool vulnerable(ObjectClass c) { return c == ObjectClass::Pedestrian || c == ObjectClass::TwoWheeler; }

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
// A view of an axis shorter than what was seen of it by more than this is not taken as a whole view [m].
constexpr double kWholeViewTolerance = 0.3;
// Gate of the L-shape heading innovation (1 dof, 99.7 %).
constexpr double kHeadingGateChi2 = 9.0;
// The shortest truck or bus there is [m]: a tractor unit without its trailer (cab-over, 5.7-6.2 m). A truck-class
// track wider than a van (TrackingParams::van_max_width) is surely this long, seen or not; a van is not (vans start
// at 4.4 m, and the road just beyond one is where a pedestrian steps out).
constexpr double kTruckMinLength = 5.5;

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

/// The ends of the box's axes (along, across its yaw) that face the viewpoint (+1: the positive end, -1: the
/// negative one): the corner a box grown from its seen faces is anchored at (expandBoxFromViewpoint).
std::pair<int8_t, int8_t> anchorSides(const OrientedBox2& aligned, const Point2& viewpoint) {
  const Point2 e1(std::cos(aligned.yaw), std::sin(aligned.yaw)), e2(-e1.y(), e1.x());
  const Point2 v = viewpoint - aligned.centre;
  return {static_cast<int8_t>(v.dot(e1) > 0.0 ? 1 : -1), static_cast<int8_t>(v.dot(e2) > 0.0 ? 1 : -1)};
}

}  // namespace

void TrackingParams::validate() const {
  requireField(positive(accel_sigma), "accel_sigma", "must be > 0 [m/s^2]");
  requireField(positive(position_sigma), "position_sigma", "must be > 0 [m]");
  requireField(std::isfinite(unseen_sigma_per_m) && unseen_sigma_per_m >= 0.0, "unseen_sigma_per_m",
               "must be >= 0 [m/m]");
  requireField(std::isfinite(azimuth_sigma) && azimuth_sigma >= 0.0 && azimuth_sigma <= 0.1, "azimuth_sigma",
               "must be in [0, 0.1] [rad]");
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
  auto inRange = [](double v, double lo, double hi) { return std::isfinite(v) && v >= lo && v <= hi; };
  requireField(inRange(car_length, 0.5, 30.0), "car_length", "must be in [0.5, 30] [m]");
  requireField(inRange(car_width, 0.5, 5.0), "car_width", "must be in [0.5, 5] [m]");
  requireField(inRange(truck_length, 0.5, 30.0), "truck_length", "must be in [0.5, 30] [m]");
  requireField(inRange(truck_width, 0.5, 5.0), "truck_width", "must be in [0.5, 5] [m]");
  requireField(inRange(van_length, 0.5, 30.0), "van_length", "must be in [0.5, 30] [m]");
  requireField(inRange(van_width, 0.5, 5.0), "van_width", "must be in [0.5, 5] [m]");
  requireField(inRange(van_max_width, 0.5, 5.0), "van_max_width", "must be in [0.5, 5] [m]");
  requireField(inRange(van_max_length, 0.5, 30.0), "van_max_length", "must be in [0.5, 30] [m]");
  requireField(std::isfinite(closing_view_angle) && closing_view_angle > 0.0 && closing_view_angle <= 0.25 * M_PI,
               "closing_view_angle", "must be in (0, pi/4] [rad]");
  requireField(positive(vru_moving_speed), "vru_moving_speed", "must be > 0 [m/s]");
  requireField(std::isfinite(vru_stopped_speed) && vru_stopped_speed >= 0.0 && vru_stopped_speed <= vru_moving_speed,
               "vru_stopped_speed", "must be in [0, vru_moving_speed] [m/s]");
  requireField(positive(max_pedestrian_speed), "max_pedestrian_speed", "must be > 0 [m/s]");
  requireField(std::isfinite(vru_merge_distance) && vru_merge_distance >= 0.0, "vru_merge_distance",
               "must be >= 0 [m]");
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

bool Tracker::isVan(const Track& t) const {
  // Its width seen whole: a part of a truck's rear (the rest hidden) is no van.
  return t.cls == ObjectClass::Truck && t.width_closed && t.seen_width <= params_.van_max_width &&
         t.seen_length <= params_.van_max_length;
}

Eigen::Vector2d Tracker::priorSize(const Track& t) const {
  switch (t.cls) {
    case ObjectClass::Car:
      return {params_.car_length, params_.car_width};
    case ObjectClass::Truck:
      if (isVan(t)) return {params_.van_length, params_.van_width};
      return {params_.truck_length, params_.truck_width};
    case ObjectClass::Unknown:
      return {kMinBoxSide, kMinBoxSide};
    default:
      return defaultSize(t.cls).head<2>();
  }
}

void Tracker::nearEnds(Track& t, const Point2& viewpoint) {
  const Point2 e1(std::cos(t.yaw), std::sin(t.yaw));
  t.near_along = (viewpoint - t.x.head<2>()).dot(e1) >= 0.0 ? 1.0 : -1.0;
}

bool Tracker::dropsLengthPrior(const Track& t) { return t.length_closed && t.cls == ObjectClass::Truck; }

Eigen::Vector2d Tracker::boxSize(const Track& t) const {
  Eigen::Vector2d size(std::max(t.seen_length, kMinBoxSide), std::max(t.seen_width, kMinBoxSide));
  // The prior stands for the part not seen: a truck's or bus's length seen end to end is what was seen (they are 8
  // to 18 m long). The other priors stay floors: widths vary little within a class (cars 1.6-2.0 m, trucks 2.5-2.6
  // m), cars' lengths little more (3.5-5.2 m), and at range a face's last returns end short of its edges, so a car
  // "seen whole" would be shorter than it is (Occupied cells lost at its ends).
  const Eigen::Vector2d prior = priorSize(t);
  if (!dropsLengthPrior(t)) size.x() = std::max(size.x(), prior.x());
  size.y() = std::max(size.y(), prior.y());
  return size;
}

Eigen::Matrix<bool, 2, 1> Tracker::seenWhole(const OrientedBox2& aligned, const Point2& viewpoint) const {
  // A face of a box is seen whole from anywhere in front of its plane (unless something else hides it): the length
  // is seen end to end when a side face was in view, the width when an end face was. Required: the sensor clearly
  // off the face's plane, and the face's far end not at too grazing an angle (the returns thin out there).
  const Point2 e1(std::cos(aligned.yaw), std::sin(aligned.yaw)), e2(-e1.y(), e1.x());
  const Point2 v = viewpoint - aligned.centre;
  const double tan_min = std::tan(params_.closing_view_angle);
  auto seesWhole = [&](double off_plane, double far_end) { return off_plane > 0.3 && off_plane >= tan_min * far_end; };
  const double side_off = std::abs(v.dot(e2)) - 0.5 * aligned.width;
  const double end_off = std::abs(v.dot(e1)) - 0.5 * aligned.length;
  return {seesWhole(side_off, std::abs(v.dot(e1)) + 0.5 * aligned.length),
          seesWhole(end_off, std::abs(v.dot(e2)) + 0.5 * aligned.width)};
}

Eigen::Matrix<bool, 2, 1> Tracker::wholeView(const Track& t, const OrientedBox2& aligned,
                                             const Point2& viewpoint) const {
  Eigen::Matrix<bool, 2, 1> whole = seenWhole(aligned, viewpoint);
  // A view that shows less than was seen before is not whole whatever its angle: something hid a part, or the
  // returns thinned out towards the far end and the clusterer dropped them.
  whole(0) = whole(0) && aligned.length >= t.seen_length - kWholeViewTolerance;
  whole(1) = whole(1) && aligned.width >= t.seen_width - kWholeViewTolerance;
  return whole;
}

Tracker::Measurement Tracker::measure(const Track& t, const Detection& d) const {
  Measurement m;
  m.aligned = alignBoxAxes(d.observed, t.yaw);
  // The box grows to hold what this scan saw: the largest extent consistent with the points. A length this scan
  // showed whole replaces the prior (correct() closes it), so the box shrinks to it here already.
  const Eigen::Vector2d before = boxSize(t);
  const Eigen::Matrix<bool, 2, 1> whole = wholeView(t, m.aligned, d.viewpoint);
  Eigen::Vector2d size = before.cwiseMax(Eigen::Vector2d(m.aligned.length, m.aligned.width));
  if (whole(0) && t.cls == ObjectClass::Truck) size.x() = std::max({t.seen_length, m.aligned.length, kMinBoxSide});
  const OrientedBox2 grown = expandBoxFromViewpoint(m.aligned, d.viewpoint, size.x(), size.y());
  m.z = grown.centre;
  const double c = std::cos(m.aligned.yaw), s = std::sin(m.aligned.yaw);
  const Point2 e1(c, s), e2(-s, c);
  // The track's box grows away from the sensor: its centre moves with the far sides, the seen corner stays (the
  // state is moved before the update, so growth is no innovation and no velocity).
  const Point2 v = d.viewpoint - m.aligned.centre;
  m.shift = (v.dot(e1) > 0.0 ? -0.5 : 0.5) * (size.x() - before.x()) * e1 +
            (v.dot(e2) > 0.0 ? -0.5 : 0.5) * (size.y() - before.y()) * e2;
  if (t.cls == ObjectClass::Pedestrian && v.norm() > 1e-6) {
    // A person is about round: the points lie on the near side, the centre half the unseen depth of the box (the
    // class prior) behind them along the line of sight. Growing corner-wise would flip sides as a walker crosses the
    // sensor's bearing (an axis nearly across the line of sight), a 0.2 m jump read as speed. (Half the body's depth,
    // 0.3 m, instead of the box's was tried: on the vm03 scenarios fewer scans had every truth cell Occupied, 83 %
    // against 88 %.)
    const Point2 los = -v.normalized();
    const double seen_depth = std::abs(los.dot(e1)) * m.aligned.length + std::abs(los.dot(e2)) * m.aligned.width;
    const double full_depth = std::abs(los.dot(e1)) * size.x() + std::abs(los.dot(e2)) * size.y();
    m.z = m.aligned.centre + 0.5 * std::max(0.0, full_depth - seen_depth) * los;
    m.shift.setZero();
  }
  // The guessed part of the box makes the centre uncertain along the axis it was grown on; an axis seen end to end
  // before has a known size, so only the seen edge's noise counts. So does an axis grown from the same end as in the
  // track's last update: the guessed part then moves with the seen face, an offset of the centre that stays from
  // scan to scan (any change of the size is moved out of the state: shift), not noise; counting it as noise in
  // every scan hid the motion of a car seen from behind (issue 15: a car 25 m ahead at 6 m/s, its length 4 m
  // guessed, had a velocity sigma of 7.6 m/s when confirmed and was flagged moving only at its sixth scan, its
  // Safety area missing meanwhile). Only a new anchor (a new track, the sensor past the box's end or side) moves
  // the centre by the guess's error. A pedestrian's centre is not grown from a corner (above): its guess stays.
  const std::pair<int8_t, int8_t> sides = anchorSides(m.aligned, d.viewpoint);
  const bool corner = t.cls != ObjectClass::Pedestrian;
  const bool same_a = corner && t.anchor_a == sides.first, same_b = corner && t.anchor_b == sides.second;
  const double guess_a = t.length_closed || same_a ? 0.0 : std::max(0.0, size.x() - m.aligned.length);
  const double guess_b = t.width_closed || same_b ? 0.0 : std::max(0.0, size.y() - m.aligned.width);
  const double sa = params_.position_sigma + params_.unseen_sigma_per_m * guess_a;
  const double sb = params_.position_sigma + params_.unseen_sigma_per_m * guess_b;
  Eigen::Matrix2d rot;
  rot << c, -s, s, c;
  m.r = rot * Eigen::Vector2d(sa * sa, sb * sb).asDiagonal() * rot.transpose();
  // Across the line of sight the returns are range x azimuth step apart: a far face's ends, and so its centre, move
  // by that much as returns come and go (a car's rear at 95 m seen 0.6, then 1.2 m wide).
  const double range = v.norm();
  if (range > 1e-6 && params_.azimuth_sigma > 0.0) {
    const Point2 across(-v.y() / range, v.x() / range);
    const double sc = range * params_.azimuth_sigma;
    m.r += sc * sc * across * across.transpose();
  }
  return m;
}

void Tracker::correct(Track& t, const Detection& d, const Measurement& m) const {
  // Growth first (seen corner fixed), then the filter update against the grown box.
  t.x.head<2>() += m.shift;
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
  auto smooth = [this](double& v, double obs, bool may_shrink) {
    if (obs > v || may_shrink) v += (obs > v ? params_.size_grow_gain : params_.size_shrink_gain) * (obs - v);
  };
  // A view of part of an axis is only a lower bound of its size: it shrinks the size only when it showed it whole.
  const Eigen::Matrix<bool, 2, 1> whole = wholeView(t, aligned, d.viewpoint);
  smooth(t.seen_length, aligned.length, whole(0));
  smooth(t.seen_width, aligned.width, whole(1));
  smooth(t.height, d.height, true);
  t.length_closed = t.length_closed || whole(0);
  t.width_closed = t.width_closed || whole(1);
  t.z_bottom += 0.3 * (d.z_bottom - t.z_bottom);
  // Trucks do not shrink into cars: a truck stays one when a scan shows less of it.
  ObjectClass cls = classifyBySize(t.seen_length, t.seen_width, t.height);
  // Nobody walks this fast: a pedestrian-sized track this fast is a cyclist seen end-on (its length unseen), and
  // stays a two-wheeler while it keeps that size (it may stop at a light).
  if (cls == ObjectClass::Pedestrian) {
    // Surely that fast: 2 sigma above the limit (a new track's velocity is a guess).
    const Eigen::Vector2d v = t.x.tail<2>();
    const double speed = v.norm();
    const double sigma =
        speed > 1e-6 ? std::sqrt(std::max(0.0, (v / speed).dot(t.p.bottomRightCorner<2, 2>() * (v / speed)))) : 0.0;
    t.too_fast_to_walk = t.too_fast_to_walk || speed - 2.0 * sigma > params_.max_pedestrian_speed;
    if (t.too_fast_to_walk) cls = ObjectClass::TwoWheeler;
  }
  if (t.cls != ObjectClass::Truck || cls == ObjectClass::Truck) t.cls = cls;

  // The box model changed (axes turned, sizes grown, the prior dropped, class changed): the same points now mean
  // another centre, and every past centre moves with it. Shift the state rather than let the next update read the
  // step as motion.
  t.x.head<2>() += measure(t, d).z - m.z;
  std::tie(t.anchor_a, t.anchor_b) = anchorSides(alignBoxAxes(d.observed, t.yaw), d.viewpoint);
  nearEnds(t, d.viewpoint);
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
  const Eigen::Matrix<bool, 2, 1> whole = seenWhole(d.observed, d.viewpoint);
  t.length_closed = whole(0);
  t.width_closed = whole(1);
  const Measurement m = measure(t, d);
  // The cluster was seen tau after the stamp, with the velocity unknown: the position at the stamp is z - tau v, so
  // its uncertainty includes tau^2 var(v) and is correlated with v. Dropping that correlation makes the second
  // update read the displacement over dt + tau2 - tau1 as one over dt + tau2 and halves the first speed estimate.
  const double tau = d.time_offset;
  const double vv = params_.init_velocity_sigma * params_.init_velocity_sigma;
  t.x << m.z, 0.0, 0.0;
  nearEnds(t, d.viewpoint);
  t.p.topLeftCorner<2, 2>() = m.r + tau * tau * vv * Eigen::Matrix2d::Identity();
  t.p.topRightCorner<2, 2>() = -tau * vv * Eigen::Matrix2d::Identity();
  t.p.bottomLeftCorner<2, 2>() = -tau * vv * Eigen::Matrix2d::Identity();
  t.p.bottomRightCorner<2, 2>() = vv * Eigen::Matrix2d::Identity();
  const double yaw_sigma =
      std::max(d.observed.length, d.observed.width) >= kMinShapeForHeading ? params_.fit_heading_sigma : 0.5 * kHalfPi;
  t.yaw_p << yaw_sigma * yaw_sigma, 0.0, 0.0, kInitialYawRateVariance;
  std::tie(t.anchor_a, t.anchor_b) = anchorSides(alignBoxAxes(d.observed, t.yaw), d.viewpoint);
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
      const Eigen::Vector2d y = m.z - (predicted + m.shift);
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
    const bool vru = vulnerable(t.cls);
    const double moving_speed = vru ? params_.vru_moving_speed : params_.moving_speed;
    const double stopped_speed = vru ? params_.vru_stopped_speed : params_.stopped_speed;
    if (!t.moving && speed > moving_speed) {
      const Eigen::Vector2d along = v / speed;
      const double sigma = std::sqrt(std::max(0.0, along.dot(t.p.bottomRightCorner<2, 2>() * along)));
      t.moving = speed > 2.0 * sigma;
    } else if (t.moving && speed < stopped_speed) {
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
        // People walking side by side are two, closer than a car's duplicate tracks ever are.
        const double merge =
            vulnerable(a.cls) && vulnerable(b.cls) ? params_.vru_merge_distance : params_.merge_distance;
        if ((a.x.head<2>() - b.x.head<2>()).norm() >= merge) continue;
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
    // The part vouched for: a truck's (van's, bus's) length not seen end to end is the length seen (a truck's at
    // least the shortest truck's, kTruckMinLength), at the end the sensor saw; the prior beyond it is a guess that
    // may be empty road (a van under a 10 m truck prior hid the crosswalk ramp a pedestrian came out of, issue 15).
    // Widths and a car's length are floors of the class's sizes (cars 3.5-5.2 m, widths within 0.2-0.4 m): whole.
    o.seen_length = size.x();
    o.seen_width = size.y();
    const double sure = isVan(t) ? t.seen_length : std::max(t.seen_length, kTruckMinLength);
    if (t.cls == ObjectClass::Truck && !t.length_closed && sure < size.x()) {
      o.seen_length = std::max(sure, kMinBoxSide);
      o.seen_offset.x() = t.near_along * 0.5 * (size.x() - o.seen_length);
    }
    objects_.push_back(o);
  }
}

}  // namespace core
}  // namespace interaction_lane_grid
