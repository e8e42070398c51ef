#include "interaction_lane_grid/core/map/routing.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <queue>
#include <string>

#include <unordered_map>
#include "interaction_lane_grid/core/common/errors.hpp"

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
    case Transition::ChangeOncoming:
      return "change_oncoming";
    case Transition::FollowOncoming:
      return "follow_oncoming";
    case Transition::ReturnFromOncoming:
      return "return_from_oncoming";
  }
  return "follow";
}

bool isLaneChange(Transition t) {
  return t == Transition::ChangeLeft || t == Transition::ChangeRight || t == Transition::ChangeOncoming ||
         t == Transition::ReturnFromOncoming;
}

bool drivenAgainst(Transition t) { return t == Transition::ChangeOncoming || t == Transition::FollowOncoming; }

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

  const std::optional<double>& oncoming = options.oncoming_lane_change_penalty;
  if (oncoming && (!(*oncoming >= 0.0) || !std::isfinite(*oncoming))) {
    throw InvalidArgument("oncoming_lane_change_penalty must be finite and >= 0 m, got " + std::to_string(*oncoming));
  }

  // Dijkstra on (lane, driven against its direction). Following u costs the rest of u; a lane change costs the
  // penalty (the length driven during the change is counted on the target lane). Against traffic, the ego drives
  // a lane from the station it entered at down to 0, then onto the lane's predecessors; it reaches the goal only
  // back in its own direction.
  struct Node {
    LaneId lane;
    bool against;
    bool operator==(const Node& o) const { return lane == o.lane && against == o.against; }
  };
  struct NodeHash {
    std::size_t operator()(const Node& n) const { return std::hash<LaneId>()(n.lane) * 2 + (n.against ? 1 : 0); }
  };
  struct Entry {
    double cost;
    Node node;
    bool operator>(const Entry& o) const { return cost > o.cost; }
  };
  struct Parent {
    Node node;
    Transition via;
  };
  std::unordered_map<Node, double, NodeHash> dist;
  std::unordered_map<Node, Parent, NodeHash> parent;  // node -> (previous node, how we got here)
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> queue;
  const Node start{from, false}, goal{to, false};
  dist[start] = 0.0;
  queue.push({0.0, start});
  while (!queue.empty()) {
    const Entry e = queue.top();
    queue.pop();
    if (e.cost > dist[e.node]) continue;
    if (e.node == goal) break;
    const Lane& u = map.lane(e.node.lane);
    const LaneRelations& r = map.relations(e.node.lane);
    auto relax = [&](LaneId v, bool against, double w, Transition via) {
      const Node n{v, against};
      const double c = e.cost + w;
      auto it = dist.find(n);
      if (it == dist.end() || c < it->second) {
        dist[n] = c;
        parent[n] = Parent{e.node, via};
        queue.push({c, n});
      }
    };
    const double rest = u.length() - (e.node == start ? start_s : 0.0);
    if (!e.node.against) {
      for (LaneId v : r.successors) relax(v, false, rest, Transition::Follow);
      if (r.left && r.left->lane_change_allowed)
        relax(r.left->id, false, options.lane_change_penalty, Transition::ChangeLeft);
      if (r.right && r.right->lane_change_allowed)
        relax(r.right->id, false, options.lane_change_penalty, Transition::ChangeRight);
      if (oncoming && r.oncoming_left && r.oncoming_left->lane_change_allowed)
        relax(r.oncoming_left->id, true, *oncoming, Transition::ChangeOncoming);
    } else {
      for (LaneId v : r.predecessors) relax(v, true, u.length(), Transition::FollowOncoming);
      // Back across the shared bound: the oncoming lane's own permission to cross it (towards its left).
      if (r.oncoming_left && r.oncoming_left->lane_change_allowed)
        relax(r.oncoming_left->id, false, options.lane_change_penalty, Transition::ReturnFromOncoming);
    }
  }
  if (!dist.count(goal)) {
    return fail("no route from lane " + std::to_string(from) + " to lane " + std::to_string(to));
  }
  Route route;
  route.cost = dist[goal];
  route.start_s = start_s;
  for (Node cur = goal; !(cur == start);) {
    const Parent& p = parent.at(cur);
    route.steps.push_back(RouteStep{cur.lane, p.via});
    cur = p.node;
  }
  route.steps.push_back(RouteStep{from, Transition::Start});
  std::reverse(route.steps.begin(), route.steps.end());
  for (std::size_t i = 0; i < route.steps.size(); ++i) {
    const bool last = i + 1 == route.steps.size();
    if (!last && isLaneChange(route.steps[i + 1].via)) {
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
    const bool against = drivenAgainst(route.steps.back().via);
    auto has = [&](const std::vector<LaneId>& v) { return std::find(v.begin(), v.end(), lanes[i]) != v.end(); };
    auto crosses = [&](const std::optional<Neighbour>& nb) {
      return nb && nb->id == lanes[i] && nb->lane_change_allowed;
    };
    Transition via;
    if (!against && has(r.successors)) {
      via = Transition::Follow;
    } else if (!against && crosses(r.left)) {
      via = Transition::ChangeLeft;
    } else if (!against && crosses(r.right)) {
      via = Transition::ChangeRight;
    } else if (!against && crosses(r.oncoming_left)) {
      via = Transition::ChangeOncoming;
    } else if (against && has(r.predecessors)) {
      via = Transition::FollowOncoming;
    } else if (against && crosses(r.oncoming_left)) {
      via = Transition::ReturnFromOncoming;
    } else if (against) {
      return fail("the route breaks between lane " + std::to_string(lanes[i - 1]) + " and lane " +
                  std::to_string(lanes[i]) + " (steps " + std::to_string(i - 1) + " and " + std::to_string(i) +
                  "): lane " + std::to_string(lanes[i - 1]) +
                  " is driven against traffic; only its predecessors or a permitted return beside it follow");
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
    if (!last && isLaneChange(route.steps[i + 1].via)) {
      ++route.lane_changes;
      const bool to_oncoming = route.steps[i + 1].via == Transition::ChangeOncoming;
      route.cost += to_oncoming && options.oncoming_lane_change_penalty ? *options.oncoming_lane_change_penalty
                                                                        : options.lane_change_penalty;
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
    // A lane driven against traffic is followed with the ego heading the other way.
    const double heading = l->centerline.headingAt(s) + (drivenAgainst(route.steps[i].via) ? M_PI : 0.0);
    if (std::abs(wrapAngle(yaw - heading)) <= max_heading_error) return i;
  }
  return std::nullopt;
}

void rememberPassed(Route& route, LaneId lane) {
  if (!route.passed.empty() && route.passed.back() == lane) return;
  route.passed.push_back(lane);
  if (route.passed.size() > kMaxPassedLanes) {
    route.passed.erase(route.passed.begin(),
                       route.passed.begin() + static_cast<std::ptrdiff_t>(route.passed.size() - kMaxPassedLanes));
  }
}

void advanceRouteTo(const LaneMap& map, Route& route, std::size_t step, double s) {
  if (step >= route.steps.size()) {
    throw InvalidArgument("advanceRouteTo: step " + std::to_string(step) + " of a route of " +
                          std::to_string(route.steps.size()) + " steps");
  }
  // The first step keeps an against-traffic transition: it says how the ego drives that lane.
  const bool against = drivenAgainst(route.steps[step].via);
  for (std::size_t i = 0; i < step; ++i) rememberPassed(route, route.steps[i].lane);
  route.steps.erase(route.steps.begin(), route.steps.begin() + static_cast<std::ptrdiff_t>(step));
  if (!against) route.steps.front().via = Transition::Start;
  route.start_s = std::clamp(s, 0.0, map.lane(route.steps.front().lane).length());
}

bool advanceRoute(const LaneMap& map, Route& route, const Point2& ego, double yaw, double max_heading_error) {
  const auto idx = locateOnRoute(map, route, ego, yaw, max_heading_error);
  if (!idx) return false;
  advanceRouteTo(map, route, *idx, map.lane(route.steps[*idx].lane).centerline.project(ego).s);
  return true;
}

}  // namespace core
}  // namespace interaction_lane_grid
