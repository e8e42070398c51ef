#include "interaction_lane_grid/ros/lane_grid_compare.hpp"

#include <algorithm>
#include <cstdio>
#include <unordered_map>

namespace interaction_lane_grid {
namespace ros_glue {

void GridAgreement::add(const GridAgreement& o) {
  compared += o.compared;
  agreeing += o.agreeing;
  for (int t = 0; t < 6; ++t)
    for (int s = 0; s < 6; ++s) confusion[t][s] += o.confusion[t][s];
}

std::string GridAgreement::table() const {
  static const char* names[6] = {"free", "occupied", "protected", "safety", "hidden", "unknown"};
  std::string out = "truth \\ output   free  occupied protected  safety  hidden unknown\n";
  char buf[160];
  for (int t = 0; t < 6; ++t) {
    std::snprintf(buf, sizeof(buf), "%-12s %8llu %8llu %8llu %8llu %8llu %8llu\n", names[t],
                  static_cast<unsigned long long>(confusion[t][0]), static_cast<unsigned long long>(confusion[t][1]),
                  static_cast<unsigned long long>(confusion[t][2]), static_cast<unsigned long long>(confusion[t][3]),
                  static_cast<unsigned long long>(confusion[t][4]), static_cast<unsigned long long>(confusion[t][5]));
    out += buf;
  }
  return out;
}

GridAgreement compare(const LaneGrid& output, const LaneGrid& truth) {
  GridAgreement g;
  std::unordered_map<int64_t, const LaneGridLane*> by_lane;
  for (const auto& l : truth.lanes) by_lane[l.lane] = &l;
  for (const auto& l : output.lanes) {
    auto it = by_lane.find(l.lane);
    if (it == by_lane.end()) continue;
    const auto& tc = it->second->cells;
    for (const auto& c : l.cells) {
      // The truth cell overlapping this one most.
      const LaneGridCell* best = nullptr;
      double best_overlap = 0.0;
      for (const auto& t : tc) {
        const double o = std::min(c.s_end, t.s_end) - std::max(c.s_begin, t.s_begin);
        if (o > best_overlap) {
          best_overlap = o;
          best = &t;
        }
      }
      if (best == nullptr || best_overlap < 0.5 * (c.s_end - c.s_begin)) continue;
      ++g.compared;
      g.agreeing += best->state == c.state ? 1 : 0;
      if (best->state < 6 && c.state < 6) ++g.confusion[best->state][c.state];
    }
  }
  return g;
}

}  // namespace ros_glue
}  // namespace interaction_lane_grid
