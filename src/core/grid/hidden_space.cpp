#include "interaction_lane_grid/core/grid/hidden_space.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <queue>
#include <tuple>
#include <unordered_set>

#include "interaction_lane_grid/core/common/errors.hpp"
#include "interaction_lane_grid/core/common/geos.hpp"
#include "interaction_lane_grid/core/common/param_checks.hpp"

namespace interaction_lane_grid {
namespace core {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// Neighbour stations are matched by projecting the centerline; the match is moved this far upstream [m] so that
// a lane change is never placed later than it could happen (neighbour centerlines are not exactly parallel).
constexpr double kLateralSlackM = 1.0;
// Seen-free stretches closer than this to a lane's end count as reaching it [m] (cell edges are the lane's stations).
constexpr double kJoinSlackM = 1e-3;
// Joined stretches are followed through at most this many lane boundaries (a cycle of short lanes ends there).
constexpr int kMaxJoinDepth = 8;
// Probed slabs [m]: the raster of HiddenSpaceTracker::accounted().
constexpr double kProbeStepM = 1.0;
// Probing a range stops this many slabs in a row not free after (from either end).
constexpr int kProbeMisses = 3;
// The other lane's stations a slab overlaps are widened by this much at both ends [m]: they are the projections of
// the overlap's vertices, and a point between two vertices may project a little beyond both on a curved centerline.
constexpr double kSlabSlackM = 0.1;
// The other lane's polygon is cut this far around its overlap stretch before a slab is intersected with it [m].
constexpr double kSlabCutM = 5.0;
// Overlap stretches longer than this many bins are coupled whole (see HiddenSpaceTracker::slabs()).
constexpr double kMaxSlabBins = 4000.0;

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%g", v);
  return buf;
}

// Sorted, merged copy of the ranges.
std::vector<StationInterval> merged(std::vector<StationInterval> v) {
  std::sort(v.begin(), v.end(), [](const StationInterval& a, const StationInterval& b) { return a.begin < b.begin; });
  std::vector<StationInterval> out;
  for (const auto& i : v) {
    if (!out.empty() && i.begin <= out.back().end + 1e-9) {
      out.back().end = std::max(out.back().end, i.end);
    } else {
      out.push_back(i);
    }
  }
  return out;
}

// The parts of sorted disjoint `set` outside every range of `cut` (sorted, disjoint).
std::vector<StationInterval> subtract(const std::vector<StationInterval>& set,
                                      const std::vector<StationInterval>& cut) {
  std::vector<StationInterval> rest;
  for (StationInterval piece : set) {
    for (const StationInterval& f : cut) {
      if (f.end <= piece.begin || f.begin >= piece.end) continue;
      if (f.begin > piece.begin) rest.push_back({piece.begin, f.begin});
      piece.begin = std::max(piece.begin, f.end);
      if (piece.begin >= piece.end) break;
    }
    if (piece.end - piece.begin > 1e-9) rest.push_back(piece);
  }
  return rest;
}

// The parts of sorted disjoint `a` inside sorted disjoint `b`.
std::vector<StationInterval> intersect(const std::vector<StationInterval>& a, const std::vector<StationInterval>& b) {
  std::vector<StationInterval> out;
  for (const StationInterval& x : a) {
    for (const StationInterval& y : b) {
      const double lo = std::max(x.begin, y.begin), hi = std::min(x.end, y.end);
      if (hi - lo > 1e-9) out.push_back({lo, hi});
    }
  }
  return merged(std::move(out));
}

}  // namespace

void HiddenSpaceParams::validate() const {
  requireParamIn("HiddenSpaceParams", "bin_length_m", bin_length_m, 0.05, 5.0, false, "m");
  requireParamIn("HiddenSpaceParams", "speed_factor", speed_factor, 1.0, 3.0, false, "");
  requireParamIn("HiddenSpaceParams", "default_speed_limit_mps", default_speed_limit_mps, 0.0, 70.0, true, "m/s");
  requireParamIn("HiddenSpaceParams", "pedestrian_speed_mps", pedestrian_speed_mps, 0.0, 15.0, true, "m/s");
  requireParamIn("HiddenSpaceParams", "cyclist_speed_mps", cyclist_speed_mps, 0.0, 25.0, true, "m/s");
  requireParamIn("HiddenSpaceParams", "max_frame_gap_s", max_frame_gap_s, 0.0, 60.0, true, "s");
  requireParamIn("HiddenSpaceParams", "max_ego_jump_m", max_ego_jump_m, 0.0, 1000.0, true, "m");
  requireParamIn("HiddenSpaceParams", "scan_duration_s", scan_duration_s, 0.0, 1.0, false, "s");
  requireParamIn("HiddenSpaceParams", "free_margin_m", free_margin_m, 0.0, 10.0, false, "m");
  requireParamIn("HiddenSpaceParams", "probe_length_m", probe_length_m, 0.0, 500.0, false, "m");
}

double worstCaseSpeedMps(const Lane& lane, const HiddenSpaceParams& params) {
  if (!lane.vru()) return lane.speed_limit_mps.value_or(params.default_speed_limit_mps);
  double v = 0.0;
  if (lane.participants & kParticipantPedestrian) v = params.pedestrian_speed_mps;
  if (lane.participants & kParticipantBicycle) v = std::max(v, params.cyclist_speed_mps);
  return v;
}

namespace {

// overlapStations() with a caller's GEOS context: the slab [s0, s1] of `lane` cut with the other lane's polygon
// around where the slab projects (within its overlap stretch `there`, kSlabCutM around it).
std::optional<StationInterval> slabStations(geos::Context& ctx, const Lane& lane, const Lane& other,
                                            const StationInterval& there, double s0, double s1) {
  const Ring2 ring = lane.slicePolygon(s0, s1);
  double p0 = kInf, p1 = -kInf;
  for (const Point2& p : ring) {
    const double s = other.centerline.project(p).s;
    p0 = std::min(p0, s);
    p1 = std::max(p1, s);
  }
  double c0 = std::max({0.0, there.begin - kSlabCutM, p0 - kSlabCutM});
  double c1 = std::min({other.length(), there.end + kSlabCutM, p1 + kSlabCutM});
  if (!(c1 > c0)) {  // the slab projects away from the stretch (a lane curving back): the whole stretch
    c0 = std::max(0.0, there.begin - kSlabCutM);
    c1 = std::min(other.length(), there.end + kSlabCutM);
  }
  const geos::Geometry slab = geos::makePolygon(ctx, ring);
  const geos::Geometry cut = geos::makePolygon(ctx, c1 > c0 ? other.slicePolygon(c0, c1) : other.polygon);
  const geos::Geometry both = geos::intersection(ctx, slab, cut);
  double lo = kInf, hi = -kInf;
  for (const Point2& p : geos::vertices(ctx, both)) {
    const double s = other.centerline.project(p).s;
    lo = std::min(lo, s);
    hi = std::max(hi, s);
  }
  if (!(lo <= hi)) return std::nullopt;  // the slab does not touch the other lane
  return StationInterval{std::max(0.0, lo - kSlabSlackM), std::min(other.length(), hi + kSlabSlackM)};
}

}  // namespace

