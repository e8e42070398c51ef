#include "interaction_lane_grid/core/aoi/area_of_interest.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <unordered_map>
#include <unordered_set>
#include <utility>

#include "interaction_lane_grid/core/common/errors.hpp"

namespace interaction_lane_grid {
namespace core {

int importanceRank(InteractionType t) {
  switch (t) {
    case InteractionType::Keeping:
      return 0;
    case InteractionType::ChangingOncoming:
      return 1;
    case InteractionType::Merging:
      return 2;
    case InteractionType::Crossing:
      return 3;
    case InteractionType::Changing:
      return 4;
  }
  return 5;
}

const char* toString(InteractionType t) {
  switch (t) {
    case InteractionType::Keeping:
      return "keeping";
    case InteractionType::Changing:
      return "changing";
    case InteractionType::Merging:
      return "merging";
    case InteractionType::Crossing:
      return "crossing";
    case InteractionType::ChangingOncoming:
      return "changing_oncoming";
  }
  return "keeping";
}

const char* toString(AoiStatus s) {
  switch (s) {
    case AoiStatus::Ok:
      return "ok";
    case AoiStatus::EgoOffMap:
      return "ego_off_map";
    case AoiStatus::NoRoute:
      return "no_route";
    case AoiStatus::RouteInvalid:
      return "route_invalid";
    case AoiStatus::EgoOffRoute:
      return "ego_off_route";
    case AoiStatus::RouteShorterThanHorizon:
      return "route_shorter_than_horizon";
    case AoiStatus::DegenerateLane:
      return "degenerate_lane";
  }
  return "ok";
}

namespace {

std::string fmt(double v) {
  std::ostringstream o;
  o << v;
  return o.str();
}

void requireDistance(const char* name, double v) {
  if (!std::isfinite(v) || v < 0.0) {
    throw InvalidArgument(std::string("AoiParams.") + name + " must be a finite value >= 0, got " + fmt(v));
  }
}

}  // namespace

void AoiParams::validate() const {
  requireDistance("horizon", horizon);
  requireDistance("behind", behind);
  requireDistance("horizon_time", horizon_time);
  requireDistance("lane_change_rear", lane_change_rear);
  if (interaction_upstream) requireDistance("interaction_upstream", *interaction_upstream);
  requireDistance("secondary_upstream", secondary_upstream);
  if (!std::isfinite(cell_length) || cell_length <= 0.0) {
    throw InvalidArgument("AoiParams.cell_length must be a finite length > 0 [m], got " + fmt(cell_length));
  }
  requireDistance("cell_growth", cell_growth);
  requireDistance("pedestrian_speed_mps", pedestrian_speed_mps);
  requireDistance("jogger_speed_mps", jogger_speed_mps);
  requireDistance("cyclist_speed_mps", cyclist_speed_mps);
  if (!std::isfinite(vru_min_ego_speed_mps) || vru_min_ego_speed_mps <= 0.0) {
    throw InvalidArgument("AoiParams.vru_min_ego_speed_mps must be a finite speed > 0 [m/s], got " +
                          fmt(vru_min_ego_speed_mps));
  }
  requireDistance("vru_max_time_s", vru_max_time_s);
  requireDistance("vru_min_upstream_m", vru_min_upstream_m);
  if (!std::isfinite(vru_cell_length_m) || vru_cell_length_m <= 0.0) {
    throw InvalidArgument("AoiParams.vru_cell_length_m must be a finite length > 0 [m], got " + fmt(vru_cell_length_m));
  }
  if (!std::isfinite(max_heading_error) || max_heading_error <= 0.0 || max_heading_error > M_PI) {
    throw InvalidArgument("AoiParams.max_heading_error must be in (0, pi] [rad], got " + fmt(max_heading_error));
  }
}

const AoiLane* AreaOfInterest::find(LaneId id) const {
  for (const AoiLane& l : lanes) {
    if (l.lane == id) return &l;
  }
  return nullptr;
}

std::size_t AreaOfInterest::cellCount() const {
  std::size_t n = 0;
  for (const AoiLane& l : lanes) n += l.cells.size();
  return n;
}

namespace {

constexpr double kEps = 1e-6;

/// Severity used to pick the status to report when several problems occur (higher wins).
int severity(AoiStatus s) {
  switch (s) {
    case AoiStatus::Ok:
      return 0;
    case AoiStatus::DegenerateLane:
      return 1;
    case AoiStatus::RouteShorterThanHorizon:
      return 2;
    case AoiStatus::EgoOffRoute:
      return 3;
    case AoiStatus::RouteInvalid:
      return 4;
    case AoiStatus::NoRoute:
      return 5;
    case AoiStatus::EgoOffMap:
      return 6;
  }
  return 0;
}

/// One way a lane qualifies for the AOI; several candidates of a lane are merged into one AoiLane.
struct Candidate {
  LaneId lane = 0;
  int order = 1;
  InteractionType type = InteractionType::Keeping;
  LaneId interacts_with = 0;  // 0 for the path's own lanes
  LaneId leads_into = 0;
  InteractionPoint ip;
  double s0 = 0.0, s1 = 0.0;
  double ref_s = 0.0, ref_d = 0.0;
  int slope = 1;
  double anchor = 0.0;
  ConflictPriority priority = ConflictPriority::Unknown;  // seen from interacts_with
  bool signalized = false;

