// Step 7 of the characterizer (issue 16): the hidden-space tracker fed with what the grid saw free, and the cells'
// earliest arrival and provable emptiness read back from it.

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>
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
}  // namespace

void trackHiddenSpace(const LaneMap& map, const AreaOfInterest& aoi, uint64_t map_generation, int64_t stamp_ns,
                      const GridView& grid, int8_t free_threshold, HiddenSpaceTracker& tracker, LaneGridResult& out,
                      const std::vector<SealedStretch>& sealed, const std::vector<TrackedObject>* objects) {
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
    if (fresh) observed.push_back({gl.lane, {}, {}, {}});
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
            {c.other, {}, {{std::max(0.0, a - probe_length), std::min(other->length(), b + probe_length)}}, {}});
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
        observed.push_back({s, {}, {{0.0, std::min(next->length(), kSuccessorProbeM)}}, {}});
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
  for (GridLane& gl : out.lanes) {
    for (GridCell& c : gl.cells) {
      c.earliest_arrival = tracker.earliestArrival(gl.lane, c.s_begin, c.s_end);
      c.decision_arrival = tracker.decisionArrival(gl.lane, c.s_begin, c.s_end);
      c.provably_empty = (c.state == CellState::Hidden || c.state == CellState::Unknown) &&
                         tracker.provablyEmpty(gl.lane, c.s_begin, c.s_end);
    }
  }
}

}  // namespace detail
}  // namespace core
}  // namespace interaction_lane_grid
