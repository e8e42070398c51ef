#include "interaction_lane_grid/core/grid/earliest_arrival.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <queue>
#include <string>

#include "interaction_lane_grid/core/common/errors.hpp"
#include "interaction_lane_grid/core/common/param_checks.hpp"
#include "interaction_lane_grid/core/grid/lane_grid.hpp"
#include "interaction_lane_grid/core/perception/objects.hpp"

namespace interaction_lane_grid {
namespace core {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// A lane change is placed this much earlier than the projection of the station says [m] (neighbour centerlines are
// not exactly parallel; as in the hidden space).
constexpr double kLateralSlackM = 1.0;

}  // namespace

void ArrivalParams::validate() const {
  requireParamIn("ArrivalParams", "max_acceleration_mps2", max_acceleration_mps2, 0.0, 15.0, true, "m/s^2");
  requireParamIn("ArrivalParams", "speed_factor", speed_factor, 1.0, 3.0, false, "");
  requireParamIn("ArrivalParams", "position_margin_m", position_margin_m, 0.0, 10.0, false, "m");
  requireParamIn("ArrivalParams", "ego_acceleration_mps2", ego_acceleration_mps2, 0.0, 5.0, true, "m/s^2");
  requireParamIn("ArrivalParams", "ego_max_speed_mps", ego_max_speed_mps, 0.0, 40.0, true, "m/s");
  requireParamIn("ArrivalParams", "ego_rear_overhang_m", ego_rear_overhang_m, 0.0, 20.0, false, "m");
  requireParamIn("ArrivalParams", "conflict_half_length_m", conflict_half_length_m, 0.0, 50.0, false, "m");
  requireParamIn("ArrivalParams", "min_margin_s", min_margin_s, 0.0, 10.0, false, "s");
}

double timeToCover(double distance, double v0, double accel, double v_cap) {
  if (!(distance > 0.0)) return 0.0;
  v0 = std::max(0.0, v0);
  v_cap = std::max(v_cap, v0);
  if (!(v_cap > 0.0)) return kInf;
  if (!(accel > 0.0)) return distance / v0;  // v0 = v_cap > 0 here, or v0 > 0 with no acceleration
  const double t_ramp = (v_cap - v0) / accel;
  const double d_ramp = v0 * t_ramp + 0.5 * accel * t_ramp * t_ramp;
  if (distance <= d_ramp) return (std::sqrt(v0 * v0 + 2.0 * accel * distance) - v0) / accel;
  return t_ramp + (distance - d_ramp) / v_cap;
}

void LaneReach::compute(const LaneMap& map, const std::unordered_set<LaneId>& lanes, LaneId lane, double s_rear,
                        double s_front, const std::vector<SealedStretch>* sealed, const HiddenSpaceTracker* slabs) {
  if (map.find(lane) == nullptr || lanes.count(lane) == 0) {
    throw InvalidArgument("lane reach: lane " + std::to_string(lane) + " is not in the map or the lane set");
  }
  if (!std::isfinite(s_rear) || !std::isfinite(s_front)) {
    throw InvalidArgument("lane reach: stations on lane " + std::to_string(lane) + " are not finite");
  }
  entries_.clear();
  struct Item {
    double d;
    LaneId lane;
    Entry e;
    LaneId via;  // the lane it came from sideways (a lane change or an overlap), 0 along the lanes
    bool operator>(const Item& o) const { return d > o.d; }
  };
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
  // An entry adds nothing when an existing one reaches every station at least as soon: lower or equal start and a
  // distance function (d + max(0, s - front)) nowhere greater.
  auto dominated = [&](LaneId l, const Entry& e) {
    auto it = entries_.find(l);
    if (it == entries_.end()) return false;
    for (const Entry& x : it->second) {
      if (x.terminal && (!e.terminal || x.hi < e.hi - 1e-9)) continue;  // a crossing's stretch covers no more
      if (x.lo <= e.lo + 1e-9 && x.d <= e.d + 1e-9 && x.d - x.front <= e.d - e.front + 1e-9) return true;
    }
    return false;
  };
  auto push = [&](LaneId l, Entry e, LaneId via) {
    if (lanes.count(l) == 0 || map.find(l) == nullptr) return;
    e.lo = std::max(0.0, e.lo);
    e.front = std::max(e.lo, e.front);
    if (!dominated(l, e)) queue.push({e.d, l, e, via});
  };
  push(lane, {std::min(s_rear, s_front), std::max(s_rear, s_front), 0.0}, 0);
  // Each lane keeps a handful of entries at most (dominance); the cap only guards against a pathological map.
  std::size_t budget = 64 * lanes.size() + 64;
  std::size_t extra_budget = 0;
  constexpr std::size_t kMaxExtraPops = 200000;
  while (!queue.empty() && budget-- > 0) {
    const Item it = queue.top();
    queue.pop();
    if (dominated(it.lane, it.e)) continue;
    entries_[it.lane].push_back(it.e);
    if (it.e.terminal) continue;  // on a crossing's stretch: it drives on along its own lane, not this one
    const Lane& ln = map.lane(it.lane);
    const LaneRelations& rel = map.relations(it.lane);
    const double len = ln.length();
    const Entry& e = it.e;
    // Along the lane into every successor: its front reaches the end after len - front.
    const double to_end = e.d + std::max(0.0, len - e.front);
    for (LaneId s : rel.successors) push(s, {0.0, 0.0, to_end}, 0);
    // Into a same-direction neighbour, at once, anywhere along what it may drive. Not straight back sideways into
    // the lane it came from (that only adds the slack again and again: it would walk the reach upstream).
    for (const auto& n : {rel.left, rel.right}) {
      if (!n || n->id == it.via || lanes.count(n->id) == 0 || map.find(n->id) == nullptr) continue;
      const Lane& other = map.lane(n->id);
      const double lo = other.centerline.project(ln.centerline.pointAt(std::min(e.lo, len))).s - kLateralSlackM;
      const double fr = other.centerline.project(ln.centerline.pointAt(std::min(e.front, len))).s - kLateralSlackM;
      push(n->id, {lo, std::max(lo, fr), e.d}, it.lane);
    }
    // Lanes driven the other way that it may take (an oncoming lane it may overtake into, the reverse of a two-way
    // lanelet): anywhere on them at once.
    std::vector<LaneId> whole;
    if (rel.reverse) whole.push_back(*rel.reverse);
    if (rel.oncoming_left && rel.oncoming_left->lane_change_allowed) whole.push_back(rel.oncoming_left->id);
    for (LaneId w : whole) {
      if (map.find(w) != nullptr && w != it.via) push(w, {0.0, map.lane(w).length(), e.d}, it.lane);
    }
    // Overlaps: where its reach meets the overlap stretch, it is on the other lane's stretch too (in the ego's
    // stream, for a decision, only where it may leave the path: a diverging lane).
    double sealed_from = kInf;
    if (sealed != nullptr) {
      for (const SealedStretch& z : *sealed) {
        if (z.lane == it.lane) sealed_from = std::min(sealed_from, z.from);
      }
    }
    for (std::size_t ci = 0; ci < rel.conflicts.size(); ++ci) {
      const Conflict& c = rel.conflicts[ci];
      const double a = std::min(c.s_begin, c.s_end), b = std::max(c.s_begin, c.s_end);
      if (b <= e.lo || c.other == it.via) continue;
      if (c.type != ConflictType::Diverging && a >= sealed_from - 1e-9) continue;
      const bool crossing = c.type == ConflictType::Crossing;
      const HiddenSpaceTracker::OverlapSlabs* sl = slabs != nullptr ? slabs->overlapSlabs(map, it.lane, ci) : nullptr;
      if (sl != nullptr && lanes.count(c.other) != 0) {
        // By the sub-stretch: once its front reaches a bin of the stretch it may stand on the stations that bin's
        // slab overlaps (a bin behind its rear, which it has left, does not count).
        for (std::size_t k = 0; k < sl->here.size() && k < sl->there.size(); ++k) {
          const StationInterval& h = sl->here[k];
          const StationInterval& q = sl->there[k];
          if (!(q.begin <= q.end) || h.end <= e.lo) continue;
          if (c.type != ConflictType::Diverging && h.begin >= sealed_from - 1e-9) break;
          Entry on{q.begin, q.end, e.d + std::max(0.0, h.begin - e.front)};
          if (crossing) {
            on.hi = q.end;
            on.terminal = true;
          }
          if (extra_budget++ < kMaxExtraPops) ++budget;  // a stretch's bins, not the lanes, bound their entries
          push(c.other, on, it.lane);
        }
        continue;
      }
      const double oa = std::min(c.other_s_begin, c.other_s_end), ob = std::max(c.other_s_begin, c.other_s_end);
      Entry on{oa, ob, e.d + std::max(0.0, a - e.front)};
      if (crossing) {
        on.hi = ob;
        on.terminal = true;
      }
      push(c.other, on, it.lane);
    }
  }
}

double LaneReach::distanceTo(LaneId lane, double s0, double s1) const {
  auto it = entries_.find(lane);
  if (it == entries_.end()) return kInf;
  double best = kInf;
  for (const Entry& e : it->second) {
    if (s1 <= e.lo || s0 >= e.hi) continue;  // the range lies wholly before (or past) where it can be
    best = std::min(best, e.d + std::max(0.0, s0 - e.front));
  }
  return best;
}

std::vector<SealedStretch> egoStream(const AreaOfInterest& aoi) {
  // From what the AOI message keeps too (the characterizer nodelet gets the AOI as a message): the path lanes in
  // driving order with their station ranges, the ego lane and station; pieces not found, nothing sealed.
  std::vector<SealedStretch> out;
  bool ahead = false;  // the pieces from the ego lane on
  for (const PathPiece& p : aoi.path) {
    if (!ahead && p.lane == aoi.ego_lane && !p.behind) {
      ahead = true;
      // The whole ego lane: whoever is on it is ahead of the ego, beside it (passing in its stream) or behind it (a
      // follower reaches any conflict ahead after the ego, or passes it and is ahead).
      if (!drivenAgainst(p.via)) out.push_back({p.lane, 0.0});
      continue;
    }
    if (!ahead || p.behind || drivenAgainst(p.via)) continue;
    const AoiLane* al = aoi.find(p.lane);
    if (al != nullptr && al->type == InteractionType::ChangingOncoming) continue;  // driven against its direction
    // A lane entered at its start is followed into; one entered further on is changed into there (traffic behind
    // the entry comes from behind the ego: not its stream).
    out.push_back({p.lane, p.s_begin > 1e-6 ? p.s_begin : 0.0});
  }
  return out;
}

void trackedArrivals(const LaneMap& map, const std::vector<TrackedObject>& objects, const ArrivalParams& params,
                     double default_speed_limit_mps, LaneGridResult& out, const std::vector<SealedStretch>& sealed,
                     const HiddenSpaceTracker* slabs) {
  if (out.objects.empty()) return;
  std::unordered_set<LaneId> lanes;
  double fastest = 0.0;
  bool any_open = false;  // a cell that no unseen road user reaches now (arrival > 0): only those can change
  // The stream's own lanes: their decision arrival is nobody's (+infinity) and no decision reads it.
  auto in_stream = [&](LaneId id) {
    return std::any_of(sealed.begin(), sealed.end(), [&](const SealedStretch& z) { return z.lane == id; });
  };
  std::vector<uint8_t> decide(out.lanes.size(), 0);
  for (std::size_t li = 0; li < out.lanes.size(); ++li) {
    const GridLane& gl = out.lanes[li];
    const Lane* l = map.find(gl.lane);
    if (l == nullptr) continue;
    lanes.insert(gl.lane);
    fastest = std::max(fastest, l->speed_limit_mps.value_or(default_speed_limit_mps));
    decide[li] = in_stream(gl.lane) ? 0 : 1;
    for (const GridCell& c : gl.cells) {
      any_open = any_open || c.earliest_arrival > 0.0 || (decide[li] && c.decision_arrival > 0.0);
    }
  }
  if (!any_open) return;
  std::unordered_map<int32_t, const TrackedObject*> by_id;
  for (const TrackedObject& o : objects) by_id.emplace(o.id, &o);
  LaneReach reach, reach_d;
  for (const ObjectUse& use : out.objects) {
    auto ob = by_id.find(use.id);
    if (ob == by_id.end() || lanes.count(use.lane) == 0) continue;
    const TrackedObject& o = *ob->second;

    // Its extent along the lane: half its diagonal either way (heading on the lane is not assumed), plus the margin.
    const double half = 0.5 * std::hypot(o.box.length, o.box.width) + params.position_margin_m;
    reach.compute(map, lanes, use.lane, use.s - half, use.s + half, nullptr, slabs);
    // The decision view's reach differs only where it gets into the ego's stream.
    bool into_stream = false;
    for (const SealedStretch& z : sealed) into_stream = into_stream || reach.reaches(z.lane);
    if (into_stream) reach_d.compute(map, lanes, use.lane, use.s - half, use.s + half, &sealed, slabs);
    const LaneReach& rd = into_stream ? reach_d : reach;
    const double v0 = o.speed();
    const double v_cap = std::max(v0, params.speed_factor * fastest);
    for (std::size_t li = 0; li < out.lanes.size(); ++li) {
      GridLane& gl = out.lanes[li];
      if (!reach.reaches(gl.lane)) continue;  // most lanes are upstream of, or beside, a given road user
      for (GridCell& c : gl.cells) {
        if (!(c.earliest_arrival > 0.0) && !(decide[li] && c.decision_arrival > 0.0)) continue;
        const double d = reach.distanceTo(gl.lane, c.s_begin, c.s_end);
        if (!std::isfinite(d)) continue;
        c.earliest_arrival = std::min(c.earliest_arrival, timeToCover(d, v0, params.max_acceleration_mps2, v_cap));
        if (!decide[li]) continue;
        const double dd = into_stream ? rd.distanceTo(gl.lane, c.s_begin, c.s_end) : d;
        if (std::isfinite(dd)) {
          c.decision_arrival = std::min(c.decision_arrival, timeToCover(dd, v0, params.max_acceleration_mps2, v_cap));
        }
      }
    }
  }
}

double egoClearTime(double distance_m, double speed_mps, const ArrivalParams& params) {
  return timeToCover(distance_m, speed_mps, params.ego_acceleration_mps2,
                     std::max(params.ego_max_speed_mps, std::max(0.0, speed_mps)));
}

void decideConflicts(const LaneMap& map, const AreaOfInterest& aoi, const ArrivalParams& params, LaneGridResult& out) {
  for (std::size_t li = 0; li < out.lanes.size() && li < aoi.lanes.size(); ++li) {
    const AoiLane& al = aoi.lanes[li];
    GridLane& gl = out.lanes[li];
    const bool give_way = al.type == InteractionType::Merging || al.type == InteractionType::Crossing ||
                          al.type == InteractionType::ChangingOncoming;
    // The lane that itself interacts (not an upstream continuation: its road users reach the conflict through it).
    if (al.order != 1 || !give_way || al.leads_into != 0 || al.interaction.lane != al.lane || gl.cells.empty()) {
      continue;
    }
    // The conflict area on this lane, and how far past the interaction point along the path it reaches: the map's
    // overlap with the path lane nearest the point, else conflict_half_length_m either way.
    double lo = al.interaction.s - params.conflict_half_length_m;
    double hi = al.interaction.s + params.conflict_half_length_m;
    double beyond = params.conflict_half_length_m;
    if (map.find(al.lane) != nullptr) {
      double nearest = kInf;
      for (const Conflict& c : map.relations(al.lane).conflicts) {
        if (c.other != al.interaction.other) continue;
        const double a = std::min(c.s_begin, c.s_end), b = std::max(c.s_begin, c.s_end);
        const double gap = al.interaction.s < a   ? a - al.interaction.s
                           : al.interaction.s > b ? al.interaction.s - b
                                                  : 0;
        if (gap >= nearest) continue;
        nearest = gap;
        lo = a;
        hi = b;
        beyond = std::max(0.0, std::max(c.other_s_begin, c.other_s_end) - al.interaction.other_s);
      }
    }
    double arrival = kInf, arrival_all = kInf;
    const GridCell* closest = nullptr;
    bool any = false;
    for (const GridCell& c : gl.cells) {
      if (closest == nullptr ||
          std::abs(c.distance - gl.interaction_distance) < std::abs(closest->distance - gl.interaction_distance)) {
        closest = &c;
      }
      if (c.s_end <= lo || c.s_begin >= hi) continue;
      any = true;
      arrival = std::min(arrival, c.decision_arrival);
      arrival_all = std::min(arrival_all, c.earliest_arrival);
    }
    if (!any) {  // the AOI pruned the stretch: the cell nearest the point
      arrival = closest->decision_arrival;
      arrival_all = closest->earliest_arrival;
      lo = closest->s_begin;
      hi = closest->s_end;
    }
    gl.conflict_evaluated = true;
    gl.conflict_arrival = arrival;
    gl.conflict_arrival_all = arrival_all;
    gl.conflict_s_begin = lo;
    gl.conflict_s_end = hi;
    gl.ego_clear_time =
        egoClearTime(al.interaction.distance + beyond + params.ego_rear_overhang_m, aoi.ego_speed, params);
    gl.decision_margin = arrival - gl.ego_clear_time;
    gl.go = gl.decision_margin >= params.min_margin_s;
  }
}

}  // namespace core
}  // namespace interaction_lane_grid