std::optional<StationInterval> overlapStations(const LaneMap& map, LaneId lane, const Conflict& c, double s0,
                                               double s1) {
  const Lane* here = map.find(lane);
  const Lane* other = map.find(c.other);
  if (here == nullptr || other == nullptr) {
    throw InvalidArgument("overlap stations: lane " + std::to_string(here == nullptr ? lane : c.other) +
                          " is not in the map");
  }
  if (!std::isfinite(s0) || !std::isfinite(s1) || !(s1 > s0)) {
    throw InvalidArgument("overlap stations: the slab [" + num(s0) + ", " + num(s1) + "] of lane " +
                          std::to_string(lane) + " is not a finite range of positive length");
  }
  geos::Context ctx;
  const StationInterval there{std::min(c.other_s_begin, c.other_s_end), std::max(c.other_s_begin, c.other_s_end)};
  const double a = std::max(0.0, s0), b = std::min(here->length(), s1);
  if (!(b > a)) return std::nullopt;
  return slabStations(ctx, *here, *other, there, a, b);
}

const HiddenSpaceTracker::View HiddenSpaceTracker::kAll{&LaneState::set, &LaneState::coupled, &LaneState::arrival,
                                                        false};
const HiddenSpaceTracker::View HiddenSpaceTracker::kDecision{&LaneState::set_d, &LaneState::coupled_d,
                                                             &LaneState::arrival_d, true};

HiddenSpaceTracker::HiddenSpaceTracker(const HiddenSpaceParams& params) : params_(params) { params_.validate(); }

bool HiddenSpaceTracker::meets(const View& view, const LaneState& l, double a, double b, bool no_sealed) const {
  if (no_sealed && view.decision) b = std::min(b, l.sealed_from);
  if (!(b > a)) return false;
  for (const StationInterval& q : l.*view.set) {
    if (q.begin < b && q.end > a) return true;
  }
  return false;
}

void HiddenSpaceTracker::reset() {
  lanes_.clear();
  free_.clear();
  last_stamp_ns_.reset();
}

int HiddenSpaceTracker::bins(double length) const {
  return std::max(1, static_cast<int>(std::ceil(length / params_.bin_length_m - 1e-9)));
}

int HiddenSpaceTracker::binOf(double s, const LaneState& l) const {
  const int k = static_cast<int>(std::floor(s / params_.bin_length_m));
  return std::clamp(k, 0, bins(l.length) - 1);
}

bool HiddenSpaceTracker::openStart(const LaneMap& map, LaneId lane) const {
  const LaneRelations& rel = map.relations(lane);
  if (rel.predecessors.empty()) return true;
  for (LaneId p : rel.predecessors) {
    if (lanes_.count(p) == 0) return true;
  }
  return false;
}

bool HiddenSpaceTracker::openEverywhere(const LaneMap& map, LaneId lane) const {
  const LaneRelations& rel = map.relations(lane);
  for (const auto& n : {rel.left, rel.right}) {
    if (n && lanes_.count(n->id) == 0) return true;  // an unseen neighbour may change in anywhere
  }
  if (rel.reverse) return true;  // the same space driven the other way
  if (rel.oncoming_left) {
    if (rel.oncoming_left->lane_change_allowed) return true;
    if (map.find(rel.oncoming_left->id) != nullptr) {
      const auto& back = map.relations(rel.oncoming_left->id).oncoming_left;
      if (back && back->lane_change_allowed) return true;  // overtakers from the oncoming lane
    }
  }
  return false;
}

std::vector<HiddenSpaceTracker::Overlap> HiddenSpaceTracker::overlaps(const LaneMap& map, LaneId lane) const {
  std::vector<Overlap> out;
  const std::vector<Conflict>& conflicts = map.relations(lane).conflicts;
  for (std::size_t ci = 0; ci < conflicts.size(); ++ci) {
    const Conflict& c = conflicts[ci];
    Overlap o{{std::min(c.s_begin, c.s_end), std::max(c.s_begin, c.s_end)},
              c.other,
              {std::min(c.other_s_begin, c.other_s_end), std::max(c.other_s_begin, c.other_s_end)},
              c.type == ConflictType::Crossing,
              c.type == ConflictType::Merging,
              nullptr};
    if (lanes_.count(lane) != 0 && lanes_.count(c.other) != 0) o.slabs = &slabs(map, lane, ci, o);
    out.push_back(o);
  }
  return out;
}

const HiddenSpaceTracker::OverlapSlabs& HiddenSpaceTracker::slabs(const LaneMap& map, LaneId lane, std::size_t ci,
                                                                  const Overlap& o) const {
  auto [it, fresh] = slabs_.try_emplace({lane, ci});
  OverlapSlabs& out = it->second;
  if (!fresh) return out;
  // Per bin of this lane over its stretch: the part of the bin in the stretch, and the other lane's stations its
  // slab overlaps (geometry: the slab cut with the other lane's polygon). Where GEOS cannot tell, the whole of the
  // other lane's stretch (what every bin was coupled to before).
  const Lane& here = map.lane(lane);
  const Lane& other = map.lane(o.other);
  // One bin beyond the stretch at both ends: the stretch is where the overlap's vertices project, and a point
  // between two of them may project a little beyond (a slab that does not touch the other lane couples nothing).
  const double bin = params_.bin_length_m;
  const double a = std::max(0.0, o.here.begin - bin), b = std::min(here.length(), o.here.end + bin);
  out.first_bin = std::min(static_cast<int>(std::floor(a / bin)), bins(here.length()) - 1);
  // A stretch of kilometres (two lanes drawn over each other) keeps the whole-stretch coupling: the geometry per
  // bin would cost seconds once, for lanes that cover each other anyway.
  const bool geometry = (b - a) / bin <= kMaxSlabBins;
  geos::Context ctx;
  for (int k = out.first_bin;; ++k) {
    const double s0 = std::max(a, k * bin), s1 = std::min(b, (k + 1) * bin);
    if (k > out.first_bin && !(s1 > s0)) break;
    out.here.push_back({s0, std::max(s0, s1)});
    std::optional<StationInterval> there = o.there;
    if (geometry && s1 - s0 > 1e-6) {
      try {
        there = slabStations(ctx, here, other, o.there, s0, s1);
      } catch (const Error&) {
        there = o.there;
      }
    }
    // None: the slab does not touch the other lane (begin > end never meets a range).
    out.there.push_back(there ? *there : StationInterval{kInf, -kInf});
    if (!(s1 < b)) break;
  }
  return out;
}

namespace {
// Whether any of the sorted ranges `set` reaches into [a, b].
bool anyIn(const std::vector<StationInterval>& set, double a, double b) {
  if (!(b > a)) return false;
  for (const StationInterval& q : set) {
    if (q.begin < b && q.end > a) return true;
  }
  return false;
}
}  // namespace

