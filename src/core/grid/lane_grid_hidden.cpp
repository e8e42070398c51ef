// Step 7 of the characterizer (issue 16): the hidden-space tracker fed with what the grid saw free, and the cells'
// earliest arrival and provable emptiness read back from it.

#include <cmath>
#include <limits>
#include <unordered_map>
#include <vector>

#include "interaction_lane_grid/core/grid/lane_grid_steps.hpp"

namespace interaction_lane_grid {
namespace core {
namespace detail {

namespace {
// Free share from which a cell counts as entirely free (the shares are area ratios: rounding only).
constexpr double kEntirelyFree = 1.0 - 1e-6;
}  // namespace

void trackHiddenSpace(const LaneMap& map, const AreaOfInterest& aoi, uint64_t map_generation, int64_t stamp_ns,
                      HiddenSpaceTracker& tracker, LaneGridResult& out) {
  std::vector<LaneObservation> observed;
  std::unordered_map<LaneId, std::size_t> at;  // a lane listed twice by the AOI is one observation
  observed.reserve(out.lanes.size());
  for (const GridLane& gl : out.lanes) {
    // An AOI lane the map does not have (an AOI of the previous map) cannot be tracked: its cells keep "may be
    // there already" (the characterizer tolerates such lanes; the tracker would refuse the frame).
    if (map.find(gl.lane) == nullptr) continue;
    auto [it, fresh] = at.emplace(gl.lane, observed.size());
    if (fresh) observed.push_back({gl.lane, {}});
    LaneObservation& o = observed[it->second];
    for (const GridCell& c : gl.cells) {
      // Entirely free only: a cell 90 % free (Free) may hide a road user's corner in the rest.
      if (c.observed && c.base_state == CellState::Free && c.free >= kEntirelyFree) {
        o.seen_free.push_back({c.s_begin, c.s_end});
      }
    }
  }
  tracker.update(map, map_generation, stamp_ns, aoi.ego_xy, observed);
  for (GridLane& gl : out.lanes) {
    for (GridCell& c : gl.cells) {
      c.earliest_arrival = tracker.earliestArrival(gl.lane, c.s_begin, c.s_end);
      c.provably_empty = (c.state == CellState::Hidden || c.state == CellState::Unknown) &&
                         tracker.provablyEmpty(gl.lane, c.s_begin, c.s_end);
    }
  }
}

}  // namespace detail
}  // namespace core
}  // namespace interaction_lane_grid