  double distanceAt(double s) const { return ref_d + slope * (s - ref_s); }
};

/// How the path enters a lane (the route from the ego on, or the best-effort replacement).
struct PlanStep {
  LaneId lane = 0;
  Transition via = Transition::Follow;
};

double clampd(double v, double lo, double hi) { return std::max(lo, std::min(hi, v)); }

class Builder {
 public:
  Builder(const LaneMap& map, const Route& route, const AoiParams& params, const EgoLaneMatch* ego_lane,
          AreaOfInterest& out)
      : map_(map), route_(route), p_(params), ego_lane_(ego_lane), out_(out) {}

  void run() {
    out_.horizon = p_.horizon;
    if (p_.horizon_time > 0.0) out_.horizon = std::max(p_.horizon, out_.ego_speed * p_.horizon_time);
    upstream_ = p_.interaction_upstream ? *p_.interaction_upstream : out_.horizon;

    std::vector<PlanStep> plan;
    if (!locateEgo(plan)) return;
    entry_s_ = out_.ego_s;
    plan = ownDirectionPlan(plan);
    buildPath(plan);
    primaryCandidates();
    // Lane-change neighbours the path does not change into are AOI(2) (paper III-A): held back for the second pass.
    std::vector<Candidate> secondary;
    for (const Candidate& c : candidates_) {
      if (c.order == 2) secondary.push_back(c);
    }
    resolve(1);
    candidates_ = std::move(secondary);
    secondaryCandidates();
    resolve(2);
    if (p_.compute_cells) {
      for (AoiLane& l : out_.lanes) makeCells(l);
    }
  }

 private:
  // ------------------------------------------------------------------------------------------ status
  void report(AoiStatus s, const std::string& why) {
    if (severity(s) > severity(out_.status)) out_.status = s;
    if (!out_.message.empty()) out_.message += "; ";
    out_.message += why;
  }

  // ------------------------------------------------------------------------------------------ ego
  bool locateEgo(std::vector<PlanStep>& plan) {
    if (!out_.ego_xy.allFinite() || !std::isfinite(out_.ego_yaw)) {
      report(AoiStatus::EgoOffMap, "ego pose is not finite");
      return false;
    }
    // Route lanes up to the first one the map does not know: the rest cannot be followed anyway.
    std::size_t usable = route_.steps.size();
    for (std::size_t i = 0; i < route_.steps.size(); ++i) {
      if (map_.find(route_.steps[i].lane) == nullptr) {
        usable = i;
        report(AoiStatus::RouteInvalid, "route lane " + std::to_string(route_.steps[i].lane) + " (step " +
                                            std::to_string(i) + ") is not in the map; route used up to it");
        break;
      }
    }
    for (std::size_t i = 0; i < usable; ++i) route_index_.emplace(route_.steps[i].lane, i);
    if (route_.steps.empty()) report(AoiStatus::NoRoute, "route is empty");
    // A lane the route drives against traffic (overtaking) is driven with the ego heading the other way.
    auto planFrom = [&](std::size_t i, double s) {
      out_.ego_lane = route_.steps[i].lane;
      out_.ego_s = s;
      out_.ego_route_step = i;
      plan.push_back(
          {route_.steps[i].lane, drivenAgainst(route_.steps[i].via) ? route_.steps[i].via : Transition::Start});
      for (std::size_t j = i + 1; j < usable; ++j) plan.push_back({route_.steps[j].lane, route_.steps[j].via});
    };

    std::optional<LaneMap::Match> m;
    if (ego_lane_ != nullptr && map_.find(ego_lane_->lane) != nullptr) {
      // The ego's lane as the route follower matched it (matchEgoLane: route lanes first, with hysteresis).
      const auto& st = ego_lane_->route_step;
      if (st && *st < usable && route_.steps[*st].lane == ego_lane_->lane) {
        planFrom(*st, ego_lane_->s);
        return true;
      }
      m = LaneMap::Match{ego_lane_->lane, ego_lane_->s, ego_lane_->lateral, 0.0};
    } else {
      // The ego on the route: the first route lane containing it with an agreeing heading.
      for (std::size_t i = 0; i < usable; ++i) {
        const Lane& l = map_.lane(route_.steps[i].lane);
        if (l.centerline.size() < 2 || !l.bbox.contains(out_.ego_xy) || !pointInRing(l.polygon, out_.ego_xy)) continue;
        const PolylineProjection pr = l.centerline.project(out_.ego_xy);
        const double heading = l.centerline.headingAt(pr.s) + (drivenAgainst(route_.steps[i].via) ? M_PI : 0.0);
        if (std::abs(wrapAngle(out_.ego_yaw - heading)) > p_.max_heading_error) continue;
        planFrom(i, pr.s);
        return true;
      }
      m = map_.matchPose(out_.ego_xy, out_.ego_yaw, p_.max_heading_error);
    }
    if (!m) {
      report(AoiStatus::EgoOffMap,
             "no vehicle lane contains the ego pose with a heading within " + fmt(p_.max_heading_error) + " rad");
      return false;
    }
    out_.ego_lane = m->lane;
    out_.ego_s = m->s;
    if (!route_.steps.empty()) {
      report(AoiStatus::EgoOffRoute, "ego is on lane " + std::to_string(m->lane) +
                                         ", not on the route; best-effort path from the matched lane");
    }
    bestEffortPlan(m->lane, usable, plan);
    return true;
  }

