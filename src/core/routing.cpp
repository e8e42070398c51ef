#include "interaction_lane_grid/core/routing.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <queue>
#include <string>

#include <unordered_map>
#include "interaction_lane_grid/core/errors.hpp"

namespace interaction_lane_grid {
namespace core {

const char* toString(Transition t) {
  switch (t) {
    case Transition::Start:
      return "start";
    case Transition::Follow:
      return "follow";
    case Transition::ChangeLeft:
      return "change_left";
    case Transition::ChangeRight:
      return "change_right";
  }
  return "follow";
}

std::vector<LaneId> Route::laneIds() const {
  std::vector<LaneId> ids;
  ids.reserve(steps.size());
  for (const RouteStep& s : steps) ids.push_back(s.lane);
  return ids;
}

bool Route::contains(LaneId id) const {
  return std::any_of(steps.begin(), steps.end(), [id](const RouteStep& s) { return s.lane == id; });
}

std::optional<Route> planRoute(const LaneMap& map, LaneId from, LaneId to, const RoutingOptions& options,
                               double start_s, RouteFailure* failure) {
  auto fail = [failure](const std::string& why) -> std::optional<Route> {
    if (failure != nullptr) failure->reason = why;
    return std::nullopt;
  };
  const Lane* a = map.find(from);
  const Lane* b = map.find(to);
  if (a == nullptr) return fail("start lane " + std::to_string(from) + " is not in the map");
  if (b == nullptr) return fail("goal lane " + std::to_string(to) + " is not in the map");
  if (!a->vehicle) return fail("start lane " + std::to_string(from) + " is not a vehicle lane");
  if (!b->vehicle) return fail("goal lane " + std::to_string(to) + " is not a vehicle lane");
  // Dijkstra needs non-negative finite costs: a negative penalty loops for ever between two neighbours.
  if (!(options.lane_change_penalty >= 0.0) || !std::isfinite(options.lane_change_penalty)) {
    throw InvalidArgument("lane_change_penalty must be finite and >= 0 m, got " +
                          std::to_string(options.lane_change_penalty));
  }
  if (!std::isfinite(start_s)) throw InvalidArgument("route start station must be finite");
  start_s = std::clamp(start_s, 0.0, a->length());

  // Dijkstra on lanes. Following u costs the rest of u; a lane change costs the penalty (the length driven
  // during the change is counted on the target lane).
  struct Entry {
    double cost;
    LaneId lane;
    bool operator>(const Entry& o) const { return cost > o.cost; }
  };
  std::unordered_map<LaneId, double> dist;
  std::unordered_map<LaneId, RouteStep> parent;  // lane -> (previous lane, how we got here)
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> queue;
  dist[from] = 0.0;
  queue.push({0.0, from});
  while (!queue.empty()) {
    const Entry e = queue.top();
    queue.pop();
    if (e.cost > dist[e.lane]) continue;
    if (e.lane == to) break;
    const Lane& u = map.lane(e.lane);
    const LaneRelations& r = map.relations(e.lane);
    auto relax = [&](LaneId v, double w, Transition via) {
      const double c = e.cost + w;
      auto it = dist.find(v);
      if (it == dist.end() || c < it->second) {
        dist[v] = c;
        parent[v] = RouteStep{e.lane, via};
        queue.push({c, v});
      }
    };
    const double rest = u.length() - (e.lane == from ? start_s : 0.0);
    for (LaneId v : r.successors) relax(v, rest, Transition::Follow);
    if (r.left && r.left->lane_change_allowed) relax(r.left->id, options.lane_change_penalty, Transition::ChangeLeft);
    if (r.right && r.right->lane_change_allowed)
      relax(r.right->id, options.lane_change_penalty, Transition::ChangeRight);
  }
  if (!dist.count(to)) {
    return fail("no route from lane " + std::to_string(from) + " to lane " + std::to_string(to));
  }
  Route route;
  route.cost = dist[to];
  route.start_s = start_s;
  for (LaneId cur = to; cur != from;) {
    const RouteStep& p = parent.at(cur);
    route.steps.push_back(RouteStep{cur, p.via});
    cur = p.lane;
  }
  route.steps.push_back(RouteStep{from, Transition::Start});
  std::reverse(route.steps.begin(), route.steps.end());
  for (std::size_t i = 0; i < route.steps.size(); ++i) {
    const bool last = i + 1 == route.steps.size();
    if (!last && route.steps[i + 1].via != Transition::Follow) {
      ++route.lane_changes;
      continue;
    }
    route.length += map.lane(route.steps[i].lane).length();
  }
  route.length = std::max(0.0, route.length - start_s);
  return route;
}

std::optional<Route> routeFromLanes(const LaneMap& map, const std::vector<LaneId>& lanes, const RoutingOptions& options,
                                    double start_s, RouteFailure* failure) {
  auto fail = [failure](const std::string& why) -> std::optional<Route> {
    if (failure != nullptr) failure->reason = why;
    return std::nullopt;
  };
  if (!(options.lane_change_penalty >= 0.0) || !std::isfinite(options.lane_change_penalty)) {
    throw InvalidArgument("lane_change_penalty must be finite and >= 0 m, got " +
                          std::to_string(options.lane_change_penalty));
  }
  if (!std::isfinite(start_s)) throw InvalidArgument("route start station must be finite");
  if (lanes.empty()) return fail("the route has no lanes");
  for (std::size_t i = 0; i < lanes.size(); ++i) {
    const Lane* l = map.find(lanes[i]);
    if (l == nullptr)
      return fail("route lane " + std::to_string(lanes[i]) + " (step " + std::to_string(i) + ") is not in the map");
    if (!l->vehicle)
      return fail("route lane " + std::to_string(lanes[i]) + " (step " + std::to_string(i) + ") is not a vehicle lane");
  }
  Route route;
  route.start_s = std::clamp(start_s, 0.0, map.lane(lanes.front()).length());
  route.steps.push_back(RouteStep{lanes.front(), Transition::Start});
  for (std::size_t i = 1; i < lanes.size(); ++i) {
    const LaneRelations& r = map.relations(lanes[i - 1]);
    Transition via;
    if (std::find(r.successors.begin(), r.successors.end(), lanes[i]) != r.successors.end()) {
      via = Transition::Follow;
    } else if (r.left && r.left->id == lanes[i] && r.left->lane_change_allowed) {
      via = Transition::ChangeLeft;
    } else if (r.right && r.right->id == lanes[i] && r.right->lane_change_allowed) {
      via = Transition::ChangeRight;
    } else {
      return fail("the route breaks between lane " + std::to_string(lanes[i - 1]) + " and lane " +
                  std::to_string(lanes[i]) + " (steps " + std::to_string(i - 1) + " and " + std::to_string(i) +
                  "): neither a successor nor a permitted lane change");
    }
    route.steps.push_back(RouteStep{lanes[i], via});
  }
  // Cost as planRoute counts it: the rest of every lane followed to its end, plus one penalty per lane change.
  for (std::size_t i = 0; i < route.steps.size(); ++i) {
    const bool last = i + 1 == route.steps.size();
    const double len = map.lane(route.steps[i].lane).length();
    if (!last && route.steps[i + 1].via != Transition::Follow) {
      ++route.lane_changes;
      route.cost += options.lane_change_penalty;
      continue;
    }
    route.length += len;
    if (!last) route.cost += len - (i == 0 ? route.start_s : 0.0);
  }
  route.length = std::max(0.0, route.length - route.start_s);
  return route;
}

std::optional<std::size_t> locateOnRoute(const LaneMap& map, const Route& route, const Point2& p, double yaw,
                                         double max_heading_error) {
  for (std::size_t i = 0; i < route.steps.size(); ++i) {
    const Lane* l = map.find(route.steps[i].lane);
    if (l == nullptr || !l->bbox.contains(p) || !pointInRing(l->polygon, p)) continue;
    const double s = l->centerline.project(p).s;
    if (std::abs(wrapAngle(yaw - l->centerline.headingAt(s))) <= max_heading_error) return i;
  }
  return std::nullopt;
}

bool advanceRoute(const LaneMap& map, Route& route, const Point2& ego, double yaw, double max_heading_error) {
  const auto idx = locateOnRoute(map, route, ego, yaw, max_heading_error);
  if (!idx) return false;
  route.steps.erase(route.steps.begin(), route.steps.begin() + static_cast<std::ptrdiff_t>(*idx));
  route.steps.front().via = Transition::Start;
  route.start_s = map.lane(route.steps.front().lane).centerline.project(ego).s;
  return true;
}

}  // namespace core
}  // namespace interaction_lane_grid