void HiddenSpaceTracker::coupleOverlaps(const LaneMap& map, const View& view) {
  // Per bin of an overlap stretch: the bin is added where the other lane's set meets the stations the bin's slab
  // overlaps (an untracked other lane: the whole stretch). A piece added from lane M stands for a road user of M's
  // set standing on both lanes: it does not couple back into M (that would walk it along the overlap bin by bin in
  // no time), only on into third lanes. Repeated until nothing grows.
  struct Piece {
    StationInterval r;
    LaneId via;  // the lane it came from (0: the lane's own set)
  };
  std::unordered_map<LaneId, std::vector<Piece>> added, fresh;
  for (auto& [id, l] : lanes_) {
    for (const StationInterval& r : l.*view.set) fresh[id].push_back({r, 0});
  }
  const std::unordered_map<LaneId, std::vector<StationInterval>> own = [&] {
    std::unordered_map<LaneId, std::vector<StationInterval>> m;
    for (auto& [id, l] : lanes_) m[id] = l.*view.set;
    return m;
  }();
  for (std::size_t round = 0; round < 2 * lanes_.size() + 2 && !fresh.empty(); ++round) {
    std::unordered_map<LaneId, std::vector<Piece>> next;
    for (auto& [id, l] : lanes_) {
      for (const Overlap& o : overlaps(map, id)) {
        if (o.crossing) continue;  // occupancy only: coupleCrossings()
        std::vector<Piece> candidates;
        auto it = lanes_.find(o.other);
        if (it == lanes_.end()) {
          if (round == 0)
            candidates.push_back({{std::max(0.0, o.here.begin), std::min(l.length, o.here.end)}, o.other});
        } else {
          auto src = fresh.find(o.other);
          if (src == fresh.end()) continue;
          // A lead vehicle on the path's stretch of a merge drives on along the path ahead of the ego: in the
          // decision view it does not stand on this lane.
          const double cut = view.decision && o.merging ? it->second.sealed_from : kInf;
          std::vector<StationInterval> from;
          for (const Piece& p : src->second) {
            if (p.via != id) from.push_back({p.r.begin, std::min(p.r.end, cut)});
          }
          if (from.empty()) continue;
          for (std::size_t k = 0; k < o.slabs->here.size(); ++k) {
            const StationInterval& t = o.slabs->there[k];
            if (anyIn(from, t.begin, t.end)) candidates.push_back({o.slabs->here[k], o.other});
          }
        }
        for (const Piece& c : candidates) {
          if (!(c.r.end > c.r.begin)) continue;
          auto covers = [&](const StationInterval& q) { return q.begin <= c.r.begin && q.end >= c.r.end; };
          const auto& mine = own.at(id);
          if (std::any_of(mine.begin(), mine.end(), covers)) continue;
          auto& done = added[id];
          if (std::any_of(done.begin(), done.end(), [&](const Piece& p) { return p.via == c.via && covers(p.r); })) {
            continue;
          }
          done.push_back(c);
          next[id].push_back(c);
        }
      }
    }
    fresh = std::move(next);
  }
  for (auto& [id, pieces] : added) {
    std::vector<StationInterval>& set = lanes_.at(id).*view.set;
    for (const Piece& p : pieces) set.push_back(p.r);
    set = merged(std::move(set));
  }
}

void HiddenSpaceTracker::coupleCrossings(const LaneMap& map, const View& view) {
  for (auto& [id, l] : lanes_) {
    std::vector<StationInterval> coupled;
    for (const Overlap& o : overlaps(map, id)) {
      if (!o.crossing) continue;
      auto it = lanes_.find(o.other);
      // An untracked crossing lane: anything may stand on it.
      if (it == lanes_.end()) {
        coupled.push_back({std::max(0.0, o.here.begin), std::min(l.length, o.here.end)});
        continue;
      }
      // Per bin: where the other lane's set meets the stations the bin's slab overlaps. A lead vehicle crossing on
      // the path drives on along it ahead of the ego: not in the decision view.
      const LaneState& m = it->second;
      const double cut = view.decision ? m.sealed_from : kInf;
      for (std::size_t k = 0; k < o.slabs->here.size(); ++k) {
        const StationInterval& t = o.slabs->there[k];
        if (anyIn(m.*view.set, t.begin, std::min(t.end, cut)) && o.slabs->here[k].end > o.slabs->here[k].begin) {
          coupled.push_back(o.slabs->here[k]);
        }
      }
    }
    l.*view.coupled = merged(std::move(coupled));
  }
}