  /// Path from a lane that is not on the route: back to the route by a lane change or by successors, otherwise
  /// the straightest successors (a guess, flagged by the status).
  void bestEffortPlan(LaneId start, std::size_t usable, std::vector<PlanStep>& plan) {
    plan.push_back({start, Transition::Start});
    auto appendRoute = [&](std::size_t j, Transition via) {
      plan.push_back({route_.steps[j].lane, via});
      for (std::size_t k = j + 1; k < usable; ++k) plan.push_back({route_.steps[k].lane, route_.steps[k].via});
    };
    const LaneRelations& r0 = map_.relations(start);
    for (const auto& nb :
         {std::make_pair(r0.left, Transition::ChangeLeft), std::make_pair(r0.right, Transition::ChangeRight)}) {
      if (!nb.first) continue;
      auto it = route_index_.find(nb.first->id);
      if (it != route_index_.end()) {
        appendRoute(it->second, nb.second);
        return;
      }
    }
    std::unordered_set<LaneId> seen{start};
    LaneId cur = start;
    double d = map_.lane(start).length() - out_.ego_s;
    while (d < out_.horizon) {
      const LaneRelations& r = map_.relations(cur);
      std::optional<std::size_t> on_route;
      for (LaneId s : r.successors) {
        auto it = route_index_.find(s);
        if (it != route_index_.end() && (!on_route || it->second < *on_route)) on_route = it->second;
      }
      if (on_route) {
        appendRoute(*on_route, Transition::Follow);
        return;
      }
      const LaneId next = straightest(cur, r.successors, seen, true);
      if (next == 0) return;
      seen.insert(next);
      plan.push_back({next, Transition::Follow});
      d += map_.lane(next).length();
      cur = next;
    }
  }

  /// The candidate lane continuing `cur` with the smallest heading change (successors if forward, else
  /// predecessors), skipping lanes in `skip`; 0 if none.
  LaneId straightest(LaneId cur, const std::vector<LaneId>& candidates, const std::unordered_set<LaneId>& skip,
                     bool forward) const {
    const Lane& c = map_.lane(cur);
    if (c.centerline.size() < 2) return candidates.empty() || skip.count(candidates.front()) ? 0 : candidates.front();
    const double h = forward ? c.centerline.headingAt(c.length()) : c.centerline.headingAt(0.0);
    LaneId best = 0;
    double best_err = 1e300;
    for (LaneId id : candidates) {
      if (skip.count(id)) continue;
      const Lane& l = map_.lane(id);
      const double hl = l.centerline.size() < 2 ? h
                        : forward               ? l.centerline.headingAt(0.0)
                                                : l.centerline.headingAt(l.length());
      const double err = std::abs(wrapAngle(hl - h));
      if (err < best_err) {
        best_err = err;
        best = id;
      }
    }
    return best;
  }

  // ------------------------------------------------------------------------------------------ path
  /// Station on `to` alongside station s of its neighbour `from` [m].
  double alongside(const Lane& from, double s, const Lane& to) const {
    if (from.centerline.size() < 2 || to.centerline.size() < 2) return 0.0;
    return to.centerline.project(from.centerline.pointAt(s)).s;
  }

  /// The plan with every lane driven against traffic replaced by the own-direction lane beside it (sharing the
  /// bound crossed): the path, its distances and cells stay in the driving direction; the oncoming lanes are kept
  /// in borrows_ and become ChangingOncoming lanes. When the ego is on an oncoming lane, entry_s_ becomes the
  /// station beside it on the own-direction lane.
  std::vector<PlanStep> ownDirectionPlan(const std::vector<PlanStep>& plan) {
    std::vector<PlanStep> out;
    for (std::size_t k = 0; k < plan.size(); ++k) {
      const PlanStep& st = plan[k];
      if (!drivenAgainst(st.via)) {
        // Back from the oncoming lane: the own-direction lane the path already follows beside it.
        if (st.via == Transition::ReturnFromOncoming) {
          if (out.empty() || out.back().lane != st.lane) out.push_back({st.lane, Transition::Follow});
          continue;
        }
        out.push_back(st);
        continue;
      }
      const std::optional<Neighbour>& own = map_.relations(st.lane).oncoming_left;
      if (!own) {
        report(AoiStatus::RouteInvalid, "route lane " + std::to_string(st.lane) +
                                            " is driven against traffic but has no own-direction lane beside it; "
                                            "path used up to it");
        break;
      }
      borrows_.push_back({st.lane, own->id});
      if (k == 0) entry_s_ = alongside(map_.lane(st.lane), out_.ego_s, map_.lane(own->id));
      if (!out.empty() && out.back().lane == own->id) continue;  // the lane the ego changes from
      out.push_back({own->id, out.empty() ? Transition::Start : Transition::Follow});
    }
    return out;
  }

