// Step 7 of the characterizer (issue 16): the hidden-space tracker fed with what the grid saw free, and the cells'
// earliest arrival and provable emptiness read back from it.

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>
#include <utility>
#include <vector>

#include "interaction_lane_grid/core/grid/grid_coverage.hpp"
#include "interaction_lane_grid/core/grid/lane_grid_steps.hpp"
#include "interaction_lane_grid/core/perception/objects.hpp"

namespace interaction_lane_grid {
namespace core {
namespace detail {

namespace {
// Free share from which a cell counts as entirely free (the shares are area ratios: rounding only).
constexpr double kEntirelyFree = 1.0 - 1e-6;
// How much of an untracked successor is probed [m]: more than the trims take (free margin + v_max x sweep, a few m).
constexpr double kSuccessorProbeM = 10.0;
// The blocker hold's lattice step along and across a lane [m].
constexpr double kHoldLatticeM = 0.1;

// Per kHoldLatticeM step of stations from the closed stretch's start to its end, the area of the lane there that is
// neither under a member's box nor on the chain's upstream side [m^2]. A lattice across the lane (bound to bound)
// over the stretch and 2 m either side. The upstream side: every point within r = w + a step of a disc centre, a
// point at least r from every member and r / 2 from both bounds, connected to the lattice's upstream row through such
// points. Such a disc touches no member and reaches past a gap under w (between two members, or a member and a
// bound: the centre is then at least sqrt(r^2 - (w - r / 2)^2) before the chain) by under a lattice step. Distances are
// 8-neighbour path lengths over the lattice points' own positions (two chamfer passes): never shorter than the
// straight line, so the upstream side comes out smaller, what lies ahead larger (the safe side).
// `seen` (second): the same, counting as under a member what lies within kExplainedBoxMarginM of its box (for a cell
// seen entirely, whose occupied evidence may spill that far: the grid's raster and the box's fit).
std::pair<std::vector<double>, std::vector<double>> aheadOfChain(const Lane& lane, const ClosedLane& cl, double w) {
  const double r_open = w + kHoldLatticeM;
  const double s_lo = std::max(0.0, cl.s_begin - 2.0), s_hi = std::min(lane.length(), cl.s_end + 2.0);
  const int rows = std::max(1, static_cast<int>(std::ceil((s_hi - s_lo) / kHoldLatticeM)));
  double width = 0.0;
  for (double v : lane.width) width = std::max(width, v);
  const int cols = std::max(1, static_cast<int>(std::ceil(width / kHoldLatticeM)));
  const std::size_t n = static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols);
  std::vector<Point2> at(n);
  std::vector<uint8_t> wall(n, 0), under(n, 0), near(n, 0), inner(n, 0);
  std::vector<double> cell_area(static_cast<std::size_t>(rows), 0.0);
  auto idx = [cols](int r, int q) { return static_cast<std::size_t>(r) * static_cast<std::size_t>(cols) + q; };
  for (int r = 0; r < rows; ++r) {
    const double s = s_lo + (r + 0.5) * kHoldLatticeM;
    const Point2 c = lane.centerline.pointAt(s);
    const Point2 right = lane.right.line.pointAt(lane.right.line.project(c).s);
    const Point2 left = lane.left.line.pointAt(lane.left.line.project(c).s);
    const double across = (left - right).norm();
    cell_area[static_cast<std::size_t>(r)] = kHoldLatticeM * across / cols;
    for (int q = 0; q < cols; ++q) {
      const std::size_t i = idx(r, q);
      const double u = (q + 0.5) / cols;
      at[i] = right + u * (left - right);
      wall[i] = std::min(u, 1.0 - u) * across < 0.5 * r_open;  // too near a bound for a disc centre (see above)
      for (const OrientedBox2& b : cl.boxes) {
        wall[i] = wall[i] || b.contains(at[i], r_open);
        under[i] = under[i] || b.contains(at[i], -kHoldLatticeM);
        near[i] = near[i] || b.contains(at[i], kExplainedBoxMarginM - kHoldLatticeM);
      }
    }
  }
  // The disc centres: free of the walls, flooded from the upstream row.
  std::vector<std::size_t> todo;
  for (int q = 0; q < cols; ++q) {
    if (!wall[idx(0, q)]) {
      inner[idx(0, q)] = 1;
      todo.push_back(idx(0, q));
    }
  }
  while (!todo.empty()) {
    const std::size_t i = todo.back();
    todo.pop_back();
    const int r = static_cast<int>(i / cols), q = static_cast<int>(i % cols);
    for (auto [dr, dq] : {std::pair<int, int>{1, 0}, {-1, 0}, {0, 1}, {0, -1}}) {
      const int r2 = r + dr, q2 = q + dq;
      if (r2 < 0 || r2 >= rows || q2 < 0 || q2 >= cols) continue;
      const std::size_t j = idx(r2, q2);
      if (wall[j] || inner[j]) continue;
      inner[j] = 1;
      todo.push_back(j);
    }
  }
  // Path length from the nearest disc centre, then within r_open of one: the upstream side.
  std::vector<double> d(n, std::numeric_limits<double>::infinity());
  for (std::size_t i = 0; i < n; ++i) {
    if (inner[i]) d[i] = 0.0;
  }
  auto relax = [&](int r, int q, int r2, int q2) {
    if (r2 < 0 || r2 >= rows || q2 < 0 || q2 >= cols) return;
    const std::size_t i = idx(r, q), j = idx(r2, q2);
    d[i] = std::min(d[i], d[j] + (at[i] - at[j]).norm());
  };
  for (int pass = 0; pass < 2; ++pass) {
    for (int r = 0; r < rows; ++r) {
      for (int q = 0; q < cols; ++q) {
        relax(r, q, r - 1, q - 1);
        relax(r, q, r - 1, q);
        relax(r, q, r - 1, q + 1);
        relax(r, q, r, q - 1);
      }
    }
    for (int r = rows - 1; r >= 0; --r) {
      for (int q = cols - 1; q >= 0; --q) {
        relax(r, q, r + 1, q + 1);
        relax(r, q, r + 1, q);
        relax(r, q, r + 1, q - 1);
        relax(r, q, r, q + 1);
      }
    }
  }
  // Per step of the closed stretch (from cl.s_begin).
  const int steps = std::max(0, static_cast<int>(std::ceil((cl.s_end - cl.s_begin) / kHoldLatticeM)));
  std::vector<double> ahead(static_cast<std::size_t>(steps), 0.0), ahead_seen(ahead);
  for (int r = 0; r < rows; ++r) {
    const double s = s_lo + (r + 0.5) * kHoldLatticeM;
    const long k = static_cast<long>(std::floor((s - cl.s_begin) / kHoldLatticeM));
    if (k < 0 || k >= steps) continue;
    for (int q = 0; q < cols; ++q) {
      const std::size_t i = idx(r, q);
      if (d[i] <= r_open) continue;
      if (!under[i]) ahead[static_cast<std::size_t>(k)] += cell_area[static_cast<std::size_t>(r)];
      if (!near[i]) ahead_seen[static_cast<std::size_t>(k)] += cell_area[static_cast<std::size_t>(r)];
    }
  }
  return {ahead, ahead_seen};
}

}  // namespace

void trackHiddenSpace(const LaneMap& map, const AreaOfInterest& aoi, uint64_t map_generation, int64_t stamp_ns,
                      const GridView& grid, int8_t free_threshold, HiddenSpaceTracker& tracker, LaneGridResult& out,
                      const std::vector<SealedStretch>& sealed, const std::vector<TrackedObject>* objects,
                      const std::vector<ClosedLane>* closed, double min_passing_width) {
  const double probe_length = tracker.params().probe_length_m;
  // The tracked road users by id, with the lane each is matched to (rule 4: cells they explain).
  std::unordered_map<int32_t, std::pair<const TrackedObject*, LaneId>> tracked;
  if (objects != nullptr) {
    std::unordered_map<int32_t, const TrackedObject*> by_id;
    for (const TrackedObject& o : *objects) by_id.emplace(o.id, &o);
    for (const ObjectUse& use : out.objects) {
      auto it = by_id.find(use.id);
      if (it != by_id.end() && use.lane != 0) tracked.emplace(use.id, std::make_pair(it->second, use.lane));
    }
  }
  Ring2 clip_a, clip_b;
  std::vector<LaneObservation> observed;
  std::unordered_map<LaneId, std::size_t> at;  // a lane listed twice by the AOI is one observation
  observed.reserve(out.lanes.size());
  for (std::size_t li = 0; li < out.lanes.size(); ++li) {
    const GridLane& gl = out.lanes[li];
    // An AOI lane the map does not have (an AOI of the previous map) cannot be tracked: its cells keep "may be
    // there already" (the characterizer tolerates such lanes; the tracker would refuse the frame).
    if (map.find(gl.lane) == nullptr) continue;
    auto [it, fresh] = at.emplace(gl.lane, observed.size());
    if (fresh) observed.push_back({gl.lane, {}, {}, {}, {}});
    LaneObservation& o = observed[it->second];
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (std::size_t ci = 0; ci < gl.cells.size(); ++ci) {
      const GridCell& c = gl.cells[ci];
      lo = std::min(lo, c.s_begin);
      hi = std::max(hi, c.s_end);
      // Entirely free only: a cell 90 % free (Free) may hide a road user's corner in the rest.
      if (c.observed && c.base_state == CellState::Free && c.free >= kEntirelyFree) {
        o.seen_free.push_back({c.s_begin, c.s_end});
        continue;
      }
      // Explained by a tracked road user (see the header): what is not free in it is that road user, seen.
      if (!c.observed || c.base_state != CellState::Occupied || c.hidden + c.unknown > 1.0 - kEntirelyFree) continue;
      auto t = tracked.find(c.occupying_object);
      if (t == tracked.end() || t->second.second != gl.lane || li >= aoi.lanes.size()) continue;
      const Ring2& cell = aoi.lanes[li].cells[ci].polygon;  // out.lanes follows aoi.lanes
      const double area = std::abs(signedArea(cell));
      OrientedBox2 box = t->second.first->box;
      box.length += 2.0 * kExplainedBoxMarginM;
      box.width += 2.0 * kExplainedBoxMarginM;
      const double inside = convexClipArea(cell, box.corners(), clip_a, clip_b);
      if (area > 0.0 && (1.0 - c.free) * area <= inside + (1.0 - kEntirelyFree) * area) {
        o.explained.push_back({c.s_begin, c.s_end});
      }
    }
    // A lane closed by stopped blockers is held (LaneHold) when nobody can be in the closed stretch ahead of the chain
    // (the header; aheadOfChain()).
    const ClosedLane* cl = nullptr;
    if (closed != nullptr && !o.hold && li < aoi.lanes.size()) {
      for (const ClosedLane& x : *closed) {
        if (x.lane_index == li) cl = &x;
      }
    }
    if (cl != nullptr) {
      const auto [ahead_any, ahead_seen] = aheadOfChain(map.lane(gl.lane), *cl, min_passing_width);
      bool clear = true;
      for (std::size_t ci = 0; ci < gl.cells.size() && clear; ++ci) {
        const GridCell& c = gl.cells[ci];
        if (c.s_end <= cl->s_begin || c.s_begin >= cl->s_end || c.free >= kEntirelyFree) continue;
        // Ahead of the chain the cell holds nobody: what lies there beyond the members' boxes (grown by
        // kExplainedBoxMarginM, the occupied evidence's spill as for rule 4) is no more than its free share, and its
        // unseen share fits into what is not ahead (under a box or on the chain's upstream side).
        const double area = std::abs(signedArea(aoi.lanes[li].cells[ci].polygon));
        const double k0 = std::floor((c.s_begin - cl->s_begin) / kHoldLatticeM);
        double in_ahead = 0.0, in_ahead_seen = 0.0;
        for (long k = std::max(0L, static_cast<long>(k0)); k < static_cast<long>(ahead_any.size()); ++k) {
          const double sk = cl->s_begin + (static_cast<double>(k) + 0.5) * kHoldLatticeM;
          if (sk < c.s_begin) continue;
          if (sk >= c.s_end) break;
          in_ahead += ahead_any[static_cast<std::size_t>(k)];
          in_ahead_seen += ahead_seen[static_cast<std::size_t>(k)];
        }
        clear = area > 0.0 && in_ahead_seen <= c.free * area && (c.hidden + c.unknown) * area <= area - in_ahead;
      }
      if (clear) {
        o.explained.push_back({cl->s_begin, cl->s_end});
        o.hold = LaneHold{cl->cause, cl->s_begin, cl->s_end, cl->release_s};
      }
    }
    // The lane's stations the AOI did not cut into cells (beyond its horizon, past the interaction point) are
    // probed in the grid, so that the set need not hold them for ever.
    if (probe_length > 0.0 && lo <= hi) {
      const double length = map.lane(gl.lane).length();
      if (lo > 0.0) o.probe.push_back({std::max(0.0, lo - probe_length), lo});
      if (hi < length) o.probe.push_back({hi, std::min(length, hi + probe_length)});
    }
  }
  // Vehicle lanes the AOI left out that overlap an AOI lane (a lane diverging from the path's, a turn the ego gives
  // no way to): tracked too, from the grid alone, over their overlap and as far upstream as the probe length, so
  // that their road users reach the AOI lane's stretch only as the set allows instead of at any time.
  if (probe_length > 0.0) {
    const std::size_t aoi_lanes = observed.size();
    for (std::size_t i = 0; i < aoi_lanes; ++i) {
      for (const Conflict& c : map.relations(observed[i].lane).conflicts) {
        const Lane* other = map.find(c.other);
        if (other == nullptr || !other->vehicle || at.count(c.other) != 0) continue;
        at.emplace(c.other, observed.size());
        const double a = std::min(c.other_s_begin, c.other_s_end), b = std::max(c.other_s_begin, c.other_s_end);
        observed.push_back(
            {c.other, {}, {{std::max(0.0, a - probe_length), std::min(other->length(), b + probe_length)}}, {}, {}});
      }
    }
    // The successors of all these that nothing else tracks: over their first metres only, so that a stretch seen
    // free to a lane's end may join theirs (HiddenSpaceTracker::update's trims) instead of losing its end for ever.
    const std::size_t tracked = observed.size();
    for (std::size_t i = 0; i < tracked; ++i) {
      for (LaneId s : map.relations(observed[i].lane).successors) {
        const Lane* next = map.find(s);
        if (next == nullptr || !next->vehicle || at.count(s) != 0) continue;
        at.emplace(s, observed.size());
        observed.push_back({s, {}, {{0.0, std::min(next->length(), kSuccessorProbeM)}}, {}, {}});
      }
    }
  }
  CoverageScratch scratch;
  auto probe_free = [&](LaneId id, double s0, double s1) {
    const Ring2 slab = map.lane(id).slicePolygon(s0, s1);
    bool free = true;
    double inside = 0.0;
    const double area = forEachCellCoverage(grid, slab, scratch, [&](int col, int row, double a) {
      inside += a;
      const int8_t v = grid.at(col, row);
      free = free && v >= 0 && v <= free_threshold;
    });
    return free && area > 0.0 && inside >= area * (1.0 - 1e-9);  // all of it on the grid, every grid cell free
  };
  tracker.update(map, map_generation, stamp_ns, aoi.ego_xy, observed, probe_free, sealed);
  // The set holds unseen road users only: a tracked one's cells are never provably empty. Its box may fall short of
  // it (a face at the nearest noisy return, a guessed length), so every box is grown by kExplainedBoxMarginM, the
  // margin rule 4 allows its evidence (highway_lane_change, session 10: a car's front 0.09 m^2 into a Hidden cell
  // proven empty once its track anchored the box at the seen corner).
  std::vector<OrientedBox2> grown;
  if (objects != nullptr) {
    grown.reserve(objects->size());
    for (const TrackedObject& o : *objects) {
      OrientedBox2 box = o.box;
      box.length += 2.0 * kExplainedBoxMarginM;
      box.width += 2.0 * kExplainedBoxMarginM;
      grown.push_back(box);
    }
  }
  for (std::size_t li = 0; li < out.lanes.size(); ++li) {
    GridLane& gl = out.lanes[li];
    for (std::size_t ci = 0; ci < gl.cells.size(); ++ci) {
      GridCell& c = gl.cells[ci];
      c.earliest_arrival = tracker.earliestArrival(gl.lane, c.s_begin, c.s_end);
      c.decision_arrival = tracker.decisionArrival(gl.lane, c.s_begin, c.s_end);
      c.provably_empty = (c.state == CellState::Hidden || c.state == CellState::Unknown) &&
                         tracker.provablyEmpty(gl.lane, c.s_begin, c.s_end);
      if (!c.provably_empty || grown.empty()) continue;
      if (li >= aoi.lanes.size() || ci >= aoi.lanes[li].cells.size()) {
        c.provably_empty = false;  // no polygon to test against the boxes: not proven
        continue;
      }
      const Ring2& cell = aoi.lanes[li].cells[ci].polygon;
      for (const OrientedBox2& box : grown) {
        if (convexClipArea(cell, box.corners(), clip_a, clip_b) > 0.0) {
          c.provably_empty = false;
          break;
        }
      }
    }
  }
}

}  // namespace detail
}  // namespace core
}  // namespace interaction_lane_grid