void HiddenSpaceTracker::update(const LaneMap& map, uint64_t map_generation, int64_t stamp_ns, const Point2& ego_xy,
                                const std::vector<LaneObservation>& observed, const ProbeFree& probe_free,
                                const std::vector<SealedStretch>& sealed) {
  // Inputs first: nothing changes when they are bad.
  std::unordered_set<LaneId> seen;
  for (const LaneObservation& o : observed) {
    if (map.find(o.lane) == nullptr) {
      throw InvalidArgument("hidden space: lane " + std::to_string(o.lane) + " is not in the map");
    }
    if (!seen.insert(o.lane).second) {
      throw InvalidArgument("hidden space: lane " + std::to_string(o.lane) + " observed twice in one frame");
    }
    for (const auto* ranges : {&o.seen_free, &o.probe, &o.explained}) {
      for (const StationInterval& i : *ranges) {
        if (!std::isfinite(i.begin) || !std::isfinite(i.end)) {
          throw InvalidArgument("hidden space: lane " + std::to_string(o.lane) +
                                " has a seen-free, probe or explained "
                                "range [" +
                                num(i.begin) + ", " + num(i.end) + "] that is not finite");
        }
      }
    }
    if (o.hold && !(std::isfinite(o.hold->s_begin) && std::isfinite(o.hold->s_end) && o.hold->s_end > o.hold->s_begin &&
                    std::isfinite(o.hold->release_s) && o.hold->release_s >= 0.0)) {
      throw InvalidArgument("hidden space: lane " + std::to_string(o.lane) + " has a hold [" + num(o.hold->s_begin) +
                            ", " + num(o.hold->s_end) + "] released at " + num(o.hold->release_s) +
                            " s: not a finite stretch of positive length with a finite release >= 0");
    }
  }
  if (!std::isfinite(ego_xy.x()) || !std::isfinite(ego_xy.y())) {
    throw InvalidArgument("hidden space: the ego position is not finite");
  }
  for (const SealedStretch& z : sealed) {
    if (!std::isfinite(z.from)) {
      throw InvalidArgument("hidden space: the ego's stream on lane " + std::to_string(z.lane) + " starts at " +
                            num(z.from) + ", not a finite station");
    }
  }

  // The overlaps' geometry per bin (slabs()) holds while the map does.
  if (slabs_generation_ != map_generation || slabs_map_ != &map) {
    slabs_.clear();
    slabs_generation_ = map_generation;
    slabs_map_ = &map;
  }
  // Continue from the last frame, or start afresh (and say why).
  last_reset_.clear();
  double dt = 0.0;
  if (!last_stamp_ns_) {
    last_reset_ = "first frame";
  } else if (map_generation != map_generation_) {
    last_reset_ = "the map changed";
  } else {
    dt = 1e-9 * static_cast<double>(stamp_ns - *last_stamp_ns_);
    if (dt < 0.0) {
      last_reset_ = "time went back " + num(-dt) + " s";
    } else if (dt > params_.max_frame_gap_s) {
      last_reset_ = "a gap of " + num(dt) + " s between frames";
    } else if ((ego_xy - last_ego_).norm() > params_.max_ego_jump_m) {
      last_reset_ = "the ego jumped " + num((ego_xy - last_ego_).norm()) + " m";
    }
  }
  if (!last_reset_.empty()) {
    lanes_.clear();
    dt = 0.0;
  }

  // Keep only the lanes tracked now; a lane that has just become tracked is entirely in the set (nothing is known
  // of its past).
  std::unordered_map<LaneId, LaneState> next;
  for (const LaneObservation& o : observed) {
    auto it = lanes_.find(o.lane);
    if (it != lanes_.end()) {
      next.emplace(o.lane, std::move(it->second));
      continue;
    }
    const Lane& lane = map.lane(o.lane);
    LaneState l;
    l.id = o.lane;
    l.length = lane.length();
    l.vmax = (lane.vru() ? 1.0 : params_.speed_factor) * worstCaseSpeedMps(lane, params_);
    l.set = {{0.0, l.length}};
    l.set_d = l.set;
    next.emplace(o.lane, std::move(l));
  }
  lanes_ = std::move(next);
  // This frame's ego stream (the decision view).
  for (auto& [id, l] : lanes_) l.sealed_from = kInf;
  for (const SealedStretch& z : sealed) {
    auto it = lanes_.find(z.lane);
    if (it != lanes_.end()) it->second.sealed_from = std::min(it->second.sealed_from, std::max(0.0, z.from));
  }
  // The decision view differs only where the stream has a merge or a crossing; elsewhere it is the set itself (a
  // superset of the decision view's own: conservative), and is not computed twice.
  bool decision_differs = false;
  for (const auto& [id, l] : lanes_) {
    if (!(l.sealed_from < l.length)) continue;
    for (const Overlap& o : overlaps(map, id)) {
      decision_differs = decision_differs || ((o.merging || o.crossing) && o.here.end > l.sealed_from);
    }
  }
  // Holds (LaneHold): one that continues (the same blocker closes the lane again, and it could not have opened a
  // gap since the last frame) holds this frame's growth, and what its stretch took out stays out (it is the
  // blocker's, still there). Then this frame's hold replaces the last.
  for (const LaneObservation& o : observed) {
    LaneState& l = lanes_.at(o.lane);
    l.held_begin = kInf;
    l.held_from = -kInf;
    l.held_to = kInf;
    const bool continues = dt > 0.0 && l.hold && o.hold && l.hold->id == o.hold->id && l.hold->release_s >= dt;
    l.zone_added = false;
    if (continues) {
      // What the stretch's near trim leaves in the set (free_margin_m) is upstream of the blocker: its place carries
      // the same pose error. All of what the set holds of the stretch, if that can only have come from upstream.
      l.held_from = l.zone_upstream ? l.hold->s_end : l.hold->s_begin + params_.free_margin_m;
      l.held_to = std::max(l.hold->s_end, o.hold->s_end);
      l.held_begin = std::min(l.hold->s_begin, o.hold->s_begin);
      const std::vector<StationInterval> zone{{l.hold->s_begin, l.hold->s_end}};
      l.explained = subtract(merged(std::move(l.explained)), zone);
      l.explained_d = subtract(merged(std::move(l.explained_d)), zone);
    }
    if (!continues) l.zone_upstream = false;
    l.hold = o.hold;
  }
  // Last frame's explained stretches go back into the set before it grows: the road users there are seen again
  // (explained now) or unseen now, somewhere they could have driven to.
  for (auto& [id, l] : lanes_) {
    if (!l.explained.empty()) {
      l.set.insert(l.set.end(), l.explained.begin(), l.explained.end());
      l.set = merged(std::move(l.set));
      l.explained.clear();
    }
    if (!l.explained_d.empty()) {
      l.set_d.insert(l.set_d.end(), l.explained_d.begin(), l.explained_d.end());
      l.set_d = merged(std::move(l.set_d));
      l.explained_d.clear();
    }
  }
  if (dt > 0.0) {
    grow(map, dt, kAll);
    if (decision_differs) grow(map, dt, kDecision);
  }

  // What is seen free (or explained by a tracked road user) now leaves the set. The stretches of every lane first
  // (they are joined across lane boundaries), then their ends trimmed: the sweep's duration and the pose error.
  free_.clear();
  double vmax_all = 0.0;
  for (const LaneObservation& o : observed) vmax_all = std::max(vmax_all, lanes_.at(o.lane).vmax);
  // A piece of the set near a lane's end (start) makes the start of its successors (the end of its predecessors)
  // worth probing: that decides whether the stretch joins across the boundary.
  std::unordered_map<LaneId, std::vector<StationInterval>> near;
  const double reach_all = params_.free_margin_m + vmax_all * params_.scan_duration_s + kProbeStepM;
  for (const auto& [id, l] : lanes_) {
    if (l.set.empty()) continue;
    const LaneRelations& rel = map.relations(id);
    if (l.set.back().end >= l.length - reach_all) {
      for (LaneId s : rel.successors) near[s].push_back({0.0, reach_all});
    }
    if (l.set.front().begin <= reach_all) {
      for (LaneId p : rel.predecessors) {
        auto it = lanes_.find(p);
        if (it != lanes_.end()) near[p].push_back({it->second.length - reach_all, it->second.length});
      }
    }
  }
  static const std::vector<StationInterval> kNone;
  for (const LaneObservation& o : observed) {
    auto it = near.find(o.lane);
    // A lane open everywhere is whole in the set again at the next frame, and at 0 everywhere now: not probed.
    static const ProbeFree kNoProbe;
    const ProbeFree& probe = openEverywhere(map, o.lane) ? kNoProbe : probe_free;
    free_[o.lane] = accounted(o, lanes_.at(o.lane), it == near.end() ? kNone : it->second, probe);
  }
  std::unordered_map<LaneId, std::vector<StationInterval>> trimmed;  // what leaves the set, per lane
  for (const LaneObservation& o : observed) {
    LaneState& l = lanes_.at(o.lane);
    const double tail = params_.free_margin_m + l.vmax * params_.scan_duration_s;
    // Across a lane boundary the road user may drive on at the fastest tracked lane's v_max.
    const double tail_all = params_.free_margin_m + vmax_all * params_.scan_duration_s;
    std::vector<StationInterval> free;
    for (StationInterval f : free_.at(o.lane)) {
      double lose_begin = params_.free_margin_m, lose_end = tail;
      if (f.begin <= kJoinSlackM) {
        const LaneRelations& rel = map.relations(o.lane);
        double up = rel.predecessors.empty() ? 0.0 : kInf;
        for (LaneId p : rel.predecessors) up = std::min(up, freeUpstream(map, p, params_.free_margin_m, 0));
        lose_begin = std::max(0.0, params_.free_margin_m - up);
      }
      if (f.end >= l.length - kJoinSlackM) {
        const LaneRelations& rel = map.relations(o.lane);
        double down = rel.successors.empty() ? 0.0 : kInf;
        for (LaneId sc : rel.successors) down = std::min(down, freeDownstream(map, sc, tail_all, 0));
        if (down > 0.0) lose_end = std::max(0.0, tail_all - down);
      }
      f.begin += lose_begin;
      f.end -= lose_end;
      if (f.end > f.begin) free.push_back(f);
    }
    free = merged(std::move(free));
    // What an explained stretch takes out of the set goes back at the next frame (the road user may be lost from
    // tracking); only what it took: a tracked road user that drove into stretches seen free is not in the set (no
    // unseen one could be there), and putting its cells in would start a hidden front behind it.
    l.explained = intersect(merged(o.explained), l.set);
    l.explained_d = intersect(merged(o.explained), l.set_d);
    l.set = subtract(l.set, free);
    l.set_d = subtract(l.set_d, free);
    trimmed[o.lane] = std::move(free);
  }
  // Crossing occupancy from the other lanes' sets now, less what this lane sees free itself.
  coupleCrossings(map, kAll);
  if (decision_differs) coupleCrossings(map, kDecision);
  for (auto& [id, l] : lanes_) {
    l.coupled = subtract(l.coupled, trimmed[id]);
    l.coupled_d = subtract(l.coupled_d, trimmed[id]);
  }

  // The holds' stretches: what the set holds of them is from upstream only if it was so and nothing else came in,
  // or if nothing is there now (but what the near trim leaves: upstream, see above).
  for (auto& [id, l] : lanes_) {
    if (!l.hold) continue;
    const bool kept = l.zone_upstream && std::isfinite(l.held_to) && !l.zone_added;
    const std::vector<StationInterval> rest =
        intersect(l.set, {{l.hold->s_begin + params_.free_margin_m, l.hold->s_end}});
    l.zone_upstream = kept || rest.empty();
  }
  map_generation_ = map_generation;  // before computeArrivals(): its cache is keyed on it
  computeArrivals(map, kAll);
  if (decision_differs) {
    computeArrivals(map, kDecision);
  } else {
    for (auto& [id, l] : lanes_) {
      l.set_d = l.set;
      l.explained_d = l.explained;
      l.coupled_d = l.coupled;
      l.arrival_d = l.arrival;
    }
  }
  last_stamp_ns_ = stamp_ns;
  last_ego_ = ego_xy;
}