  void buildPath(const std::vector<PlanStep>& plan) {
    const double H = out_.horizon;
    std::vector<PathPiece> ahead;
    double d = 0.0;  // path distance of the current lane's entry station
    double entry = entry_s_;
    bool reached = false;
    for (std::size_t i = 0; i < plan.size(); ++i) {
      const Lane& l = map_.lane(plan[i].lane);
      if (path_index_.count(l.id)) break;  // a best-effort plan may loop; never a lane twice
      const double len = l.length();
      if (len < kAoiDegenerateLength) {
        report(AoiStatus::DegenerateLane,
               "path lane " + std::to_string(l.id) + " has (near) zero length " + fmt(len) + " m; passed through");
      }
      entry = clampd(entry, 0.0, len);
      const bool change_next = i + 1 < plan.size() && (plan[i + 1].via == Transition::ChangeLeft ||
                                                       plan[i + 1].via == Transition::ChangeRight);
      PathPiece piece;
      piece.lane = l.id;
      piece.via = plan[i].via;
      piece.s_begin = i == 0 ? std::max(0.0, entry - p_.behind) : entry;
      // The route counts a lane change as done where the lane is entered, so the path leaves the lane there.
      piece.s_end = change_next ? entry : std::min(len, entry + std::max(0.0, H - d));
      piece.distance_begin = d - (entry - piece.s_begin);
      path_index_.emplace(l.id, ahead.size());
      ahead.push_back(piece);
      if (change_next) {
        entry = alongside(l, entry, map_.lane(plan[i + 1].lane));
        continue;
      }
      d += piece.s_end - entry;
      entry = 0.0;
      if (d >= H - kEps) {
        reached = true;
        break;
      }
    }
    out_.path_length_ahead = d;
    if (!reached && !plan.empty()) {
      report(AoiStatus::RouteShorterThanHorizon,
             "path ends " + fmt(d) + " m ahead of the ego, before the horizon of " + fmt(H) + " m");
    }

    // Behind the ego: predecessors of the ego lane (the route's own previous lane when it was followed, then the
    // lanes it has passed, Route::passed, most recent first).
    std::vector<PathPiece> behind;
    if (ahead.empty()) return;
    double rem = p_.behind - (entry_s_ - ahead.front().s_begin);
    LaneId cur = ahead.front().lane;
    constexpr std::size_t kNone = static_cast<std::size_t>(-1);
    std::size_t ri = out_.ego_route_step ? *out_.ego_route_step : kNone;  // route step of `cur`, while followed
    std::size_t pi = 0;  // lanes of route_.passed walked back, once ri reached step 0
    std::unordered_set<LaneId> skip;
    for (const PathPiece& pc : ahead) skip.insert(pc.lane);
    double dist = ahead.front().distance_begin;
    while (rem > kEps) {
      const std::vector<LaneId>& preds = map_.relations(cur).predecessors;
      LaneId prev = 0;
      auto isPred = [&](LaneId want) {
        return std::find(preds.begin(), preds.end(), want) != preds.end() && !skip.count(want);
      };
      if (ri != kNone && ri > 0 && route_.steps[ri].via == Transition::Follow) {
        if (isPred(route_.steps[ri - 1].lane)) prev = route_.steps[ri - 1].lane;
        if (prev != 0) --ri;
      } else if (ri == 0 && pi < route_.passed.size()) {
        const LaneId want = route_.passed[route_.passed.size() - 1 - pi];
        if (isPred(want)) {
          prev = want;
          ++pi;
        }
      }
      if (prev == 0) {
        prev = straightest(cur, preds, skip, false);
        ri = kNone;
      }
      if (prev == 0) break;
      const Lane& l = map_.lane(prev);
      PathPiece piece;
      piece.lane = prev;
      piece.via = Transition::Follow;
      piece.behind = true;
      piece.s_end = l.length();
      piece.s_begin = std::max(0.0, l.length() - rem);
      piece.distance_begin = dist - (piece.s_end - piece.s_begin);
      dist = piece.distance_begin;
      rem -= piece.s_end - piece.s_begin;
      skip.insert(prev);
      behind.push_back(piece);
      cur = prev;
    }
    path_index_.clear();
    for (auto it = behind.rbegin(); it != behind.rend(); ++it) out_.path.push_back(*it);
    for (const PathPiece& pc : ahead) out_.path.push_back(pc);
    for (std::size_t i = 0; i < out_.path.size(); ++i) path_index_.emplace(out_.path[i].lane, i);
  }

  // ------------------------------------------------------------------------------------------ candidates
  bool inPrimary(LaneId id) const { return primary_index_.count(id) != 0; }

  /// Follows predecessors of `from` (whose distance at station 0 is d_at_start) upstream for `remaining` metres,
  /// adding continuation candidates that inherit `root`'s interaction. Lanes in `stop` end the walk.
  void upstream(const Candidate& root, LaneId from, double d_at_start, double remaining,
                const std::unordered_set<LaneId>& stop) {
    // Depth-first with the best remaining length per lane: a lane reached again with less to go adds nothing.
    struct Item {
      LaneId from;
      double d_at_start;
      double remaining;
    };
    std::vector<Item> stack{{from, d_at_start, remaining}};
    std::unordered_map<LaneId, double> best{{root.lane, 1e300}};
    while (!stack.empty()) {
      const Item it = stack.back();
      stack.pop_back();
      if (it.remaining <= kEps) continue;
      for (LaneId q : map_.relations(it.from).predecessors) {
        if (stop.count(q)) continue;
        auto b = best.find(q);
        if (b != best.end() && b->second >= it.remaining) continue;
        best[q] = it.remaining;
        const Lane& l = map_.lane(q);
        Candidate c = root;
        c.lane = q;
        c.leads_into = it.from;
        c.s1 = l.length();
        c.s0 = std::max(0.0, l.length() - it.remaining);
        c.ref_s = c.s1;
        c.ref_d = it.d_at_start;
        c.anchor = c.s1;
        candidates_.push_back(c);
        stack.push_back({q, c.distanceAt(0.0), it.remaining - l.length()});
      }
    }
  }

  /// Adds a converging candidate and, when its span reaches past the lane start, its upstream continuation.
  void addWithUpstream(const Candidate& c, double span_from_ref, const std::unordered_set<LaneId>& stop) {
    candidates_.push_back(c);
    const double rem = span_from_ref - c.anchor;  // the span counts from the interaction point upstream
    if (rem > kEps) upstream(c, c.lane, c.distanceAt(0.0), rem, stop);
  }

