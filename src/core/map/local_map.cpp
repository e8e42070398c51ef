#include "interaction_lane_grid/core/map/local_map.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "interaction_lane_grid/core/aoi/area_of_interest.hpp"
#include "interaction_lane_grid/core/common/errors.hpp"
#include "interaction_lane_grid/core/common/param_checks.hpp"

namespace interaction_lane_grid {
namespace core {

void LocalMapParams::validate() const {
  requireParamIn("LocalMapParams", "radius_m", radius_m, 50.0, 1e5, false, "m");
  requireParamIn("LocalMapParams", "recentre_margin_m", recentre_margin_m, 0.0, radius_m / 2.0, true, "m");
}

double distanceToBox(const Box2& box, const Point2& p) {
  const double dx = std::max({box.min.x() - p.x(), 0.0, p.x() - box.max.x()});
  const double dy = std::max({box.min.y() - p.y(), 0.0, p.y() - box.max.y()});
  return std::hypot(dx, dy);
}

namespace {

template <typename F>
void forEachReference(const LaneRelations& r, F&& f) {
  for (LaneId id : r.successors) f(id);
  for (LaneId id : r.predecessors) f(id);
  if (r.left) f(r.left->id);
  if (r.right) f(r.right->id);
  if (r.oncoming_left) f(r.oncoming_left->id);
  if (r.reverse) f(*r.reverse);
  for (const Conflict& c : r.conflicts) f(c.other);
}

}  // namespace

LaneMap extractLocalMap(const LaneMap& map, const Point2& centre, double radius_m, LocalMapStats* stats) {
  if (!centre.allFinite()) throw InvalidArgument("extractLocalMap: the centre is not finite");
  if (!std::isfinite(radius_m) || radius_m <= 0.0) {
    throw InvalidArgument("extractLocalMap: the radius must be > 0 m, got " + std::to_string(radius_m));
  }
  const std::vector<Lane>& lanes = map.lanes();
  // 0: left out; 1: core; 2: ring 1; 3: ring 2 (its references to lanes left out are dropped).
  std::vector<uint8_t> level(lanes.size(), 0);
  // The map's own index: a lane's position in lanes() from LaneMap::find.
  auto position = [&](LaneId id) -> std::optional<std::size_t> {
    const Lane* l = map.find(id);
    if (l == nullptr) return std::nullopt;
    return static_cast<std::size_t>(l - lanes.data());
  };
  std::vector<std::size_t> frontier;
  for (std::size_t i = 0; i < lanes.size(); ++i) {
    if (distanceToBox(lanes[i].bbox, centre) <= radius_m) {
      level[i] = 1;
      frontier.push_back(i);
    }
  }
  LocalMapStats s;
  s.core_lanes = frontier.size();
  for (uint8_t ring = 2; ring <= 3; ++ring) {
    std::vector<std::size_t> next;
    for (std::size_t i : frontier) {
      forEachReference(map.relations(lanes[i].id), [&](LaneId id) {
        const auto at = position(id);
        if (!at || level[*at] != 0) return;  // a dangling reference stays as the map has it
        level[*at] = ring;
        next.push_back(*at);
      });
    }
    s.ring_lanes += next.size();
    frontier = std::move(next);
  }

  auto kept = [&](LaneId id) {
    const auto at = position(id);
    return at && level[*at] != 0;
  };
  std::vector<Lane> out_lanes;
  std::vector<LaneRelations> out_relations;
  for (std::size_t i = 0; i < lanes.size(); ++i) {
    if (level[i] == 0) continue;
    out_lanes.push_back(lanes[i]);
    LaneRelations r = map.relations(lanes[i].id);
    if (level[i] == 3) {
      const std::size_t before = [&r] {
        std::size_t n = 0;
        forEachReference(r, [&n](LaneId) { ++n; });
        return n;
      }();
      auto drop = [&](std::vector<LaneId>& v) {
        v.erase(std::remove_if(v.begin(), v.end(), [&](LaneId id) { return !kept(id); }), v.end());
      };
      drop(r.successors);
      drop(r.predecessors);
      if (r.left && !kept(r.left->id)) r.left.reset();
      if (r.right && !kept(r.right->id)) r.right.reset();
      if (r.oncoming_left && !kept(r.oncoming_left->id)) r.oncoming_left.reset();
      if (r.reverse && !kept(*r.reverse)) r.reverse.reset();
      r.conflicts.erase(
          std::remove_if(r.conflicts.begin(), r.conflicts.end(), [&](const Conflict& c) { return !kept(c.other); }),
          r.conflicts.end());
      std::size_t after = 0;
      forEachReference(r, [&after](LaneId) { ++after; });
      s.dropped_refs += before - after;
    }
    out_relations.push_back(std::move(r));
  }
  if (stats != nullptr) *stats = s;
  return LaneMap(std::move(out_lanes), std::move(out_relations), map.report());
}

LocalMapWindow::LocalMapWindow(const LocalMapParams& params) : params_(params) { params_.validate(); }

bool LocalMapWindow::needsRecentre(const LaneMap& map, const AreaOfInterest& aoi) const {
  if (!centre_) return true;
  const double inner = params_.radius_m - params_.recentre_margin_m;
  for (const AoiLane& a : aoi.lanes) {
    const Lane* lane = map.find(a.lane);
    if (lane == nullptr) continue;  // not this map's lane: the AOI is refused downstream
    if (distanceToBox(lane->bbox, *centre_) > inner) return true;
  }
  return false;
}

std::shared_ptr<const LaneMap> LocalMapWindow::recentre(const LaneMap& map, const Point2& ego) {
  auto local = std::make_shared<const LaneMap>(extractLocalMap(map, ego, params_.radius_m, &stats_));
  centre_ = ego;
  ++recentres_;
  return local;
}

void LocalMapWindow::reset() {
  centre_.reset();
  stats_ = {};
}

}  // namespace core
}  // namespace interaction_lane_grid