std::vector<StationInterval> HiddenSpaceTracker::accounted(const LaneObservation& o, const LaneState& l,
                                                           const std::vector<StationInterval>& near,
                                                           const ProbeFree& probe_free) const {
  std::vector<StationInterval> f = o.seen_free;
  f.insert(f.end(), o.explained.begin(), o.explained.end());
  if (probe_free && !o.probe.empty()) {
    // Slabs on a fixed raster of kProbeStepM, where the set is and as far around it as the trims reach (what lies
    // beyond a piece of the set decides how much of it the trims take).
    const double around = params_.free_margin_m + l.vmax * params_.scan_duration_s + kProbeStepM;
    std::vector<StationInterval> wanted = near;  // what the neighbouring lanes' trims reach into this one
    for (const StationInterval& r : l.set) wanted.push_back({r.begin - around, r.end + around});
    wanted = merged(std::move(wanted));
    for (const StationInterval& p : merged(o.probe)) {
      const double p0 = std::max(0.0, p.begin), p1 = std::min(l.length, p.end);
      for (const StationInterval& w : wanted) {
        const double a = std::max(p0, w.begin), b = std::min(p1, w.end);
        if (!(b > a)) continue;
        // From both ends inward, each way until kProbeMisses slabs in a row are not free: a stretch the grid does
        // not see costs a few probes per frame, not one per metre (what lies beyond stays in the set: safe).
        const long k_lo = static_cast<long>(std::floor(a / kProbeStepM));
        const long k_hi = static_cast<long>(std::ceil(b / kProbeStepM)) - 1;
        auto probe_at = [&](long k) {
          const double s0 = std::max(p0, k * kProbeStepM), s1 = std::min(p1, (k + 1) * kProbeStepM);
          if (!(s1 - s0 > kJoinSlackM)) return true;
          if (!probe_free(o.lane, s0, s1)) return false;
          f.push_back({s0, s1});
          return true;
        };
        long up = k_lo;
        for (int misses = 0; up <= k_hi && misses < kProbeMisses; ++up) misses = probe_at(up) ? 0 : misses + 1;
        for (long k = k_hi, misses = 0; k >= up && misses < kProbeMisses; --k) misses = probe_at(k) ? 0 : misses + 1;
      }
    }
  }
  // Ends within kJoinSlackM of the lane's ends reach them (cell and slab edges are stations of the lane, up to
  // rounding; the trims take far more than this wherever a stretch does not join the next lane's).
  for (StationInterval& i : f) {
    if (i.begin <= kJoinSlackM) i.begin = 0.0;
    if (i.end >= l.length - kJoinSlackM) i.end = l.length;
  }
  return merged(std::move(f));
}

double HiddenSpaceTracker::freeDownstream(const LaneMap& map, LaneId lane, double need, int depth) const {
  auto it = free_.find(lane);
  if (!(need > 0.0) || it == free_.end() || it->second.empty() || it->second.front().begin > kJoinSlackM) return 0.0;
  const double run = it->second.front().end;
  const double length = lanes_.at(lane).length;
  if (run >= need || run < length - kJoinSlackM || depth >= kMaxJoinDepth) return std::min(run, need);
  const LaneRelations& rel = map.relations(lane);
  if (rel.successors.empty()) return run;  // the map's end: nothing beyond it is seen
  double more = kInf;
  for (LaneId s : rel.successors) more = std::min(more, freeDownstream(map, s, need - run, depth + 1));
  return run + more;
}

double HiddenSpaceTracker::freeUpstream(const LaneMap& map, LaneId lane, double need, int depth) const {
  auto it = free_.find(lane);
  if (!(need > 0.0) || it == free_.end() || it->second.empty()) return 0.0;
  const double length = lanes_.at(lane).length;
  const StationInterval last = it->second.back();
  if (last.end < length - kJoinSlackM) return 0.0;
  const double run = length - last.begin;
  if (run >= need || last.begin > kJoinSlackM || depth >= kMaxJoinDepth) return std::min(run, need);
  const LaneRelations& rel = map.relations(lane);
  if (rel.predecessors.empty()) return run;
  double more = kInf;
  for (LaneId p : rel.predecessors) more = std::min(more, freeUpstream(map, p, need - run, depth + 1));
  return run + more;
}

void HiddenSpaceTracker::grow(const LaneMap& map, double dt, const View& view) {
  // Along each lane: every range's downstream end moves v_max * dt; what passes the lane's end enters its tracked
  // successors with the time left; an open start lets road users in from station 0.
  std::vector<std::pair<LaneId, double>> inflow;  // (lane, time left at its start) [s]
  auto overflow = [&](LaneId lane, double time_left) {
    for (LaneId s : map.relations(lane).successors) {
      if (lanes_.count(s) != 0) inflow.emplace_back(s, time_left);
    }
  };
  for (auto& [id, l] : lanes_) {
    std::vector<StationInterval>& set = l.*view.set;
    std::vector<StationInterval> grown;
    // A range wholly upstream of a held stretch stops at its far end (LaneHold): nothing passes the blocker.
    auto extend = [&](double begin, double from, double time) {
      const double end = from + l.vmax * time;
      if (from <= l.held_from + 1e-9 && end > l.held_to) {
        grown.push_back({begin, std::max(from, std::min(l.length, l.held_to))});
        return;
      }
      if (end > l.length) overflow(id, time - (l.length - from) / l.vmax);
      grown.push_back({begin, std::min(l.length, end)});
    };
    for (const StationInterval& r : set) extend(r.begin, r.end, dt);
    if (openStart(map, id)) extend(0.0, 0.0, dt);
    set = merged(std::move(grown));
  }
  while (!inflow.empty()) {  // ends: each hop uses up a lane's length of the time left
    const auto [id, time_left] = inflow.back();
    inflow.pop_back();
    if (!(time_left > 0.0)) continue;
    LaneState& l = lanes_.at(id);
    std::vector<StationInterval>& set = l.*view.set;
    const double end = l.vmax * time_left;
    if (0.0 <= l.held_from + 1e-9 && end > l.held_to) {  // held at the far end of the blocker's stretch
      set.push_back({0.0, std::min(l.length, l.held_to)});
    } else {
      if (end > l.length) overflow(id, time_left - l.length / l.vmax);
      set.push_back({0.0, std::min(l.length, end)});
    }
    set = merged(std::move(set));
  }

  // What the held stretches hold after the growth along the lanes (anything that comes in sideways or through an
  // overlap is not from upstream of them).
  std::unordered_map<LaneId, std::vector<StationInterval>> zone_before;
  for (auto& [id, l] : lanes_) {
    if (std::isfinite(l.held_to)) zone_before[id] = intersect(l.*view.set, {{l.held_begin, l.held_to}});
  }
  // Across: a road user may change into a same-direction neighbour anywhere it may be; one that is faster there
  // gains the difference over dt. Repeated until nothing grows (three lanes side by side take two rounds).
  for (std::size_t round = 0; round < 2 * lanes_.size() + 2; ++round) {
    bool changed = false;
    for (auto& [id, l] : lanes_) {
      const Lane& lane = map.lane(id);
      const LaneRelations& rel = map.relations(id);
      for (const auto& n : {rel.left, rel.right}) {
        if (!n) continue;
        auto it = lanes_.find(n->id);
        if (it == lanes_.end()) continue;
        LaneState& m = it->second;
        std::vector<StationInterval>& mset = m.*view.set;
        const Lane& other = map.lane(m.id);
        const double gain = std::max(0.0, m.vmax - l.vmax) * dt;
        for (const StationInterval& r : l.*view.set) {
          double a = other.centerline.project(lane.centerline.pointAt(r.begin)).s;
          double b = other.centerline.project(lane.centerline.pointAt(r.end)).s;
          if (a > b) std::swap(a, b);
          b = std::min(m.length, b + gain);
          a = std::max(0.0, a);
          if (b - a <= 1e-9) continue;
          bool covered = false;
          for (const StationInterval& q : mset) covered = covered || (q.begin <= a + 1e-3 && q.end >= b - 1e-3);
          if (covered) continue;
          mset.push_back({a, b});
          mset = merged(std::move(mset));
          changed = true;
        }
      }
    }
    if (!changed) break;
  }

  for (auto& [id, l] : lanes_) {
    if (openEverywhere(map, id)) l.*view.set = {{0.0, l.length}};
  }
  coupleOverlaps(map, view);
  for (const auto& [id, before] : zone_before) {
    LaneState& l = lanes_.at(id);
    if (!subtract(intersect(l.*view.set, {{l.held_begin, l.held_to}}), before).empty()) l.zone_added = true;
  }
}