  /// True when the AOI continues upstream of a lane through one of its predecessors: only then are the other
  /// predecessors lanes that merge into it (otherwise they are its continuation, cut by the pruning).
  static bool followsUpstream(const LaneRelations& rel, const std::unordered_set<LaneId>& in_aoi) {
    return std::any_of(rel.predecessors.begin(), rel.predecessors.end(),
                       [&](LaneId q) { return in_aoi.count(q) != 0; });
  }

  double pieceDistance(const PathPiece& pc, double s) const { return pc.distance_begin + (s - pc.s_begin); }

  void primaryCandidates() {
    std::unordered_set<LaneId> path_set;
    for (const PathPiece& pc : out_.path) path_set.insert(pc.lane);

    for (std::size_t pi = 0; pi < out_.path.size(); ++pi) {
      const PathPiece& pc = out_.path[pi];
      const Lane& pl = map_.lane(pc.lane);
      // The lane the path changes into from this piece: traffic approaching on it from behind matters most.
      const LaneId change_target = pi + 1 < out_.path.size() && (out_.path[pi + 1].via == Transition::ChangeLeft ||
                                                                 out_.path[pi + 1].via == Transition::ChangeRight)
                                       ? out_.path[pi + 1].lane
                                       : 0;
      Candidate keep;
      keep.lane = pc.lane;
      keep.order = 1;
      keep.type = InteractionType::Keeping;
      keep.s0 = pc.s_begin;
      keep.s1 = pc.s_end;
      keep.ref_s = pc.s_begin;
      keep.ref_d = pc.distance_begin;
      keep.slope = 1;
      keep.anchor = clampd(pc.s_begin - pc.distance_begin, pc.s_begin, pc.s_end);
      keep.ip = {pc.lane, keep.anchor, pc.lane, keep.anchor, keep.distanceAt(keep.anchor)};
      candidates_.push_back(keep);
      const LaneRelations& rel = map_.relations(pc.lane);

      // Lane change against traffic: the oncoming lanes the path borrows beside this piece. Their traffic comes
      // head-on, from upstream of the point beside the ego (or the piece's start) and has the right of way.
      for (const Borrow& bw : borrows_) {
        if (bw.own != pc.lane || pc.behind) continue;
        const Lane& ol = map_.lane(bw.oncoming);
        Candidate c;
        c.lane = bw.oncoming;
        c.order = 1;
        c.type = InteractionType::ChangingOncoming;
        c.interacts_with = pc.lane;
        const double ip_p = keep.anchor;
        const double ip_o = alongside(pl, ip_p, ol);
        c.ip = {bw.oncoming, ip_o, pc.lane, ip_p, pieceDistance(pc, ip_p)};
        c.priority = ConflictPriority::OtherLane;
        c.ref_s = ip_o;
        c.ref_d = c.ip.distance;
        c.slope = -1;
        c.anchor = ip_o;
        c.s1 = ip_o;
        c.s0 = std::max(0.0, ip_o - upstream_);
        addWithUpstream(c, upstream_, path_set);
      }

      // Lane changing: neighbours alongside the piece, plus a rear span behind the point nearest the ego. A piece
      // the path leaves at once (a lane change where the lane is entered) has nothing alongside.
      for (const std::optional<Neighbour>& nb : {rel.left, rel.right}) {
        if (!nb || (pc.s_end - pc.s_begin <= kEps && nb->id != change_target)) continue;
        const bool on_path = path_set.count(nb->id) != 0;
        if (!nb->lane_change_allowed && !p_.include_forbidden_lane_changes && !on_path) continue;
        const Lane& nl = map_.lane(nb->id);
        Candidate c;
        c.lane = nb->id;
        // The paper (III-A): "the changing lanes belong to the secondary order, as they are the primary order lanes
        // of the lane changing interaction type": AOI(1) only where the path changes into them (they are then path
        // lanes), unless lane_change_neighbours_primary asks for every permitted change.
        c.order = on_path || p_.lane_change_neighbours_primary ? 1 : 2;
        c.type = InteractionType::Changing;
        c.interacts_with = pc.lane;
        const double ip_p = keep.anchor;
        const double ip_n = alongside(pl, ip_p, nl);
        c.ip = {nb->id, ip_n, pc.lane, ip_p, pieceDistance(pc, ip_p)};
        c.ref_s = ip_n;
        c.ref_d = c.ip.distance;
        c.slope = 1;
        c.anchor = ip_n;
        const double a = alongside(pl, pc.s_begin, nl), b = alongside(pl, pc.s_end, nl);
        c.s0 = std::min(a, b);
        c.s1 = std::max(std::max(a, b), ip_n);
        // Path lanes beside the path count alongside (the lane the ego leaves) and, for the lane it changes into,
        // with the rear span too: that is for traffic approaching the ego's lane change from behind, measured
        // from pieces that reach the ego (behind pieces only count alongside).
        const bool rear = (!on_path || nb->id == change_target) && pieceDistance(pc, pc.s_end) >= -kEps;
        if (rear) {
          const double low = ip_n - p_.lane_change_rear;
          c.s0 = std::max(0.0, std::min(c.s0, low));
          candidates_.push_back(c);
          if (low < -kEps) upstream(c, c.lane, c.distanceAt(0.0), -low, path_set);
        } else {
          candidates_.push_back(c);
        }
      }

      // Merging and crossing: conflicts whose interaction point lies on the pruned piece.
      for (const Conflict& cf : rel.conflicts) {
        if (cf.type == ConflictType::Diverging || path_set.count(cf.other)) continue;
        if (cf.s_begin < pc.s_begin - kEps || cf.s_begin > pc.s_end + kEps) continue;
        Candidate c;
        c.lane = cf.other;
        c.order = 1;
        c.type = cf.type == ConflictType::Merging ? InteractionType::Merging : InteractionType::Crossing;
        c.interacts_with = pc.lane;
        c.ip = {cf.other, cf.other_s_begin, pc.lane, cf.s_begin, pieceDistance(pc, cf.s_begin)};
        c.priority = cf.priority;
        c.signalized = cf.signalized;
        c.ref_s = cf.other_s_begin;
        c.ref_d = c.ip.distance;
        c.slope = -1;
        c.anchor = cf.other_s_begin;
        c.s1 = cf.other_s_begin;
        c.s0 = std::max(0.0, cf.other_s_begin - upstream_);
        addWithUpstream(c, upstream_, path_set);
      }

      if (p_.vru) vruCandidates(pc, path_set);
    }

    // Merging without overlap: other predecessors of a lane the path enters at its start through a predecessor.
    // A lane that already overlaps the path meets it earlier, at its conflict, so this rule does not apply to it.
    std::unordered_set<LaneId> overlapping;
    for (const Candidate& c : candidates_) {
      if (c.leads_into == 0 && (c.type == InteractionType::Merging || c.type == InteractionType::Crossing)) {
        overlapping.insert(c.lane);
      }
    }
    for (const PathPiece& pc : out_.path) {
      const LaneRelations& rel = map_.relations(pc.lane);
      if (pc.s_begin <= kEps && followsUpstream(rel, path_set)) {
        for (LaneId q : rel.predecessors) {
          if (path_set.count(q) || overlapping.count(q)) continue;
          const Lane& ql = map_.lane(q);
          Candidate c;
          c.lane = q;
          c.order = 1;
          c.type = InteractionType::Merging;
          c.interacts_with = pc.lane;
          c.ip = {q, ql.length(), pc.lane, 0.0, pieceDistance(pc, 0.0)};
          c.ref_s = ql.length();
          c.ref_d = c.ip.distance;
          c.slope = -1;
          c.anchor = ql.length();
          c.s1 = ql.length();
          c.s0 = std::max(0.0, ql.length() - upstream_);
          addWithUpstream(c, upstream_, path_set);
        }
      }
    }
  }

