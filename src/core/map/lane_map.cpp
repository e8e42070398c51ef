#include "interaction_lane_grid/core/map/lane_map.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <unordered_map>

#include "interaction_lane_grid/core/common/errors.hpp"
#include "interaction_lane_grid/core/common/geos.hpp"

namespace interaction_lane_grid {
namespace core {

const char* toString(LaneSubtype s) {
  switch (s) {
    case LaneSubtype::Road:
      return "road";
    case LaneSubtype::Highway:
      return "highway";
    case LaneSubtype::PlayStreet:
      return "play_street";
    case LaneSubtype::Exit:
      return "exit";
    case LaneSubtype::BusLane:
      return "bus_lane";
    case LaneSubtype::BicycleLane:
      return "bicycle_lane";
    case LaneSubtype::Crosswalk:
      return "crosswalk";
    case LaneSubtype::Walkway:
      return "walkway";
    case LaneSubtype::Stairs:
      return "stairs";
    case LaneSubtype::SharedWalkway:
      return "shared_walkway";
    case LaneSubtype::Other:
      return "other";
  }
  return "other";
}

std::string participantsName(uint8_t participants) {
  std::string out;
  for (const auto& b :
       {std::make_pair(kParticipantVehicle, "vehicle"), std::make_pair(kParticipantPedestrian, "pedestrian"),
        std::make_pair(kParticipantBicycle, "bicycle")}) {
    if ((participants & b.first) == 0) continue;
    if (!out.empty()) out += '+';
    out += b.second;
  }
  return out;
}

const char* toString(ConflictType t) {
  switch (t) {
    case ConflictType::Merging:
      return "MERGING";
    case ConflictType::Diverging:
      return "DIVERGING";
    case ConflictType::Crossing:
      return "CROSSING";
  }
  return "CROSSING";
}

const char* toString(ConflictPriority p) {
  switch (p) {
    case ConflictPriority::Unknown:
      return "unknown";
    case ConflictPriority::ThisLane:
      return "this_lane";
    case ConflictPriority::OtherLane:
      return "other_lane";
    case ConflictPriority::Equal:
      return "equal";
    case ConflictPriority::Signalized:
      return "signalized";
  }
  return "unknown";
}

const char* toString(MapFrame f) {
  switch (f) {
    case MapFrame::LocalTangent:
      return "local";
    case MapFrame::Utm:
      return "utm";
    case MapFrame::Mgrs:
      return "mgrs";
  }
  return "local";
}

std::size_t LoadReport::count(LoadIssue::Severity s) const {
  return static_cast<std::size_t>(
      std::count_if(issues.begin(), issues.end(), [s](const LoadIssue& i) { return i.severity == s; }));
}

// ------------------------------------------------------------------------------------------------ Lane

namespace {

// Normalised bound parameter at centerline station s, interpolated between centerline vertices.
double tAtStation(const Lane& lane, double s) {
  const auto& st = lane.centerline.stations();
  if (s <= 0.0) return 0.0;
  if (s >= st.back()) return 1.0;
  auto it = std::upper_bound(st.begin(), st.end(), s);
  const std::size_t i = static_cast<std::size_t>(it - st.begin()) - 1;
  const double seg = st[i + 1] - st[i];
  const double f = seg > 0.0 ? (s - st[i]) / seg : 0.0;
  return lane.t_at_vertex[i] + f * (lane.t_at_vertex[i + 1] - lane.t_at_vertex[i]);
}

}  // namespace

std::pair<Point2, Point2> Lane::boundsAt(double s) const {
  const double t = tAtStation(*this, s);
  return {left.line.pointAt(t * left.line.length()), right.line.pointAt(t * right.line.length())};
}

Ring2 Lane::slicePolygon(double s0, double s1) const {
  if (!(s1 > s0))
    throw InvalidArgument("slicePolygon needs s0 < s1, got " + std::to_string(s0) + ", " + std::to_string(s1));
  const double t0 = tAtStation(*this, s0), t1 = tAtStation(*this, s1);
  Ring2 ring = right.line.slice(t0 * right.line.length(), t1 * right.line.length());
  const std::vector<Point2> l = left.line.slice(t0 * left.line.length(), t1 * left.line.length());
  ring.insert(ring.end(), l.rbegin(), l.rend());
  return ring;
}

Lane makeLane(LaneId id, LaneBound left, LaneBound right, double centerline_step) {
  if (left.line.size() < 2 || right.line.size() < 2) {
    throw InvalidArgument("lane " + std::to_string(id) + ": a bound has fewer than 2 points");
  }
  if (!(centerline_step > 0.0)) throw InvalidArgument("centerline step must be > 0");
  const double len_l = left.line.length(), len_r = right.line.length();
  if (len_l < 1e-3 || len_r < 1e-3) throw InvalidArgument("lane " + std::to_string(id) + ": a bound has zero length");
  if (left.z.size() != left.line.size()) left.z.assign(left.line.size(), 0.0);
  if (right.z.size() != right.line.size()) right.z.assign(right.line.size(), 0.0);

  // Pair the bounds at equal normalised arc length (robust on curves, unlike Lanelet2's vertex pairing), take
  // midpoints, then resample that raw centre at a fixed step.
  const auto m = static_cast<std::size_t>(std::max(1.0, std::ceil(std::max(len_l, len_r) / (0.5 * centerline_step))));
  std::vector<Point2> raw;
  std::vector<double> raw_t;
  raw.reserve(m + 1);
  for (std::size_t k = 0; k <= m; ++k) {
    const double t = static_cast<double>(k) / static_cast<double>(m);
    const Point2 c = 0.5 * (left.line.pointAt(t * len_l) + right.line.pointAt(t * len_r));
    if (!raw.empty() && (c - raw.back()).norm() < 1e-6 && k != m) continue;
    if (!raw.empty() && (c - raw.back()).norm() < 1e-6) {
      raw.back() = c;
      raw_t.back() = t;
      continue;
    }
    raw.push_back(c);
    raw_t.push_back(t);
  }
  if (raw.size() < 2) throw InvalidArgument("lane " + std::to_string(id) + ": degenerate (zero-length) centerline");
  const Polyline raw_line(raw);
  const Polyline centre = raw_line.resampled(centerline_step);

  Lane lane;
  lane.id = id;
  lane.lanelet_id = id < 0 ? -id : id;
  lane.reversed = id < 0;
  lane.centerline = centre;
  lane.centerline_step = centerline_step;
  lane.t_at_vertex.reserve(centre.size());
  const auto& rs = raw_line.stations();
  for (double s : centre.stations()) {
    auto it = std::upper_bound(rs.begin(), rs.end(), s);
    std::size_t i = it == rs.begin() ? 0 : static_cast<std::size_t>(it - rs.begin()) - 1;
    i = std::min(i, rs.size() - 2);
    const double seg = rs[i + 1] - rs[i];
    const double f = seg > 0.0 ? std::clamp((s - rs[i]) / seg, 0.0, 1.0) : 0.0;
    lane.t_at_vertex.push_back(raw_t[i] + f * (raw_t[i + 1] - raw_t[i]));
  }
  lane.t_at_vertex.front() = 0.0;
  lane.t_at_vertex.back() = 1.0;
  lane.left = std::move(left);
  lane.right = std::move(right);
  lane.width.reserve(centre.size());
  for (double s : centre.stations()) {
    const auto b = lane.boundsAt(s);
    lane.width.push_back((b.first - b.second).norm());
  }
  lane.polygon = lane.right.line.points();
  const auto& lp = lane.left.line.points();
  lane.polygon.insert(lane.polygon.end(), lp.rbegin(), lp.rend());
  for (const auto& p : lane.polygon) lane.bbox.extend(p);
  return lane;
}

LaneChangeType laneChangeType(const LaneBound& bound) {
  LaneChangeType t = LaneChangeType::None;
  auto yes = [](const std::string& v) { return v == "yes" || v == "true" || v == "1"; };
  // Lanelet2 1.2.3's hard-coded tags: lane_change decides alone; else lane_change:left and lane_change:right each
  // allow their side (the comparison with Lanelet2 checks this on real maps).
  if (!bound.lane_change.empty()) {
    t = yes(bound.lane_change) ? LaneChangeType::Both : LaneChangeType::None;
  } else if (!bound.lane_change_left.empty() || !bound.lane_change_right.empty()) {
    const bool l = yes(bound.lane_change_left), r = yes(bound.lane_change_right);
    t = l && r ? LaneChangeType::Both : l ? LaneChangeType::ToLeft : r ? LaneChangeType::ToRight : LaneChangeType::None;
  } else if (bound.type == "line_thin" || bound.type == "line_thick") {
    // Lanelet2 vehicle rules: dashed both ways; dashed_solid from the way's left side to its right only.
    if (bound.subtype == "dashed")
      t = LaneChangeType::Both;
    else if (bound.subtype == "dashed_solid")
      t = LaneChangeType::ToRight;
    else if (bound.subtype == "solid_dashed")
      t = LaneChangeType::ToLeft;
  }
  // Tags describe the way in its own direction; a bound used against it swaps left and right.
  if (bound.inverted) {
    if (t == LaneChangeType::ToLeft) return LaneChangeType::ToRight;
    if (t == LaneChangeType::ToRight) return LaneChangeType::ToLeft;
  }
  return t;
}

// ------------------------------------------------------------------------------------------------ LaneMap

/// The lanes' GEOS polygons (repaired where the loader kept a tiny self-intersection), built by the vehicle pass and
/// reused by the VRU pass.
struct GraphScratch {
  geos::Context ctx;
  std::vector<geos::Geometry> polys;
};

LaneMap::LaneMap(std::vector<Lane> lanes, LoadReport report, const LaneGraphOptions& options)
    : lanes_(std::move(lanes)), report_(std::move(report)) {
  for (std::size_t i = 0; i < lanes_.size(); ++i) {
    if (!index_.emplace(lanes_[i].id, i).second) {
      throw InvalidArgument("duplicate lane id " + std::to_string(lanes_[i].id));
    }
  }
  relations_.resize(lanes_.size());
  GraphScratch scratch;
  buildGraph(options, scratch);
  buildVruGraph(options, scratch);
  indexVruConflicts();
}

LaneMap::LaneMap(std::vector<Lane> lanes, std::vector<LaneRelations> relations, LoadReport report)
    : lanes_(std::move(lanes)), relations_(std::move(relations)), report_(std::move(report)) {
  if (relations_.size() != lanes_.size()) {
    throw InvalidArgument("LaneMap: " + std::to_string(relations_.size()) + " relations for " +
                          std::to_string(lanes_.size()) + " lanes");
  }
  for (std::size_t i = 0; i < lanes_.size(); ++i) {
    if (!index_.emplace(lanes_[i].id, i).second) {
      throw InvalidArgument("duplicate lane id " + std::to_string(lanes_[i].id));
    }
  }
  indexVruConflicts();
}

void LaneMap::indexVruConflicts() {
  vru_by_vehicle_.clear();
  for (std::size_t i = 0; i < lanes_.size(); ++i) {
    if (!lanes_[i].vru()) continue;
    const std::vector<Conflict>& cs = relations_[i].conflicts;
    for (std::size_t k = 0; k < cs.size(); ++k) {
      const Lane* other = find(cs[k].other);
      if (other != nullptr && other->vehicle) vru_by_vehicle_[cs[k].other].push_back({lanes_[i].id, k});
    }
  }
}

const std::vector<LaneMap::VruConflictRef>& LaneMap::vruConflicts(LaneId vehicle_lane) const {
  static const std::vector<VruConflictRef> kNone;
  auto it = vru_by_vehicle_.find(vehicle_lane);
  return it == vru_by_vehicle_.end() ? kNone : it->second;
}

const Lane* LaneMap::find(LaneId id) const {
  auto it = index_.find(id);
  return it == index_.end() ? nullptr : &lanes_[it->second];
}

const Lane& LaneMap::lane(LaneId id) const {
  const Lane* l = find(id);
  if (l == nullptr) throw InvalidArgument("unknown lane id " + std::to_string(id));
  return *l;
}

const LaneRelations& LaneMap::relations(LaneId id) const {
  auto it = index_.find(id);
  if (it == index_.end()) throw InvalidArgument("unknown lane id " + std::to_string(id));
  return relations_[it->second];
}

bool LaneMap::laneChangeAllowed(LaneId from, LaneId to) const {
  const LaneRelations& r = relations(from);
  if (r.left && r.left->id == to) return r.left->lane_change_allowed;
  if (r.right && r.right->id == to) return r.right->lane_change_allowed;
  return false;
}

std::vector<LaneId> LaneMap::lanesContaining(const Point2& p) const {
  std::vector<LaneId> out;
  for (const Lane& l : lanes_) {
    if (l.vehicle && l.bbox.contains(p) && pointInRing(l.polygon, p)) out.push_back(l.id);
  }
  return out;
}

std::optional<LaneMap::Match> LaneMap::matchPose(const Point2& p, double yaw, double max_heading_error) const {
  std::optional<Match> best;
  for (const Lane& l : lanes_) {
    if (!l.vehicle || !l.bbox.contains(p) || !pointInRing(l.polygon, p)) continue;
    const PolylineProjection pr = l.centerline.project(p);
    const double err = wrapAngle(yaw - l.centerline.headingAt(pr.s));
    if (std::abs(err) > max_heading_error) continue;
    // Prefer heading agreement; among similar headings (overlapping junction lanes), the nearer centerline.
    const bool better = !best || std::abs(err) + 0.2 * std::abs(pr.lateral) <
                                     std::abs(best->heading_error) + 0.2 * std::abs(best->lateral);
    if (better) best = Match{l.id, pr.s, pr.lateral, err};
  }
  return best;
}

namespace {

bool near(const Point2& a, const Point2& b, double tol) { return (a - b).squaredNorm() <= tol * tol; }

bool sameLine(const Polyline& a, const Polyline& b, double tol) {
  if (!near(a.front(), b.front(), tol) || !near(a.back(), b.back(), tol)) return false;
  if (std::abs(a.length() - b.length()) > std::max(tol, 0.02 * a.length())) return false;
  // The midpoints must agree too, so two different curves between the same end points are not one bound.
  return near(a.pointAt(0.5 * a.length()), b.pointAt(0.5 * b.length()), std::max(tol, 0.05 * a.length()));
}

bool shareAny(const std::vector<LaneId>& a, const std::vector<LaneId>& b) {
  for (LaneId x : a)
    if (std::find(b.begin(), b.end(), x) != b.end()) return true;
  return false;
}

// Calls fn(a, b), a < b, once for every pair of boxes that intersect (grown by margin), through a uniform grid:
// the cost follows the number of nearby pairs, not the square of the number of lanes. A box spanning more than
// kMaxCells cells (a lane kilometres long) is tested against every other box instead.
template <typename Fn>
void forEachNearbyPair(const std::vector<Box2>& boxes, const std::vector<bool>& use, double margin, Fn fn) {
  constexpr double kCell = 25.0;
  constexpr int64_t kMaxCells = 4096;
  using Key = std::pair<int64_t, int64_t>;
  std::map<Key, std::vector<std::size_t>> grid;
  std::vector<std::size_t> big;
  auto cellOf = [](double v) { return static_cast<int64_t>(std::floor(v / kCell)); };
  for (std::size_t i = 0; i < boxes.size(); ++i) {
    if (!use[i]) continue;
    const Box2& b = boxes[i];
    const int64_t x0 = cellOf(b.min.x() - margin), x1 = cellOf(b.max.x() + margin);
    const int64_t y0 = cellOf(b.min.y() - margin), y1 = cellOf(b.max.y() + margin);
    if ((x1 - x0 + 1) * (y1 - y0 + 1) > kMaxCells) {
      big.push_back(i);
      continue;
    }
    for (int64_t x = x0; x <= x1; ++x)
      for (int64_t y = y0; y <= y1; ++y) grid[{x, y}].push_back(i);
  }
  std::vector<std::size_t> stamp(boxes.size(), static_cast<std::size_t>(-1));
  for (std::size_t i = 0; i < boxes.size(); ++i) {
    if (!use[i]) continue;
    const Box2& b = boxes[i];
    auto visit = [&](std::size_t j) {
      if (j <= i || stamp[j] == i || !b.intersects(boxes[j], margin)) return;
      stamp[j] = i;
      fn(i, j);
    };
    for (std::size_t j : big) visit(j);
    if (std::find(big.begin(), big.end(), i) != big.end()) {
      for (std::size_t j = i + 1; j < boxes.size(); ++j)
        if (use[j]) visit(j);
      continue;
    }
    const int64_t x0 = cellOf(b.min.x() - margin), x1 = cellOf(b.max.x() + margin);
    const int64_t y0 = cellOf(b.min.y() - margin), y1 = cellOf(b.max.y() + margin);
    for (int64_t x = x0; x <= x1; ++x) {
      for (int64_t y = y0; y <= y1; ++y) {
        auto it = grid.find({x, y});
        if (it == grid.end()) continue;
        for (std::size_t j : it->second) visit(j);
      }
    }
  }
}

// Calls fn(a, b) for every two lanes (both with use[]) of different lanelets where a's end edge meets b's start edge
// (both bound points within tol), a's lanes in index order, through a hash of the start edges.
template <typename Fn>
void forEachJoin(const std::vector<Lane>& lanes, const std::vector<bool>& use, double tol, Fn fn) {
  const double cell = std::max(1.0, 4.0 * tol);
  auto key = [cell](const Point2& p) {
    return std::make_pair(static_cast<int64_t>(std::floor(p.x() / cell)),
                          static_cast<int64_t>(std::floor(p.y() / cell)));
  };
  std::map<std::pair<int64_t, int64_t>, std::vector<std::size_t>> starts;
  for (std::size_t i = 0; i < lanes.size(); ++i) {
    if (use[i]) starts[key(0.5 * (lanes[i].left.line.front() + lanes[i].right.line.front()))].push_back(i);
  }
  for (std::size_t a = 0; a < lanes.size(); ++a) {
    const Lane& la = lanes[a];
    if (!use[a]) continue;
    const auto k = key(0.5 * (la.left.line.back() + la.right.line.back()));
    for (int64_t dx = -1; dx <= 1; ++dx) {
      for (int64_t dy = -1; dy <= 1; ++dy) {
        auto it = starts.find({k.first + dx, k.second + dy});
        if (it == starts.end()) continue;
        for (std::size_t b : it->second) {
          const Lane& lb = lanes[b];
          if (b == a || lb.lanelet_id == la.lanelet_id) continue;
          if (near(la.left.line.back(), lb.left.line.front(), tol) &&
              near(la.right.line.back(), lb.right.line.front(), tol))
            fn(a, b);
        }
      }
    }
  }
}

// Elevation of a bound at arc length s [m], interpolated between its vertices.
double zAt(const LaneBound& b, double s) {
  const auto& st = b.line.stations();
  if (b.z.size() != st.size() || st.empty()) return 0.0;
  if (s <= 0.0) return b.z.front();
  if (s >= st.back()) return b.z.back();
  const auto it = std::upper_bound(st.begin(), st.end(), s);
  const std::size_t i = static_cast<std::size_t>(it - st.begin()) - 1;
  const double seg = st[i + 1] - st[i];
  const double f = seg > 0.0 ? (s - st[i]) / seg : 0.0;
  return b.z[i] + f * (b.z[i + 1] - b.z[i]);
}

// Elevation of a lane at the point nearest p: the mean of its two bounds there [m].
double laneZ(const Lane& l, const Point2& p) {
  return 0.5 * (zAt(l.left, l.left.line.project(p).s) + zAt(l.right, l.right.line.project(p).s));
}

using Roles = std::vector<RegulatoryRole>;

// Right of way between two lanes from the regulatory roles they have: a right_of_way element where one has the
// right_of_way role and the other yields, an all_way_stop both belong to (equal). Traffic lights go before signs
// (German StVO section 37): Signalized when both lanes are lit (the phase decides between them; a lane lit alone
// meets unlit traffic whose rule the map does not give). Second: both lanes are lit.
std::pair<ConflictPriority, bool> priorityOf(const Roles& a, const Roles& b) {
  using K = RegulatoryRole::Kind;
  ConflictPriority p = ConflictPriority::Unknown;
  auto has = [](const Roles& l, int64_t element, K kind) {
    return std::any_of(l.begin(), l.end(),
                       [&](const RegulatoryRole& r) { return r.element == element && r.kind == kind; });
  };
  for (const RegulatoryRole& r : a) {
    if (r.kind == K::RightOfWay && has(b, r.element, K::Yield)) p = ConflictPriority::ThisLane;
    if (r.kind == K::Yield && has(b, r.element, K::RightOfWay)) p = ConflictPriority::OtherLane;
    if (r.kind == K::AllWayStop && p == ConflictPriority::Unknown && has(b, r.element, K::AllWayStop))
      p = ConflictPriority::Equal;
  }
  auto lit = [](const Roles& l) {
    return std::any_of(l.begin(), l.end(), [](const RegulatoryRole& r) { return r.kind == K::TrafficLight; });
  };
  const bool la = lit(a), lb = lit(b);
  if (la && lb) p = ConflictPriority::Signalized;
  return {p, la && lb};
}

bool sameRoles(const Roles& a, const Roles& b) {
  if (a.size() != b.size()) return false;
  for (const RegulatoryRole& r : a) {
    if (std::none_of(b.begin(), b.end(),
                     [&](const RegulatoryRole& q) { return q.element == r.element && q.kind == r.kind; }))
      return false;
  }
  return true;
}

}  // namespace

std::vector<std::vector<RegulatoryRole>> LaneMap::carriedRoles(double carry_distance) const {
  // An element usually names the lanelets at its stop line; the conflicts are further on, between the lanelets
  // inside the junction. A lane no element names inherits its predecessors' roles when every predecessor has
  // (own or inherited) roles, they all agree, and the named lane's end is at most carry_distance upstream of this
  // lane's start. Monotone (a lane's roles are set once), so the passes end; zero-length chains are capped.
  const std::size_t n = lanes_.size();
  std::vector<Roles> roles(n);
  std::vector<double> dist(n, 0.0);  // from the named lane's end to this lane's start [m]
  std::vector<char> named(n, 0), set(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    if (!lanes_[i].vehicle || lanes_[i].regulatory.empty()) continue;
    roles[i] = lanes_[i].regulatory;
    named[i] = set[i] = 1;
  }
  if (!(carry_distance > 0.0)) return roles;
  for (int pass = 0; pass < 64; ++pass) {
    bool changed = false;
    for (std::size_t v = 0; v < n; ++v) {
      if (set[v] || !lanes_[v].vehicle) continue;
      const std::vector<LaneId>& preds = relations_[v].predecessors;
      if (preds.empty()) continue;
      bool ok = true;
      double d = std::numeric_limits<double>::infinity();
      const Roles* first = nullptr;
      for (LaneId q : preds) {
        const std::size_t u = index_.at(q);
        if (!set[u] || (first != nullptr && !sameRoles(*first, roles[u]))) {
          ok = false;
          break;
        }
        first = &roles[u];
        d = std::min(d, named[u] ? 0.0 : dist[u] + lanes_[u].length());
      }
      if (!ok || d > carry_distance) continue;
      roles[v] = *first;
      dist[v] = d;
      set[v] = 1;
      changed = true;
    }
    if (!changed) break;
  }
  return roles;
}

void LaneMap::buildGraph(const LaneGraphOptions& options, GraphScratch& scratch) {
  const double tol = options.connect_tolerance;
  const std::size_t n = lanes_.size();

  // Successors: a lane's end edge equals the next lane's start edge (both bound points).
  std::vector<bool> vehicle_lane(n);
  for (std::size_t i = 0; i < n; ++i) vehicle_lane[i] = lanes_[i].vehicle;
  forEachJoin(lanes_, vehicle_lane, tol, [this](std::size_t a, std::size_t b) {
    relations_[a].successors.push_back(lanes_[b].id);
    relations_[b].predecessors.push_back(lanes_[a].id);
  });

  std::vector<Box2> boxes(n);
  std::vector<bool> vehicle(n);
  for (std::size_t i = 0; i < n; ++i) {
    boxes[i] = lanes_[i].bbox;
    vehicle[i] = lanes_[i].vehicle;
  }

  // Neighbours: the same way used as A's left and B's right bound in the same orientation (Lanelet2's rule).
  // Maps drawn with duplicated lines instead of shared ways get a second, geometric pass, only for sides still
  // free, so a shared way always wins over a look-alike.
  auto link = [this](std::size_t a, std::size_t b) {
    const LaneChangeType t = laneChangeType(lanes_[a].left);
    const LaneChangeType tb = laneChangeType(lanes_[b].right);
    relations_[a].left = Neighbour{lanes_[b].id, t == LaneChangeType::ToLeft || t == LaneChangeType::Both};
    relations_[b].right = Neighbour{lanes_[a].id, tb == LaneChangeType::ToRight || tb == LaneChangeType::Both};
  };
  std::unordered_map<int64_t, std::vector<std::size_t>> by_right_way;
  for (std::size_t b = 0; b < n; ++b)
    if (lanes_[b].vehicle && lanes_[b].right.way_id != 0) by_right_way[lanes_[b].right.way_id].push_back(b);
  for (std::size_t a = 0; a < n; ++a) {
    const Lane& la = lanes_[a];
    if (!la.vehicle || relations_[a].left || la.left.way_id == 0) continue;
    auto it = by_right_way.find(la.left.way_id);
    if (it == by_right_way.end()) continue;
    for (std::size_t b : it->second) {
      const Lane& lb = lanes_[b];
      if (b == a || lb.lanelet_id == la.lanelet_id || relations_[b].right || la.left.inverted != lb.right.inverted)
        continue;
      link(a, b);
      break;
    }
  }
  // Oncoming: a two-way lanelet's two lanes; lanes sharing their left way in opposite directions.
  for (std::size_t a = 0; a < n; ++a) {
    const Lane& la = lanes_[a];
    if (!la.vehicle) continue;
    if (const auto it = index_.find(-la.id); la.id != 0 && it != index_.end() && lanes_[it->second].vehicle) {
      relations_[a].reverse = -la.id;
    }
  }
  std::unordered_map<int64_t, std::vector<std::size_t>> by_left_way;
  for (std::size_t b = 0; b < n; ++b)
    if (lanes_[b].vehicle && lanes_[b].left.way_id != 0) by_left_way[lanes_[b].left.way_id].push_back(b);
  for (const auto& kv : by_left_way) {
    for (std::size_t a : kv.second) {
      for (std::size_t b : kv.second) {
        const Lane &la = lanes_[a], &lb = lanes_[b];
        if (b == a || relations_[a].oncoming_left || la.left.inverted == lb.left.inverted) continue;
        const LaneChangeType t = laneChangeType(la.left);
        relations_[a].oncoming_left = Neighbour{lb.id, t == LaneChangeType::ToLeft || t == LaneChangeType::Both};
      }
    }
  }

  std::vector<std::pair<std::size_t, std::size_t>> near_pairs;
  forEachNearbyPair(boxes, vehicle, tol, [&](std::size_t a, std::size_t b) { near_pairs.emplace_back(a, b); });
  for (const auto& pr : near_pairs) {
    for (int dir = 0; dir < 2; ++dir) {
      const std::size_t a = dir == 0 ? pr.first : pr.second, b = dir == 0 ? pr.second : pr.first;
      const Lane &la = lanes_[a], &lb = lanes_[b];
      if (relations_[a].left || relations_[b].right || lb.lanelet_id == la.lanelet_id) continue;
      // Both lines run in their lane's direction, so sameLine() also rejects opposite-direction lanes.
      if (sameLine(la.left.line, lb.right.line, tol)) link(a, b);
    }
  }

  // Conflicts: polygon overlaps above a sliver threshold, excluding lanes that merely touch by construction and
  // lanes at different heights (an overpass).
  geos::Context& ctx = scratch.ctx;
  std::vector<geos::Geometry>& polys = scratch.polys;
  polys.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (!lanes_[i].vehicle) continue;
    polys[i] = geos::makePolygon(ctx, lanes_[i].polygon);
    // The loader keeps lanes with a tiny self-intersection; GEOS overlays need the repaired shape.
    if (!geos::isValid(ctx, polys[i])) polys[i] = geos::makeValid(ctx, polys[i]);
  }
  auto related = [this](std::size_t a, std::size_t b) {
    const LaneRelations& r = relations_[a];
    const LaneId idb = lanes_[b].id;
    if (std::find(r.successors.begin(), r.successors.end(), idb) != r.successors.end()) return true;
    if (std::find(r.predecessors.begin(), r.predecessors.end(), idb) != r.predecessors.end()) return true;
    if ((r.left && r.left->id == idb) || (r.right && r.right->id == idb)) return true;
    return false;
  };
  const std::vector<Roles> roles = carriedRoles(options.priority_carry_distance);
  for (const auto& pr : near_pairs) {
    const std::size_t a = pr.first, b = pr.second;
    if (!polys[a] || !polys[b] || lanes_[a].lanelet_id == lanes_[b].lanelet_id) continue;
    if (!lanes_[a].bbox.intersects(lanes_[b].bbox) || related(a, b)) continue;
    double area = 0.0;
    geos::Geometry inter;
    try {
      inter = geos::intersection(ctx, polys[a], polys[b]);
      area = geos::area(ctx, inter);
    } catch (const GeometryError& e) {
      report_.issues.push_back({LoadIssue::Severity::Warning, "lanelet", lanes_[a].lanelet_id,
                                "overlap with lane " + std::to_string(lanes_[b].id) + " not computed: " + e.what()});
      continue;
    }
    if (area < options.conflict_min_area) continue;
    // Two lanes covering the same area (lanelets drawn twice with their own ways): keep the conflict, but say so.
    if (area >= 0.98 * std::max(geos::area(ctx, polys[a]), geos::area(ctx, polys[b]))) {
      report_.issues.push_back({LoadIssue::Severity::Warning, "lanelet", lanes_[b].lanelet_id,
                                "lane " + std::to_string(lanes_[b].id) + " covers the same area as lane " +
                                    std::to_string(lanes_[a].id) + ": a duplicate lanelet?"});
    }
    const std::vector<Point2> verts = geos::vertices(ctx, inter);
    // Overpass: the lanes are apart in height everywhere in the overlap.
    double dz_min = std::numeric_limits<double>::infinity();
    for (const Point2& v : verts) dz_min = std::min(dz_min, std::abs(laneZ(lanes_[a], v) - laneZ(lanes_[b], v)));
    if (dz_min > options.conflict_max_height_difference) continue;
    ConflictType type = ConflictType::Crossing;
    if (shareAny(relations_[a].successors, relations_[b].successors)) {
      type = ConflictType::Merging;
    } else if (shareAny(relations_[a].predecessors, relations_[b].predecessors)) {
      type = ConflictType::Diverging;
    }
    Conflict ca{lanes_[b].id, type, area, 1e300, -1e300, 1e300, -1e300};
    const auto rule = priorityOf(roles[a], roles[b]);
    ca.priority = rule.first;
    ca.signalized = rule.second;
    ca.priority_carried = rule.first != priorityOf(lanes_[a].regulatory, lanes_[b].regulatory).first;
    for (const Point2& v : verts) {
      const double sa = lanes_[a].centerline.project(v).s;
      const double sb = lanes_[b].centerline.project(v).s;
      ca.s_begin = std::min(ca.s_begin, sa);
      ca.s_end = std::max(ca.s_end, sa);
      ca.other_s_begin = std::min(ca.other_s_begin, sb);
      ca.other_s_end = std::max(ca.other_s_end, sb);
    }
    Conflict cb{lanes_[a].id, type, area, ca.other_s_begin, ca.other_s_end, ca.s_begin, ca.s_end};
    cb.priority = ca.priority == ConflictPriority::ThisLane    ? ConflictPriority::OtherLane
                  : ca.priority == ConflictPriority::OtherLane ? ConflictPriority::ThisLane
                                                               : ca.priority;
    cb.signalized = ca.signalized;
    cb.priority_carried = ca.priority_carried;
    relations_[a].conflicts.push_back(ca);
    relations_[b].conflicts.push_back(cb);
  }
}

void LaneMap::buildVruGraph(const LaneGraphOptions& options, GraphScratch& scratch) {
  const double tol = options.connect_tolerance;
  const std::size_t n = lanes_.size();
  std::vector<bool> vru(n), any(n);
  bool has_vru = false;
  for (std::size_t i = 0; i < n; ++i) {
    vru[i] = lanes_[i].vru();
    any[i] = vru[i] || lanes_[i].vehicle;
    has_vru = has_vru || vru[i];
  }
  if (!has_vru) return;

  // End edge -> start edge, as for vehicles (both bound points within connect_tolerance): among VRU lanes that share
  // a participant it is the VRU graph; across kinds (a cycle lane ending where a road lane starts) it only types the
  // conflicts below.
  std::vector<std::vector<std::size_t>> joins_to(n), joins_from(n);  // every kind
  forEachJoin(lanes_, any, tol, [&](std::size_t a, std::size_t b) {
    joins_to[a].push_back(b);
    joins_from[b].push_back(a);
    const Lane &la = lanes_[a], &lb = lanes_[b];
    if (vru[a] && vru[b] && (la.participants & lb.participants & kParticipantsVru) != 0) {
      relations_[a].successors.push_back(lb.id);
      relations_[b].predecessors.push_back(la.id);
    }
  });
  for (std::size_t a = 0; a < n; ++a) {
    if (!vru[a] || lanes_[a].id == 0) continue;
    if (const auto it = index_.find(-lanes_[a].id); it != index_.end() && vru[it->second]) {
      relations_[a].reverse = -lanes_[a].id;
    }
  }

  // Conflicts of VRU lanes with vehicle lanes (stored on the VRU lane only; see Conflict).
  geos::Context& ctx = scratch.ctx;
  std::vector<geos::Geometry>& polys = scratch.polys;  // the vehicle lanes' are built
  polys.resize(n);
  auto poly = [&](std::size_t i) -> const geos::Geometry& {
    if (!polys[i]) {
      polys[i] = geos::makePolygon(ctx, lanes_[i].polygon);
      if (!geos::isValid(ctx, polys[i])) polys[i] = geos::makeValid(ctx, polys[i]);
    }
    return polys[i];
  };
  auto shareIdx = [](const std::vector<std::size_t>& x, const std::vector<std::size_t>& y) {
    for (std::size_t v : x)
      if (std::find(y.begin(), y.end(), v) != y.end()) return true;
    return false;
  };
  struct Overlap {
    LaneId lane = 0;  // the VRU lane the stations are on
    double length = 0.0;
    bool conflict = false;  // above conflict_min_area and not a footbridge
    double area = 0.0;
    double s_lo = 1e300, s_hi = -1e300, other_lo = 1e300, other_hi = -1e300;
  };
  std::map<std::pair<int64_t, std::size_t>, Overlap> overlaps;            // (VRU lanelet, vehicle lane) -> its overlap
  std::unordered_map<int64_t, std::unique_ptr<geos::Prepared>> prepared;  // VRU lanelet -> its prepared polygon
  std::vector<Box2> boxes(n);
  for (std::size_t i = 0; i < n; ++i) boxes[i] = lanes_[i].bbox;
  forEachNearbyPair(boxes, any, 0.0, [&](std::size_t i, std::size_t j) {
    if (vru[i] == vru[j]) return;                              // VRU x vehicle pairs only
    const std::size_t a = vru[i] ? i : j, b = vru[i] ? j : i;  // a: the VRU lane, b: the vehicle lane
    const Lane &la = lanes_[a], &lb = lanes_[b];
    if (la.lanelet_id == lb.lanelet_id || !la.bbox.intersects(lb.bbox)) return;
    if (std::find(joins_to[a].begin(), joins_to[a].end(), b) != joins_to[a].end() ||
        std::find(joins_from[a].begin(), joins_from[a].end(), b) != joins_from[a].end())
      return;  // consecutive by construction: they touch, they do not share space
    // Side by side on a shared way (a cycle lane along the road's edge line): they touch, as neighbours do.
    for (int64_t w : {la.left.way_id, la.right.way_id}) {
      if (w != 0 && (w == lb.left.way_id || w == lb.right.way_id)) return;
    }
    // A VRU lanelet's two directions share the overlap: computed once, the stations mirrored for the other one
    // (its centerline is the same one reversed).
    const double len = la.length();
    Overlap o;
    auto cached = overlaps.find({la.lanelet_id, b});
    if (cached != overlaps.end() && std::abs(cached->second.length - len) < 1e-9) {
      o = cached->second;
      if (o.lane != la.id) {
        o = {la.id, len, o.conflict, o.area, len - o.s_hi, len - o.s_lo, o.other_lo, o.other_hi};
      }
    } else {
      o.lane = la.id;
      o.length = len;
      geos::Geometry inter;
      try {
        // Most VRU x vehicle pairs whose boxes meet are apart (long paths beside the roads): the indexed predicate
        // on the prepared VRU polygon rejects them before the costly overlay.
        auto& prep = prepared[la.lanelet_id];
        if (!prep) prep = std::make_unique<geos::Prepared>(ctx, poly(a));
        if (!prep->intersects(poly(b))) {
          overlaps[{la.lanelet_id, b}] = o;  // not a conflict
          return;
        }
        // A long path overlaps a road lane over a few metres: the overlay runs on its part in the lane's box (exact:
        // the overlap lies inside it).
        inter = geos::intersection(ctx, geos::clipByBox(ctx, poly(a), lb.bbox), poly(b));
        o.area = geos::area(ctx, inter);
      } catch (const GeometryError& e) {
        report_.issues.push_back({LoadIssue::Severity::Warning, "lanelet", la.lanelet_id,
                                  "overlap with lane " + std::to_string(lb.id) + " not computed: " + e.what()});
        return;
      }
      if (o.area >= options.conflict_min_area) {
        const std::vector<Point2> verts = geos::vertices(ctx, inter);
        double dz_min = std::numeric_limits<double>::infinity();
        for (const Point2& v : verts) {
          dz_min = std::min(dz_min, std::abs(laneZ(la, v) - laneZ(lb, v)));
          const double sa = la.centerline.project(v).s, sb = lb.centerline.project(v).s;
          o.s_lo = std::min(o.s_lo, sa);
          o.s_hi = std::max(o.s_hi, sa);
          o.other_lo = std::min(o.other_lo, sb);
          o.other_hi = std::max(o.other_hi, sb);
        }
        o.conflict = dz_min <= options.conflict_max_height_difference;  // else a footbridge over the road
      }
      overlaps[{la.lanelet_id, b}] = o;
    }
    if (!o.conflict) return;
    ConflictType type = ConflictType::Crossing;
    if (shareIdx(joins_to[a], joins_to[b])) {
      type = ConflictType::Merging;
    } else if (shareIdx(joins_from[a], joins_from[b])) {
      type = ConflictType::Diverging;
    }
    Conflict c{lb.id, type, o.area, o.s_lo, o.s_hi, o.other_lo, o.other_hi};
    const auto rule = priorityOf(la.regulatory, lb.regulatory);
    c.priority = rule.first;
    c.signalized = rule.second;
    relations_[a].conflicts.push_back(c);
  });
  // Deterministic order whatever the spatial grid's visiting order: by the vehicle lane's id.
  for (std::size_t a = 0; a < n; ++a) {
    if (!vru[a]) continue;
    auto& cs = relations_[a].conflicts;
    std::sort(cs.begin(), cs.end(), [](const Conflict& x, const Conflict& y) { return x.other < y.other; });
  }
}

}  // namespace core
}  // namespace interaction_lane_grid