void HiddenSpaceTracker::computeArrivals(const LaneMap& map, const View& view) {
  // Nodes: the bin boundaries of every tracked lane (n bins: boundaries 0..n). A boundary's time is when the
  // front of the set can pass it; bin k is reached when boundary k is, or at once when the set overlaps it.
  std::vector<LaneState*> order;
  std::unordered_map<LaneId, std::size_t> index;
  for (auto& [id, l] : lanes_) order.push_back(&l);
  std::sort(order.begin(), order.end(), [](const LaneState* a, const LaneState* b) { return a->id < b->id; });
  std::vector<std::size_t> offset(order.size() + 1, 0);
  std::vector<std::vector<uint8_t>> in_set(order.size());
  for (std::size_t i = 0; i < order.size(); ++i) {
    index[order[i]->id] = i;
    in_set[i].assign(static_cast<std::size_t>(bins(order[i]->length)), 0);
    offset[i + 1] = offset[i] + in_set[i].size() + 1;
  }
  const double bin = params_.bin_length_m;
  auto boundary = [&](const LaneState& l, std::size_t k) { return std::min(l.length, static_cast<double>(k) * bin); };
  std::vector<double> t(offset.back(), kInf);
  // A second layer of times: a node reached by an overlap's coupling from lane `via` (an index) stands for a road
  // user of that lane standing on both; it moves on like any other but does not couple straight back into `via`.
  std::vector<double> tc(offset.back(), kInf);
  std::vector<std::size_t> via(offset.back(), 0);
  struct Item {
    double time;
    std::size_t node;
    bool coupled;
    bool held = false;  // the hold layer (th, below)
    bool operator>(const Item& o) const { return time > o.time; }
  };
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
  // Nodes reached at time 0 (the set itself, open lanes, what they reach at no cost) go on a plain stack, taken
  // before the heap: 0 is the least time, so the order stays Dijkstra's, without a heap push and pop for each of
  // the thousands of boundaries of lanes open everywhere.
  std::vector<std::pair<std::size_t, bool>> zero;
  auto relax = [&](std::size_t node, double time) {
    if (time < t[node]) {
      t[node] = time;
      if (time <= 0.0) {
        zero.emplace_back(node, false);
      } else {
        queue.push({time, node, false});
      }
    }
  };
  // Coupled from lane index `from`; a node already coupled from another lane takes it in the plain layer (which
  // couples everywhere: only ever earlier).
  auto relaxCoupled = [&](std::size_t node, double time, std::size_t from) {
    if (!(time < t[node])) return;
    if (tc[node] < kInf && via[node] != from) {
      relax(node, time);
      return;
    }
    if (time < tc[node]) {
      tc[node] = time;
      via[node] = from;
      if (time <= 0.0) {
        zero.emplace_back(node, true);
      } else {
        queue.push({time, node, true});
      }
    }
  };
  // Holds (LaneHold), per lane: a front known to be upstream of the held stretch (along the lane at a boundary
  // up to hold_last; placed there by a lane change, kLateralSlackM early and as late, or by an overlap's bin, it
  // is still before s_begin) passes the first boundary at or past s_end (hold_end) at the release at the earliest;
  // on its way through the stretch it is in a third layer (th), which moves on along the lane only so, and
  // sideways and through overlaps as any other. hold_last < 0: not held.
  std::vector<long> hold_last(order.size(), -1);
  std::vector<std::size_t> hold_end(order.size(), 0);
  std::vector<double> release(order.size(), 0.0);
  for (std::size_t i = 0; i < order.size(); ++i) {
    const LaneState& l = *order[i];
    if (!l.hold) continue;
    hold_last[i] = static_cast<long>(std::floor((l.hold->s_begin - 2.0 * kLateralSlackM) / bin)) - 1;
    hold_end[i] =
        std::min(in_set[i].size(),
                 static_cast<std::size_t>(std::max(0.0, std::ceil(std::min(l.hold->s_end, l.length) / bin - 1e-9))));
    release[i] = l.hold->release_s;
    if (hold_last[i] < 0 || static_cast<long>(hold_end[i]) <= hold_last[i] + 1 || !(release[i] > 0.0)) {
      hold_last[i] = -1;
    }
  }
  std::vector<double> th(offset.back(), kInf);
  auto relaxHeld = [&](std::size_t node, double time) {
    if (time < th[node] && time < t[node]) {
      th[node] = time;
      queue.push({time, node, false, true});
    }
  };
  // Along lane i from boundary k (node) to k + 1 at `next`, a front upstream of a held stretch (`held`, or at its
  // last boundary before it) into it or past it.
  auto alongHeld = [&](std::size_t i, std::size_t k, std::size_t node, double next, bool held) {
    if (hold_last[i] < 0 || !(held || static_cast<long>(k) == hold_last[i])) return false;
    if (k + 1 < hold_end[i]) {
      relaxHeld(node + 1, next);
    } else {
      relax(node + 1, std::max(next, release[i]));
    }
    return true;
  };
  for (std::size_t i = 0; i < order.size(); ++i) {
    const LaneState& l = *order[i];
    for (const StationInterval& r : l.*view.set) {
      const int k0 = binOf(r.begin, l), k1 = binOf(r.end - 1e-9, l);
      for (int k = k0; k <= k1; ++k) in_set[i][static_cast<std::size_t>(k)] = 1;
      const auto next = static_cast<std::size_t>(k1) + 1;  // the front, from the range's exact end
      const double time = std::max(0.0, boundary(l, next) - r.end) / l.vmax;
      const double upstream_to = l.zone_upstream ? l.hold->s_end : l.hold->s_begin + params_.free_margin_m;
      if (hold_last[i] >= 0 && static_cast<long>(next) > hold_last[i] && r.end <= upstream_to + 1e-9) {
        // A front upstream of the held stretch (what its near end's trim leaves in the set is: the blocker's own
        // place carries the same pose error), its next boundary inside it or past it.
        if (next < hold_end[i]) {
          relaxHeld(offset[i] + next, time);
        } else {
          relax(offset[i] + next, std::max(time, release[i]));
        }
        continue;
      }
      relax(offset[i] + next, time);
    }
    if (openStart(map, l.id)) relax(offset[i], 0.0);
    if (openEverywhere(map, l.id)) {
      for (std::size_t k = 0; k <= in_set[i].size(); ++k) relax(offset[i] + k, 0.0);
    }
  }

  // Overlaps, per bin of the stretch (OverlapSlabs): the other lane's front at station y puts one on every bin of
  // this lane's stretch whose slab overlaps the other lane before y, with its front at the last such bin's end (an
  // untracked other lane: the whole stretch now). Per node of the other lane: (this lane, its bins first..last,
  // the front's station).
  struct Coupling {
    std::size_t to_lane, first, last;
    double front;
  };
  std::vector<std::vector<Coupling>> coupling(offset.back());
  // Per lane, per lane it overlaps (merging, diverging): the last boundary of its stretches with it. A road user
  // coupled in from that lane stays "the same one" (couples not back into it) while it drives along this lane's
  // stretch, if it is no faster here than there: where it stands on the other lane, that lane's own front (as fast,
  // from where it stood) gets as far.
  std::vector<std::unordered_map<std::size_t, std::size_t>> same_until(order.size());
  std::vector<std::pair<std::size_t, std::size_t>> coupled_now;  // (node, from lane index) reached at once
  for (std::size_t i = 0; i < order.size(); ++i) {
    const LaneState& l = *order[i];
    for (const Overlap& o : overlaps(map, l.id)) {
      if (o.crossing) continue;  // occupancy only: after the search, below
      auto it = index.find(o.other);
      if (it == index.end()) {
        const auto first = static_cast<std::size_t>(binOf(std::max(0.0, o.here.begin), l));
        const auto last = static_cast<std::size_t>(binOf(std::max(0.0, o.here.end - 1e-9), l));
        for (std::size_t k = first; k <= last; ++k) relax(offset[i] + k, 0.0);
        continue;
      }
      const std::size_t j = it->second;
      const LaneState& m = *order[j];
      const OverlapSlabs& sl = *o.slabs;
      if (l.vmax <= m.vmax + 1e-9) {
        const auto end = static_cast<std::size_t>(binOf(std::max(0.0, sl.here.back().end - 1e-9), l)) + 1;
        std::size_t& until = same_until[i][j];
        until = std::max(until, end);
      }
      const double cut = view.decision && o.merging ? m.sealed_from : kInf;  // the ego's stream: no lead vehicle
      // The other lane's set is on a bin's stations now: that bin at once (a merge's stretch of the path takes no
      // lead vehicle across in the decision view: coupleOverlaps()).
      for (std::size_t k = 0; k < sl.here.size(); ++k) {
        const StationInterval& q = sl.there[k];
        if (anyIn(m.*view.set, q.begin, std::min(q.end, cut))) {
          coupled_now.emplace_back(offset[i] + static_cast<std::size_t>(sl.first_bin) + k, j);
        }
      }
      // The front may enter the other stretch anywhere (a lane change into it): from each of its boundaries. The
      // other lane's front at its boundary b has just passed its bin b - 1, whose slab overlaps this lane's stations
      // q (the reverse conflict's slabs): this lane's bins over q at once, its front at the farthest station so far
      // (the bins before b-1 were coupled when the front passed them; 0.1 m of slack per bin is all it gains).
      const OverlapSlabs* rs = nullptr;
      const std::vector<Conflict>& back = map.relations(m.id).conflicts;
      for (std::size_t ci = 0; ci < back.size() && rs == nullptr; ++ci) {
        const Conflict& c = back[ci];
        const double c0 = std::min(c.s_begin, c.s_end), c1 = std::max(c.s_begin, c.s_end);
        if (c.other != l.id || std::abs(c0 - o.there.begin) > 1e-6 || std::abs(c1 - o.there.end) > 1e-6) continue;
        rs = &slabs(map, m.id, ci, {o.there, l.id, o.here, o.crossing, o.merging, nullptr});
      }
      const auto fb = static_cast<std::size_t>(sl.first_bin);
      if (rs != nullptr) {
        double x_hi = -kInf;
        const auto rb = static_cast<std::size_t>(rs->first_bin);
        for (std::size_t b = rb + 1; b <= rb + rs->here.size(); ++b) {
          if (boundary(m, b) >= cut - 1e-9) break;
          const StationInterval& q = rs->there[b - 1 - rb];
          double x_lo = kInf;
          if (q.begin <= q.end) {
            x_hi = std::max(x_hi, q.end);
            x_lo = q.begin;
          }
          if (x_hi == -kInf) continue;
          const double a0 = std::max(0.0, std::min(x_lo, x_hi)), a1 = std::min(l.length, x_hi);
          coupling[offset[j] + b].push_back(
              {i, static_cast<std::size_t>(binOf(a0, l)), static_cast<std::size_t>(binOf(a1, l)), a1});
        }
        continue;
      }
      // No reverse conflict (a VRU lane's, stored on it only): by this lane's own slabs, the front at the end of
      // the last bin whose stations on the other lane begin before the other lane's front.
      double lo = kInf, hi = -kInf;
      for (const StationInterval& q : sl.there) {
        lo = std::min(lo, q.begin);
        hi = std::max(hi, q.end);
      }
      if (!(lo <= hi)) continue;
      const auto b0 = static_cast<std::size_t>(binOf(std::max(0.0, lo), m));
      const auto b1 = static_cast<std::size_t>(binOf(std::max(0.0, hi - 1e-9), m)) + 1;
      // This lane's bins by where their stations on the other lane begin: the front at y reaches those that begin
      // before y (first..last: their hull, never fewer).
      std::vector<std::size_t> by_begin;
      for (std::size_t k = 0; k < sl.here.size(); ++k) {
        if (sl.there[k].begin <= sl.there[k].end) by_begin.push_back(k);
      }
      std::sort(by_begin.begin(), by_begin.end(),
                [&](std::size_t x, std::size_t z) { return sl.there[x].begin < sl.there[z].begin; });
      std::size_t first = sl.here.size(), last = 0, taken = 0;
      for (std::size_t b = b0; b <= b1; ++b) {
        const double y = boundary(m, b);
        if (y >= cut - 1e-9) break;
        for (; taken < by_begin.size() && sl.there[by_begin[taken]].begin < y + 1e-9; ++taken) {
          first = std::min(first, by_begin[taken]);
          last = std::max(last, by_begin[taken]);
        }
        if (first > last) continue;
        coupling[offset[j] + b].push_back({i, fb + first, fb + last, sl.here[last].end});
      }
    }
  }
  for (const auto& [node, from] : coupled_now) relaxCoupled(node, 0.0, from);

  // Lateral moves: boundary k of a lane to the boundary at or before its projection on each tracked neighbour,
  // kLateralSlackM earlier still. Geometry only: kept while the map and the tracked lanes stay (a projection per
  // boundary was a fifth of a frame).
  std::vector<LaneId> ids(order.size());
  for (std::size_t i = 0; i < order.size(); ++i) ids[i] = order[i]->id;
  if (lateral_generation_ != map_generation_ || lateral_ids_ != ids || lateral_map_ != &map) {
    lateral_.assign(order.size(), {});
    for (std::size_t i = 0; i < order.size(); ++i) {
      const LaneState& l = *order[i];
      const Lane& lane = map.lane(l.id);
      const LaneRelations& rel = map.relations(l.id);
      for (const auto& n : {rel.left, rel.right}) {
        if (!n || index.count(n->id) == 0) continue;
        const std::size_t j = index.at(n->id);
        const LaneState& m = *order[j];
        const Lane& other = map.lane(m.id);
        Lateral lat{j, {}};
        for (std::size_t k = 0; k <= in_set[i].size(); ++k) {
          const double s_other = other.centerline.project(lane.centerline.pointAt(boundary(l, k))).s - kLateralSlackM;
          lat.to_boundary.push_back(static_cast<std::size_t>(binOf(std::max(0.0, s_other), m)));
        }
        lateral_[i].push_back(std::move(lat));
      }
    }
    lateral_generation_ = map_generation_;
    lateral_ids_ = std::move(ids);
    lateral_map_ = &map;
  }
  const std::vector<std::vector<Lateral>>& lateral = lateral_;

  while (!zero.empty() || !queue.empty()) {
    std::size_t node;
    double time;
    bool in_coupled, in_held = false;
    if (!zero.empty()) {
      std::tie(node, in_coupled) = zero.back();
      zero.pop_back();
      time = 0.0;
    } else {
      const Item top = queue.top();
      queue.pop();
      std::tie(time, node, in_coupled, in_held) = std::make_tuple(top.time, top.node, top.coupled, top.held);
    }
    if (time > (in_held ? th[node] : in_coupled ? tc[node] : t[node])) continue;
    // The plain layer got there as soon: it does all the others do.
    if ((in_coupled || in_held) && t[node] <= time) continue;
    const std::size_t i =
        static_cast<std::size_t>(std::upper_bound(offset.begin(), offset.end(), node) - offset.begin()) - 1;
    const LaneState& l = *order[i];
    const std::size_t k = node - offset[i];
    if (k < in_set[i].size()) {
      const double next = time + (boundary(l, k + 1) - boundary(l, k)) / l.vmax;
      auto same = in_coupled ? same_until[i].find(via[node]) : same_until[i].end();
      if (alongHeld(i, k, node, next, in_held)) {
        // held: on through the stretch in the hold layer, past it at the release
      } else if (same != same_until[i].end() && k + 1 <= same->second) {
        relaxCoupled(node + 1, next, via[node]);
      } else {
        relax(node + 1, next);
      }
    } else {
      for (LaneId s : map.relations(l.id).successors) {
        auto it = index.find(s);
        if (it != index.end()) relax(offset[it->second], time);
      }
    }
    for (const Lateral& lat : lateral[i]) relax(offset[lat.to_lane] + lat.to_boundary[k], time);
    for (const Coupling& c : coupling[node]) {
      if (in_coupled && c.to_lane == via[node]) continue;  // the same road user, back where it came from
      for (std::size_t b = c.first; b <= c.last; ++b) relaxCoupled(offset[c.to_lane] + b, time, i);
      // Its front on this lane at `front`: the next boundary after the time to get there.
      const LaneState& to = *order[c.to_lane];
      const std::size_t nb = c.last + 1;
      if (nb <= in_set[c.to_lane].size()) {
        relaxCoupled(offset[c.to_lane] + nb, time + std::max(0.0, boundary(to, nb) - c.front) / to.vmax, i);
      }
    }
  }

  for (std::size_t i = 0; i < order.size(); ++i) {
    LaneState& l = *order[i];
    std::vector<double>& arrival = l.*view.arrival;
    arrival.resize(in_set[i].size());
    for (std::size_t k = 0; k < in_set[i].size(); ++k) {
      arrival[k] = in_set[i][k] ? 0.0 : std::min({t[offset[i] + k], tc[offset[i] + k], th[offset[i] + k]});
    }
  }
  // Crossings: a bin of this lane's stretch is occupied as soon as the other lane's stations its slab overlaps are
  // (their earliest arrival); an untracked other lane or one whose set is there now is in `coupled` (arrival 0, not
  // empty). From the arrivals along the lanes alone: crossing occupancy does not chain.
  std::vector<std::vector<double>> along(order.size());
  for (std::size_t i = 0; i < order.size(); ++i) along[i] = order[i]->*view.arrival;
  for (std::size_t i = 0; i < order.size(); ++i) {
    LaneState& l = *order[i];
    for (const Overlap& o : overlaps(map, l.id)) {
      if (!o.crossing) continue;
      auto it = index.find(o.other);
      if (it == index.end()) {  // an untracked crossing lane: one may be on it at any moment
        const int k0 = binOf(std::max(0.0, o.here.begin), l), k1 = binOf(std::max(0.0, o.here.end - 1e-9), l);
        for (int k = k0; k <= k1; ++k) (l.*view.arrival)[static_cast<std::size_t>(k)] = 0.0;
        continue;
      }
      const LaneState& m = *order[it->second];
      const OverlapSlabs& sl = *o.slabs;
      for (std::size_t k = 0; k < sl.here.size(); ++k) {
        const StationInterval& q = sl.there[k];
        if (!(q.begin <= q.end)) continue;  // the slab does not touch the other lane
        double first_there = kInf;
        const int b0 = binOf(std::max(0.0, q.begin), m), b1 = binOf(std::max(0.0, q.end - 1e-9), m);
        for (int b = b0; b <= b1; ++b) {
          // A lead vehicle crossing on the path drives on ahead of the ego: not in the decision view.
          if (view.decision && boundary(m, static_cast<std::size_t>(b)) >= m.sealed_from - 1e-9) break;
          first_there = std::min(first_there, along[it->second][static_cast<std::size_t>(b)]);
        }
        double& a = (l.*view.arrival)[static_cast<std::size_t>(sl.first_bin) + k];
        a = std::min(a, first_there);
      }
    }
  }
}