  /// VRU lanes whose conflict with path piece pc starts on the pruned piece (see AoiParams::vru).
  void vruCandidates(const PathPiece& pc, const std::unordered_set<LaneId>& path_set) {
    for (const LaneMap::VruConflictRef& ref : map_.vruConflicts(pc.lane)) {
      const Lane& vl = map_.lane(ref.vru_lane);
      const Conflict& cf = map_.relations(ref.vru_lane).conflicts[ref.conflict];
      if (cf.type == ConflictType::Diverging) continue;
      // Seen from the path lane: its station interval is other_s_*, the VRU lane's s_*.
      if (cf.other_s_begin < pc.s_begin - kEps || cf.other_s_begin > pc.s_end + kEps) continue;
      Candidate c;
      c.lane = ref.vru_lane;
      c.order = 1;
      c.type = cf.type == ConflictType::Merging ? InteractionType::Merging : InteractionType::Crossing;
      c.interacts_with = pc.lane;
      c.ip = {ref.vru_lane, cf.s_begin, pc.lane, cf.other_s_begin, pieceDistance(pc, cf.other_s_begin)};
      c.priority = cf.priority == ConflictPriority::ThisLane    ? ConflictPriority::OtherLane
                   : cf.priority == ConflictPriority::OtherLane ? ConflictPriority::ThisLane
                                                                : cf.priority;
      c.signalized = cf.signalized;
      c.ref_s = cf.s_begin;
      c.ref_d = c.ip.distance;
      c.slope = -1;
      c.anchor = cf.s_begin;
      double speed = 0.0;
      if (vl.participants & kParticipantPedestrian) speed = std::max(p_.pedestrian_speed_mps, p_.jogger_speed_mps);
      if (vl.participants & kParticipantBicycle) speed = std::max(speed, p_.cyclist_speed_mps);
      const double time = clampd(std::max(0.0, c.ip.distance) / std::max(out_.ego_speed, p_.vru_min_ego_speed_mps), 0.0,
                                 p_.vru_max_time_s);
      const double span = std::min(upstream_, std::max(p_.vru_min_upstream_m, speed * time));
      // The shared space too: a VRU on the crosswalk over the path lane occupies the crosswalk's cells.
      c.s1 = std::max(cf.s_end, cf.s_begin);
      c.s0 = std::max(0.0, cf.s_begin - span);
      addWithUpstream(c, span, path_set);
    }
  }

