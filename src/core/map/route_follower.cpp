#include "interaction_lane_grid/core/map/route_follower.hpp"

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include "interaction_lane_grid/core/common/errors.hpp"

namespace interaction_lane_grid {
namespace core {

void EgoLaneParams::validate() const {
  if (!(max_heading_error > 0.0 && max_heading_error <= M_PI)) {
    throw InvalidArgument("ego lane: max_heading_error must be in (0, pi] rad, got " +
                          std::to_string(max_heading_error));
  }
  if (!(hysteresis >= 0.0 && hysteresis <= kMaxEgoLaneHysteresis)) {
    throw InvalidArgument("ego lane: hysteresis must be in [0, " + std::to_string(kMaxEgoLaneHysteresis) + "] m, got " +
                          std::to_string(hysteresis));
  }
}

void RouteFollowerParams::validate() const {
  ego.validate();
  if (!(routing.lane_change_penalty >= 0.0) || !std::isfinite(routing.lane_change_penalty)) {
    throw InvalidArgument("route follower: lane_change_penalty must be finite and >= 0 m, got " +
                          std::to_string(routing.lane_change_penalty));
  }
  const auto& oncoming = routing.oncoming_lane_change_penalty;
  if (oncoming && (!(*oncoming >= 0.0) || !std::isfinite(*oncoming))) {
    throw InvalidArgument("route follower: oncoming_lane_change_penalty must be finite and >= 0 m, got " +
                          std::to_string(*oncoming));
  }
}

double distanceToPolygon(const Ring2& ring, const Point2& p) {
  if (ring.size() < 3) return ring.empty() ? 1e300 : (ring.front() - p).norm();
  if (pointInRing(ring, p)) return 0.0;
  double best2 = 1e300;
  for (std::size_t i = 0, j = ring.size() - 1; i < ring.size(); j = i++) {
    const Point2 d = ring[i] - ring[j];
    const double l2 = d.squaredNorm();
    const double t = l2 > 0.0 ? std::clamp((p - ring[j]).dot(d) / l2, 0.0, 1.0) : 0.0;
    best2 = std::min(best2, (ring[j] + t * d - p).squaredNorm());
  }
  return std::sqrt(best2);
}

namespace {

/// The ego on lane l, within `margin` of its polygon (0: inside it) and heading along it (the other way when
/// `against`)?
bool onLane(const Lane& l, bool against, const Point2& ego, double yaw, double margin, double max_heading_error,
            EgoLaneMatch* m) {
  if (!l.vehicle || l.centerline.size() < 2 || !l.bbox.contains(ego, margin)) return false;
  const bool inside = pointInRing(l.polygon, ego);
  if (!inside && (margin <= 0.0 || distanceToPolygon(l.polygon, ego) > margin)) return false;
  const PolylineProjection pr = l.centerline.project(ego);
  const double heading = l.centerline.headingAt(pr.s) + (against ? M_PI : 0.0);
  if (std::abs(wrapAngle(yaw - heading)) > max_heading_error) return false;
  m->lane = l.id;
  m->s = std::clamp(pr.s, 0.0, l.length());
  m->lateral = pr.lateral;
  m->route_step.reset();
  m->kept = !inside;
  return true;
}

}  // namespace

std::optional<EgoLaneMatch> matchEgoLane(const LaneMap& map, const Route* route, const Point2& ego, double yaw,
                                         std::optional<LaneId> previous, const EgoLaneParams& params) {
  params.validate();
  if (!ego.allFinite() || !std::isfinite(yaw)) return std::nullopt;
  const std::size_t n = route != nullptr ? route->steps.size() : 0;
  std::optional<std::size_t> prev_step;
  for (std::size_t i = 0; previous && i < n; ++i) {
    if (route->steps[i].lane == *previous) {
      prev_step = i;
      break;
    }
  }
  EgoLaneMatch m;
  // 1. Route lanes containing the ego, from the step matched last onwards (the route is driven forwards).
  const std::size_t from = prev_step.value_or(0);
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = (from + k) % n;
    const Lane* l = map.find(route->steps[i].lane);
    if (l != nullptr && onLane(*l, drivenAgainst(route->steps[i].via), ego, yaw, 0.0, params.max_heading_error, &m)) {
      m.route_step = i;
      return m;
    }
  }
  // 2. The lane matched last, while the ego stays near it.
  if (previous) {
    const Lane* l = map.find(*previous);
    const bool against = prev_step && drivenAgainst(route->steps[*prev_step].via);
    if (l != nullptr && onLane(*l, against, ego, yaw, params.hysteresis, params.max_heading_error, &m)) {
      m.route_step = prev_step;
      return m;
    }
  }
  // 3. The map.
  const std::optional<LaneMap::Match> mp = map.matchPose(ego, yaw, params.max_heading_error);
  if (!mp) return std::nullopt;
  m.lane = mp->lane;
  m.s = mp->s;
  m.lateral = mp->lateral;
  m.route_step.reset();
  m.kept = false;
  return m;
}

RouteFollower::RouteFollower(const RouteFollowerParams& params) : params_(params) { params_.validate(); }

void RouteFollower::setGoal(LaneId goal) {
  goal_ = goal;
  if (route_) {
    // The lanes driven stay known to the next route (the path behind the ego follows them).
    Route carried;
    carried.passed = route_->passed;
    if (!route_->steps.empty()) rememberPassed(carried, route_->steps.front().lane);
    carried_passed_ = std::move(carried.passed);
  }
  route_.reset();
}

void RouteFollower::setRoute(Route route) {
  if (route.steps.empty()) throw InvalidArgument("RouteFollower::setRoute: the route has no steps");
  goal_ = route.steps.back().lane;
  route_ = std::move(route);
}

RouteFollower::Result RouteFollower::update(const LaneMap& map, const Point2& ego, double yaw) {
  Result r;
  const std::optional<LaneId> previous = ego_ ? std::optional<LaneId>(ego_->lane) : std::nullopt;
  ego_ = matchEgoLane(map, route_ ? &*route_ : nullptr, ego, yaw, previous, params_.ego);
  if (!goal_) {
    r.status = Status::NoGoal;
    r.message = "no goal";
    return r;
  }
  if (!ego_) {
    // The route stays: a pose off the map for a moment (localisation) must not lose it.
    r.status = Status::EgoOffMap;
    r.message = "the ego at (" + std::to_string(ego.x()) + ", " + std::to_string(ego.y()) +
                ") is on no vehicle lane in its direction";
    return r;
  }
  if (route_ && ego_->route_step) {
    advanceRouteTo(map, *route_, *ego_->route_step, ego_->s);
    ego_->route_step = 0;
    r.status = Status::Ok;
    r.message = "route of " + std::to_string(route_->steps.size()) + " lanes";
    return r;
  }
  // Off the route, or none yet: plan from the ego's lane, keeping the lanes driven.
  Route driven;
  driven.passed = route_ ? route_->passed : carried_passed_;
  if (route_ && !route_->steps.empty()) rememberPassed(driven, route_->steps.front().lane);
  if (previous && *previous != ego_->lane) rememberPassed(driven, *previous);
  RouteFailure why;
  route_ = planRoute(map, ego_->lane, *goal_, params_.routing, ego_->s, &why);
  if (!route_) {
    carried_passed_ = std::move(driven.passed);
    r.status = Status::NoRoute;
    r.message = why.reason;
    return r;
  }
  route_->passed = std::move(driven.passed);
  carried_passed_.clear();
  ego_->route_step = 0;
  r.status = Status::Ok;
  r.replanned = true;
  r.message = "route of " + std::to_string(route_->steps.size()) + " lanes";
  return r;
}

}  // namespace core
}  // namespace interaction_lane_grid
