#include "path_transitions.h"

#include <cmath>
#include <limits>

namespace interaction_lane_grid {
namespace rviz_plugin {
namespace {

const AoiLane* findLane(const AreaOfInterest& msg, int64_t id) {
  for (const AoiLane& l : msg.lanes) {
    if (l.lane == id) return &l;
  }
  return nullptr;
}

// The lane's cell holding station s (the nearest one when none does: a piece may begin past the pruned cells).
const AoiCell* cellAt(const AoiLane& lane, double s) {
  const AoiCell* best = nullptr;
  double gap = std::numeric_limits<double>::infinity();
  for (const AoiCell& c : lane.cells) {
    // A cell holds [s_begin, s_end): a station on a boundary is the later cell's.
    const double g = s < c.s_begin ? c.s_begin - s : s >= c.s_end ? s - c.s_end + 1e-9 : 0.0;
    if (g < gap) {
      gap = g;
      best = &c;
    }
  }
  return best;
}

// The cell of `lane` nearest a point among those over [s0, s1] (the path's piece on it), or among all when none is.
const AoiCell* nearestCell(const AoiLane& lane, const geometry_msgs::Point& p, double s0, double s1) {
  const AoiCell* best = nullptr;
  double d2 = std::numeric_limits<double>::infinity();
  bool any = false;
  for (const AoiCell& c : lane.cells) any = any || (c.s_end > s0 && c.s_begin < s1);
  for (const AoiCell& c : lane.cells) {
    if (any && !(c.s_end > s0 && c.s_begin < s1)) continue;
    const double dx = c.center.x - p.x, dy = c.center.y - p.y;
    if (dx * dx + dy * dy < d2) {
      d2 = dx * dx + dy * dy;
      best = &c;
    }
  }
  return best;
}

}  // namespace

std::vector<PathTransition> pathTransitions(const AreaOfInterest& msg) {
  std::vector<PathTransition> out;
  const std::size_t n = msg.path_lanes.size();
  if (msg.path_via.size() != n || msg.path_s_begin.size() != n || msg.path_s_end.size() != n) return out;
  for (std::size_t i = 0; i < n; ++i) {
    const uint8_t via = msg.path_via[i];
    const AoiLane* lane = findLane(msg, msg.path_lanes[i]);
    if (lane == nullptr || lane->cells.empty()) continue;
    PathTransition t;
    t.via = via;
    t.lane = lane->lane;
    t.behind = i < msg.path_behind.size() && msg.path_behind[i];
    if (via == 5) {  // along the oncoming lane, against its direction: the piece's cells
      for (const AoiCell& c : lane->cells) {
        if (c.s_end > msg.path_s_begin[i] && c.s_begin < msg.path_s_end[i]) t.cells.push_back(&c);
      }
      if (t.cells.empty()) continue;
      t.from = t.to = t.cells.front()->center;
      out.push_back(std::move(t));
      continue;
    }
    if (via < 2 || via > 6 || i == 0) continue;
    const AoiLane* prev = findLane(msg, msg.path_lanes[i - 1]);
    if (prev == nullptr || prev->cells.empty()) continue;
    // Where the path enters the lane: at path_s_begin (a change in the own direction, back from the oncoming lane);
    // into an oncoming lane, driven against its stations, at the end of its piece nearer the piece left. The arrow
    // starts at the cell of the piece left nearest the cell entered.
    const AoiCell* entered = cellAt(*lane, msg.path_s_begin[i]);
    const double p0 = msg.path_s_begin[i - 1], p1 = msg.path_s_end[i - 1];
    const AoiCell* left = nearestCell(*prev, entered->center, p0, p1);
    if (via == 4) {
      const AoiCell* other = cellAt(*lane, std::nextafter(msg.path_s_end[i], -1e300));
      const AoiCell* other_left = nearestCell(*prev, other->center, p0, p1);
      auto d2 = [](const AoiCell* x, const AoiCell* y) {
        const double dx = x->center.x - y->center.x, dy = x->center.y - y->center.y;
        return dx * dx + dy * dy;
      };
      if (d2(other, other_left) < d2(entered, left)) {
        entered = other;
        left = other_left;
      }
    }
    if (entered == nullptr || left == nullptr) continue;
    t.from = left->center;
    t.to = entered->center;
    t.cells.push_back(entered);
    out.push_back(std::move(t));
  }
  return out;
}

}  // namespace rviz_plugin
}  // namespace interaction_lane_grid