  void secondaryCandidates() {
    std::unordered_set<LaneId> stop;
    for (const AoiLane& a : out_.lanes) stop.insert(a.lane);
    const double span = p_.secondary_upstream;
    const std::size_t n_primary = out_.lanes.size();
    for (std::size_t i = 0; i < n_primary; ++i) {
      const AoiLane& a = out_.lanes[i];                  // out_.lanes only grows in resolve(2), after this loop
      if (a.type == InteractionType::Keeping) continue;  // the path's interactions are primary by definition
      if (map_.lane(a.lane).vru()) continue;             // VRU lanes have no secondary lanes (AoiParams::vru)
      const Lane& al = map_.lane(a.lane);
      const LaneRelations& rel = map_.relations(a.lane);

      for (const Conflict& cf : rel.conflicts) {
        if (cf.type == ConflictType::Diverging || stop.count(cf.other)) continue;
        if (cf.s_end < a.s_begin - kEps || cf.s_begin > a.s_end + kEps) continue;  // overlap outside the pruned range
        Candidate c;
        c.lane = cf.other;
        c.order = 2;
        c.type = cf.type == ConflictType::Merging ? InteractionType::Merging : InteractionType::Crossing;
        c.interacts_with = a.lane;
        c.ip = {cf.other, cf.other_s_begin, a.lane, cf.s_begin, a.distanceAt(cf.s_begin)};
        c.priority = cf.priority;
        c.signalized = cf.signalized;
        c.ref_s = cf.other_s_begin;
        c.ref_d = c.ip.distance;
        c.slope = -1;
        c.anchor = cf.other_s_begin;
        c.s1 = std::max(cf.other_s_end, cf.other_s_begin);  // the shared space itself, then upstream
        c.s0 = std::max(0.0, cf.other_s_begin - span);
        addWithUpstream(c, span, stop);
      }

      for (const std::optional<Neighbour>& nb : {rel.left, rel.right}) {
        if (!nb || stop.count(nb->id)) continue;
        if (!nb->lane_change_allowed && !p_.include_forbidden_lane_changes) continue;
        const Lane& nl = map_.lane(nb->id);
        // The point of the primary lane nearest the ego (distance closest to zero within its range).
        const double zero_s = a.distance_ref_s - a.distance_ref / a.distance_slope;
        const double ip_a = clampd(zero_s, a.s_begin, a.s_end);
        const double ip_n = alongside(al, ip_a, nl);
        Candidate c;
        c.lane = nb->id;
        c.order = 2;
        c.type = InteractionType::Changing;
        c.interacts_with = a.lane;
        c.ip = {nb->id, ip_n, a.lane, ip_a, a.distanceAt(ip_a)};
        c.ref_s = ip_n;
        c.ref_d = c.ip.distance;
        c.slope = a.distance_slope;
        const double lo = alongside(al, a.s_begin, nl), hi = alongside(al, a.s_end, nl);
        c.s1 = std::max(lo, hi);
        const double low = std::min(lo, hi) - span;
        c.s0 = std::max(0.0, low);
        c.anchor = ip_n;
        candidates_.push_back(c);
        if (low < -kEps) upstream(c, c.lane, c.distanceAt(0.0), -low, stop);
      }

      // Merging into a lane-change neighbour from a lane the AOI does not follow (an on-ramp joining it).
      if (a.type == InteractionType::Changing && a.s_begin <= kEps && followsUpstream(rel, stop)) {
        for (LaneId q : rel.predecessors) {
          if (stop.count(q)) continue;
          const Lane& ql = map_.lane(q);
          Candidate c;
          c.lane = q;
          c.order = 2;
          c.type = InteractionType::Merging;
          c.interacts_with = a.lane;
          c.ip = {q, ql.length(), a.lane, 0.0, a.distanceAt(0.0)};
          c.ref_s = ql.length();
          c.ref_d = c.ip.distance;
          c.slope = -1;
          c.anchor = ql.length();
          c.s1 = ql.length();
          c.s0 = std::max(0.0, ql.length() - span);
          addWithUpstream(c, span, stop);
        }
      }
    }
  }

  // ------------------------------------------------------------------------------------------ resolution
  /// Merges the candidates of `order` into one AoiLane per lane: the most important candidate's interaction and
  /// distances, the hull of all ranges (order-1 lanes are never re-added as order 2).
  void resolve(int order) {
    std::vector<Candidate> cs;
    cs.swap(candidates_);
    std::unordered_map<LaneId, std::size_t> group;  // lane -> index into lanes
    std::vector<std::vector<const Candidate*>> groups;
    std::vector<LaneId> lane_order;
    for (const Candidate& c : cs) {
      if (c.order != order || (order == 2 && inPrimary(c.lane))) continue;
      auto it = group.find(c.lane);
      if (it == group.end()) {
        it = group.emplace(c.lane, groups.size()).first;
        groups.emplace_back();
        lane_order.push_back(c.lane);
      }
      groups[it->second].push_back(&c);
    }
    auto better = [](const Candidate* x, const Candidate* y) {
      const int rx = importanceRank(x->type), ry = importanceRank(y->type);
      if (rx != ry) return rx < ry;
      if ((x->leads_into == 0) != (y->leads_into == 0)) return x->leads_into == 0;
      if (std::abs(x->ip.distance) != std::abs(y->ip.distance)) {
        return std::abs(x->ip.distance) < std::abs(y->ip.distance);
      }
      return x->distanceAt(x->s1) < y->distanceAt(y->s1);
    };
    std::vector<AoiLane> made;
    made.reserve(groups.size());
    for (std::size_t g = 0; g < groups.size(); ++g) {
      const auto& members = groups[g];
      const Candidate* best = *std::min_element(members.begin(), members.end(), better);
      AoiLane a;
      a.lane = best->lane;
      a.order = order;
      a.type = best->type;
      a.leads_into = best->leads_into;
      a.interaction = best->ip;
      a.priority = best->priority;
      a.signalized = best->signalized;
      a.participants = map_.lane(a.lane).participants;
      a.s_begin = 1e300;
      a.s_end = -1e300;
      for (const Candidate* c : members) {
        a.s_begin = std::min(a.s_begin, c->s0);
        a.s_end = std::max(a.s_end, c->s1);
        if (best->type != InteractionType::Keeping && c->interacts_with != 0 &&
            std::find(a.interacts_with.begin(), a.interacts_with.end(), c->interacts_with) == a.interacts_with.end()) {
          a.interacts_with.push_back(c->interacts_with);
        }
      }
      // Stations come from projections between neighbours: snap the round-off at the lane ends.
      const double len = map_.lane(a.lane).length();
      a.s_begin = a.s_begin < kEps ? 0.0 : std::min(a.s_begin, len);
      a.s_end = a.s_end > len - kEps ? len : std::max(a.s_end, a.s_begin);
      a.distance_ref_s = best->ref_s;
      a.distance_ref = best->ref_d;
      a.distance_slope = best->slope;
      a.anchor_s = clampd(best->anchor, a.s_begin, a.s_end);
      made.push_back(std::move(a));
    }
    // Path lanes in path order first; the others by how soon the ego meets their interaction.
    std::stable_sort(made.begin(), made.end(), [this](const AoiLane& x, const AoiLane& y) {
      const bool kx = x.type == InteractionType::Keeping, ky = y.type == InteractionType::Keeping;
      if (kx != ky) return kx;
      if (kx) return path_index_.at(x.lane) < path_index_.at(y.lane);
      return x.interaction.distance < y.interaction.distance;
    });
    for (AoiLane& a : made) {
      if (order == 1) primary_index_.emplace(a.lane, out_.lanes.size());
      out_.lanes.push_back(std::move(a));
    }
    candidates_.clear();
  }