std::vector<StationInterval> HiddenSpaceTracker::reachable(LaneId lane) const {
  auto it = lanes_.find(lane);
  return it == lanes_.end() ? std::vector<StationInterval>{} : it->second.set;
}

bool HiddenSpaceTracker::emptyIn(const View& view, LaneId lane, double s0, double s1) const {
  auto it = lanes_.find(lane);
  if (it == lanes_.end() || !(s0 <= s1)) return false;
  for (const auto* ranges : {&(it->second.*view.set), &(it->second.*view.coupled)}) {
    for (const StationInterval& r : *ranges) {
      if (r.begin < s1 && r.end > s0) return false;
    }
  }
  return true;
}

double HiddenSpaceTracker::arrivalIn(const View& view, LaneId lane, double s0, double s1) const {
  auto it = lanes_.find(lane);
  if (it == lanes_.end() || !(s0 <= s1)) return 0.0;
  const LaneState& l = it->second;
  if (view.decision && l.sealed_from < l.length) {  // the ego follows what is in its stream
    if (s0 >= l.sealed_from - 1e-9) return kInf;
    s1 = std::min(s1, l.sealed_from);
  }
  if (!emptyIn(view, lane, s0, s1)) return 0.0;
  const std::vector<double>& arrival = l.*view.arrival;
  double best = kInf;
  const int k1 = binOf(s1 > s0 ? s1 - 1e-9 : s1, l);
  for (int k = binOf(s0, l); k <= k1; ++k) best = std::min(best, arrival[static_cast<std::size_t>(k)]);
  return best;
}

bool HiddenSpaceTracker::provablyEmpty(LaneId lane, double s0, double s1) const { return emptyIn(kAll, lane, s0, s1); }

double HiddenSpaceTracker::earliestArrival(LaneId lane, double s0, double s1) const {
  return arrivalIn(kAll, lane, s0, s1);
}

double HiddenSpaceTracker::decisionArrival(LaneId lane, double s0, double s1) const {
  // Never earlier than the published arrival (the decision view's set is a subset of the set, kept so by the same
  // growth less what is sealed); the max only guards that invariant against rounding.
  return std::max(arrivalIn(kDecision, lane, s0, s1), arrivalIn(kAll, lane, s0, s1));
}

}  // namespace core
}  // namespace interaction_lane_grid