  // ------------------------------------------------------------------------------------------ cells
  double step(double distance, double length) const {
    if (p_.cell_growth <= 0.0 || out_.horizon <= 0.0) return length;
    return length * (1.0 + p_.cell_growth * std::abs(distance) / out_.horizon);
  }

  /// Cell boundaries from `from` towards `to`: steps of step(distance), the last cell absorbing a remainder under
  /// half a step so that no sliver cells appear.
  void cut(const AoiLane& a, double from, double to, std::vector<double>& out) const {
    const double dir = to >= from ? 1.0 : -1.0;
    double cur = from;
    const double length = (a.participants & kParticipantVehicle) ? p_.cell_length : p_.vru_cell_length_m;
    while (true) {
      const double rest = std::abs(to - cur);
      const double st = step(a.distanceAt(cur), length);
      if (rest <= 1.5 * st) break;
      cur += dir * st;
      out.push_back(cur);
    }
  }

  void makeCells(AoiLane& a) const {
    if (a.s_end - a.s_begin <= kEps) return;
    const Lane& l = map_.lane(a.lane);
    if (l.centerline.size() < 2) return;
    std::vector<double> bounds;
    bounds.push_back(a.s_begin);
    std::vector<double> down;
    if (a.anchor_s - a.s_begin > kEps) {
      cut(a, a.anchor_s, a.s_begin, down);
      bounds.insert(bounds.end(), down.rbegin(), down.rend());
      bounds.push_back(a.anchor_s);
    }
    if (a.s_end - a.anchor_s > kEps) {
      cut(a, a.anchor_s, a.s_end, bounds);
      bounds.push_back(a.s_end);
    } else {
      bounds.back() = a.s_end;
    }
    const std::size_t n = bounds.size() - 1;
    a.cells.reserve(n);
    for (std::size_t k = 0; k < n; ++k) {
      // Walk order: increasing distance (downstream for slope +1, upstream for slope -1).
      const std::size_t j = a.distance_slope > 0 ? k : n - 1 - k;
      const double s0 = bounds[j], s1 = bounds[j + 1];
      if (s1 - s0 <= 0.0) continue;
      AoiCell c;
      c.lane = a.lane;
      c.index = a.cells.size();
      c.s_begin = s0;
      c.s_end = s1;
      c.polygon = l.slicePolygon(s0, s1);
      const double mid = 0.5 * (s0 + s1);
      c.center = l.centerline.pointAt(mid);
      c.distance = a.distanceAt(mid);
      a.cells.push_back(std::move(c));
    }
  }

  /// A lane the route drives against traffic and the own-direction lane beside it.
  struct Borrow {
    LaneId oncoming = 0;
    LaneId own = 0;
  };

  const LaneMap& map_;
  const Route& route_;
  const AoiParams& p_;
  const EgoLaneMatch* ego_lane_;  // the route follower's match of the ego, or null
  AreaOfInterest& out_;
  double upstream_ = 0.0;
  double entry_s_ = 0.0;  ///< the path's station on its first lane beside the ego [m]
  std::vector<Borrow> borrows_;
  std::unordered_map<LaneId, std::size_t> route_index_;
  std::unordered_map<LaneId, std::size_t> path_index_;
  std::unordered_map<LaneId, std::size_t> primary_index_;
  std::vector<Candidate> candidates_;
};

}  // namespace

AreaOfInterest computeAreaOfInterest(const LaneMap& map, const Route& route, const Point2& ego_xy, double ego_yaw,
                                     double ego_speed, const AoiParams& params, const EgoLaneMatch* ego_lane) {
  params.validate();
  AreaOfInterest out;
  out.ego_xy = ego_xy;
  out.ego_yaw = ego_yaw;
  out.ego_speed = std::isfinite(ego_speed) ? std::abs(ego_speed) : 0.0;
  Builder(map, route, params, ego_lane, out).run();
  if (out.status == AoiStatus::Ok) out.message = "ok";
  return out;
}

}  // namespace core
}  // namespace interaction_lane_grid
