#include "interaction_lane_grid/eval/lane_grid_compare.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <unordered_map>
#include <unordered_set>

namespace interaction_lane_grid {
namespace eval {

namespace {

struct P2 {
  double x, y;
};

double segmentDistance(const P2& p, const P2& a, const P2& b) {
  const double dx = b.x - a.x, dy = b.y - a.y, l2 = dx * dx + dy * dy;
  const double u = l2 > 0.0 ? std::clamp(((p.x - a.x) * dx + (p.y - a.y) * dy) / l2, 0.0, 1.0) : 0.0;
  return std::hypot(p.x - (a.x + u * dx), p.y - (a.y + u * dy));
}

// Inside a convex ring of either orientation (on the border counts).
bool insideConvex(const P2& p, const std::vector<P2>& ring) {
  bool pos = false, neg = false;
  for (std::size_t i = 0; i < ring.size(); ++i) {
    const P2& a = ring[i];
    const P2& b = ring[(i + 1) % ring.size()];
    const double c = (b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x);
    pos = pos || c > 0.0;
    neg = neg || c < 0.0;
  }
  return !(pos && neg);
}

// Distance between two convex rings [m], 0 when they meet. Written apart from the stack's geometry (core::) on
// purpose: the judge shares no code with what it judges.
double convexDistance(const std::vector<P2>& a, const std::vector<P2>& b) {
  if (a.size() < 3 || b.size() < 3) return std::numeric_limits<double>::infinity();
  if (insideConvex(a[0], b) || insideConvex(b[0], a)) return 0.0;
  double d = std::numeric_limits<double>::infinity();
  for (int pass = 0; pass < 2; ++pass) {
    const std::vector<P2>& p = pass == 0 ? a : b;
    const std::vector<P2>& q = pass == 0 ? b : a;
    for (const P2& v : p) {
      for (std::size_t i = 0; i < q.size(); ++i) d = std::min(d, segmentDistance(v, q[i], q[(i + 1) % q.size()]));
    }
  }
  // Crossing edges with no vertex inside the other ring (a cross shape).
  auto cross = [](const P2& o, const P2& a, const P2& b) {
    return (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x);
  };
  for (std::size_t i = 0; i < a.size(); ++i) {
    const P2 &a0 = a[i], &a1 = a[(i + 1) % a.size()];
    for (std::size_t j = 0; j < b.size(); ++j) {
      const P2 &b0 = b[j], &b1 = b[(j + 1) % b.size()];
      if (cross(a0, a1, b0) * cross(a0, a1, b1) < 0.0 && cross(b0, b1, a0) * cross(b0, b1, a1) < 0.0) return 0.0;
    }
  }
  return d;
}

// A road user's footprint: its box (pose = footprint centre, yaw about z; dimensions x = length, y = width).
std::vector<P2> footprint(const TrackedObject& o) {
  const auto& q = o.pose.orientation;
  const double yaw = std::atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z));
  const double c = std::cos(yaw), s = std::sin(yaw), hl = 0.5 * o.dimensions.x, hw = 0.5 * o.dimensions.y;
  const double x = o.pose.position.x, y = o.pose.position.y;
  std::vector<P2> r;
  for (const auto& [a, b] : std::array<std::pair<double, double>, 4>{{{hl, hw}, {-hl, hw}, {-hl, -hw}, {hl, -hw}}})
    r.push_back({x + a * c - b * s, y + a * s + b * c});
  return r;
}

GridAgreement compareImpl(const LaneGrid& output, const LaneGrid& truth, const TrackedObjectArray* road_users,
                          double reach);

}  // namespace

const char* stateName(int state) {
  static const char* names[6] = {"free", "occupied", "protected", "safety", "hidden", "unknown"};
  return state >= 0 && state < 6 ? names[state] : "?";
}

uint64_t GridAgreement::truthCount(int cls) const {
  uint64_t n = 0;
  for (int s = 0; s < 6; ++s) n += confusion[cls][s];
  return n;
}

uint64_t GridAgreement::outputCount(int cls) const {
  uint64_t n = 0;
  for (int t = 0; t < 6; ++t) n += confusion[t][cls];
  return n;
}

double GridAgreement::recall(int cls) const {
  const uint64_t n = truthCount(cls);
  return n == 0 ? -1.0 : static_cast<double>(confusion[cls][cls]) / n;
}

double GridAgreement::precision(int cls) const {
  const uint64_t n = outputCount(cls);
  return n == 0 ? -1.0 : static_cast<double>(confusion[cls][cls]) / n;
}

std::size_t GridAgreement::laneMismatchFrames() const {
  std::unordered_set<uint64_t> frames;
  for (const auto& m : lane_mismatches) frames.insert(m.stamp_ns);
  return frames.size();
}

void GridAgreement::add(const GridAgreement& o) {
  frames += o.frames;
  no_output_frames += o.no_output_frames;
  compared += o.compared;
  agreeing += o.agreeing;
  unmatched += o.unmatched;
  for (int t = 0; t < 6; ++t)
    for (int s = 0; s < 6; ++s) confusion[t][s] += o.confusion[t][s];
  unsafe.insert(unsafe.end(), o.unsafe.begin(), o.unsafe.end());
  lane_mismatches.insert(lane_mismatches.end(), o.lane_mismatches.begin(), o.lane_mismatches.end());
  neighbour_checked = neighbour_checked || o.neighbour_checked;
  neighbour_occupied.insert(neighbour_occupied.end(), o.neighbour_occupied.begin(), o.neighbour_occupied.end());
}

std::string GridAgreement::table() const {
  std::string out = "truth \\ output   free  occupied protected  safety  hidden unknown\n";
  char buf[160];
  for (int t = 0; t < 6; ++t) {
    std::snprintf(buf, sizeof(buf), "%-12s %8llu %8llu %8llu %8llu %8llu %8llu\n", stateName(t),
                  static_cast<unsigned long long>(confusion[t][0]), static_cast<unsigned long long>(confusion[t][1]),
                  static_cast<unsigned long long>(confusion[t][2]), static_cast<unsigned long long>(confusion[t][3]),
                  static_cast<unsigned long long>(confusion[t][4]), static_cast<unsigned long long>(confusion[t][5]));
    out += buf;
  }
  return out;
}

std::string GridAgreement::classes() const {
  std::string out = "class        truth  recall   output precision\n";
  char buf[400];
  auto pct = [](double v) {
    char b[16];
    if (v < 0.0) return std::string("    -");
    std::snprintf(b, sizeof(b), "%5.1f", 100.0 * v);
    return std::string(b);
  };
  for (int c = 0; c < 6; ++c) {
    std::snprintf(buf, sizeof(buf), "%-10s %7llu  %s %%  %7llu  %s %%\n", stateName(c),
                  static_cast<unsigned long long>(truthCount(c)), pct(recall(c)).c_str(),
                  static_cast<unsigned long long>(outputCount(c)), pct(precision(c)).c_str());
    out += buf;
  }
  std::snprintf(buf, sizeof(buf),
                "%llu frames (%llu NO_OUTPUT); agreement %.2f %% of %llu cells; unsafe (output free/protected where "
                "the truth is occupied, safety, "
                "hidden or unknown) %zu = %.3f %%; lanes on one side only %zu (in %zu frames); output cells without a "
                "truth cell %llu\n",
                static_cast<unsigned long long>(frames), static_cast<unsigned long long>(no_output_frames),
                100.0 * rate(), static_cast<unsigned long long>(compared), unsafe.size(), 100.0 * unsafeFraction(),
                lane_mismatches.size(), laneMismatchFrames(), static_cast<unsigned long long>(unmatched));
  out += buf;
  if (neighbour_checked) {
    std::snprintf(buf, sizeof(buf),
                  "neighbour-lane Occupied (output occupied, truth not, beside a road user with no truth cell on "
                  "that lane) %zu\n",
                  neighbour_occupied.size());
    out += buf;
  }
  return out;
}

std::vector<std::string> GridAgreement::violations(const ClassBounds& b, uint64_t t0_ns, std::size_t max_listed) const {
  std::vector<std::string> v;
  char buf[256];
  if (b.agreement >= 0.0 && rate() < b.agreement) {
    std::snprintf(buf, sizeof(buf), "agreement %.4f < %.4f over %llu cells", rate(), b.agreement,
                  static_cast<unsigned long long>(compared));
    v.push_back(buf);
  }
  for (int c = 0; c < 6; ++c) {
    if (b.recall[c] >= 0.0 && truthCount(c) >= b.min_support && recall(c) < b.recall[c]) {
      std::snprintf(buf, sizeof(buf), "%s recall %.4f < %.4f (%llu truth cells)", stateName(c), recall(c), b.recall[c],
                    static_cast<unsigned long long>(truthCount(c)));
      v.push_back(buf);
    }
    if (b.precision[c] >= 0.0 && outputCount(c) >= b.min_support && precision(c) < b.precision[c]) {
      std::snprintf(buf, sizeof(buf), "%s precision %.4f < %.4f (%llu output cells)", stateName(c), precision(c),
                    b.precision[c], static_cast<unsigned long long>(outputCount(c)));
      v.push_back(buf);
    }
  }
  auto seconds = [t0_ns](uint64_t ns) { return ns >= t0_ns ? 1e-9 * static_cast<double>(ns - t0_ns) : 0.0; };
  if (b.max_unsafe_fraction >= 0.0 && unsafeFraction() > b.max_unsafe_fraction) {
    std::snprintf(buf, sizeof(buf), "unsafe cells %zu = %.4f %% > %.4f %% of %llu:", unsafe.size(),
                  100.0 * unsafeFraction(), 100.0 * b.max_unsafe_fraction, static_cast<unsigned long long>(compared));
    v.push_back(buf);
    for (std::size_t i = 0; i < unsafe.size() && i < max_listed; ++i) {
      const UnsafeCell& u = unsafe[i];
      std::snprintf(buf, sizeof(buf), "  t = %6.2f s lane %lld cell %u (s %.1f..%.1f m): truth %s, output %s",
                    seconds(u.stamp_ns), static_cast<long long>(u.lane), u.index, u.s_begin, u.s_end,
                    stateName(u.truth), stateName(u.output));
      v.push_back(buf);
    }
    if (unsafe.size() > max_listed) v.push_back("  ... " + std::to_string(unsafe.size() - max_listed) + " more");
  }
  if (b.max_neighbour_occupied >= 0 &&
      (!neighbour_checked || neighbour_occupied.size() > static_cast<std::size_t>(b.max_neighbour_occupied))) {
    v.push_back(neighbour_checked
                    ? "neighbour-lane Occupied cells " + std::to_string(neighbour_occupied.size()) + " > " +
                          std::to_string(b.max_neighbour_occupied) + ":"
                    : std::string("neighbour-lane Occupied cells bounded but not counted (no road users)"));
    for (std::size_t i = 0; i < neighbour_occupied.size() && i < max_listed; ++i) {
      const NeighbourOccupiedCell& n = neighbour_occupied[i];
      std::snprintf(buf, sizeof(buf),
                    "  t = %6.2f s lane %lld cell %u (s %.1f..%.1f m): truth %s, road user %d %.2f m away",
                    seconds(n.stamp_ns), static_cast<long long>(n.lane), n.index, n.s_begin, n.s_end,
                    stateName(n.truth), n.road_user, n.gap);
      v.push_back(buf);
    }
    if (neighbour_occupied.size() > max_listed)
      v.push_back("  ... " + std::to_string(neighbour_occupied.size() - max_listed) + " more");
  }
  if (b.lanes_must_match && laneMismatchFrames() > b.max_lane_mismatch_frames) {
    v.push_back(std::to_string(lane_mismatches.size()) + " lanes present on one side only, in " +
                std::to_string(laneMismatchFrames()) +
                " frames (allowed: " + std::to_string(b.max_lane_mismatch_frames) + "):");
    for (std::size_t i = 0; i < lane_mismatches.size() && i < max_listed; ++i) {
      const LaneMismatch& m = lane_mismatches[i];
      std::snprintf(buf, sizeof(buf), "  t = %6.2f s lane %lld %s", seconds(m.stamp_ns), static_cast<long long>(m.lane),
                    m.in_truth ? "in the truth, not in the output" : "in the output, not in the truth");
      v.push_back(buf);
    }
  }
  return v;
}

GridAgreement compare(const LaneGrid& output, const LaneGrid& truth) {
  return compareImpl(output, truth, nullptr, 0.0);
}

GridAgreement compare(const LaneGrid& output, const LaneGrid& truth, const TrackedObjectArray& truth_road_users,
                      double reach) {
  return compareImpl(output, truth, &truth_road_users, reach);
}

namespace {

GridAgreement compareImpl(const LaneGrid& output, const LaneGrid& truth, const TrackedObjectArray* road_users,
                          double reach) {
  GridAgreement g;
  const uint64_t stamp = output.header.stamp.toNSec();
  g.frames = 1;
  g.neighbour_checked = road_users != nullptr;
  std::vector<std::vector<P2>> feet;
  if (road_users != nullptr) {
    for (const auto& o : road_users->objects) feet.push_back(footprint(o));
  }
  if (output.status == LaneGrid::NO_OUTPUT && output.lanes.empty()) {
    g.no_output_frames = 1;
    return g;
  }
  std::unordered_map<int64_t, const LaneGridLane*> by_lane;
  for (const auto& l : truth.lanes) by_lane[l.lane] = &l;
  std::unordered_set<int64_t> in_output;
  for (const auto& l : output.lanes) {
    in_output.insert(l.lane);
    auto it = by_lane.find(l.lane);
    if (it == by_lane.end()) {
      g.lane_mismatches.push_back({stamp, l.lane, false});
      continue;
    }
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
      if (best == nullptr || best_overlap < 0.5 * (c.s_end - c.s_begin)) {
        ++g.unmatched;
        continue;
      }
      ++g.compared;
      g.agreeing += best->state == c.state ? 1 : 0;
      if (best->state < 6 && c.state < 6) ++g.confusion[best->state][c.state];
      const bool said_clear = c.state == LaneGridCell::FREE || c.state == LaneGridCell::PROTECTED;
      const bool not_clear = best->state == LaneGridCell::OCCUPIED || best->state == LaneGridCell::SAFETY ||
                             best->state == LaneGridCell::HIDDEN || best->state == LaneGridCell::UNKNOWN;
      if (said_clear && not_clear)
        g.unsafe.push_back({stamp, l.lane, c.index, c.s_begin, c.s_end, best->state, c.state});
      if (road_users != nullptr && c.state == LaneGridCell::OCCUPIED && best->state != LaneGridCell::OCCUPIED) {
        // Whose is it? The true road user nearest the cell; a neighbour's when that one has no truth cell here.
        std::vector<P2> cell;
        for (const auto& p : c.polygon) cell.push_back({p.x, p.y});
        std::size_t nearest = feet.size();
        double gap = reach;
        for (std::size_t k = 0; k < feet.size(); ++k) {
          const double d = convexDistance(cell, feet[k]);
          if (d <= gap) {
            gap = d;
            nearest = k;
          }
        }
        if (nearest == feet.size()) continue;
        const int32_t id = road_users->objects[nearest].id;
        bool on_this_lane = false;
        for (const auto& t : tc)
          on_this_lane = on_this_lane || (t.state == LaneGridCell::OCCUPIED && t.occupying_object == id);
        if (!on_this_lane)
          g.neighbour_occupied.push_back({stamp, l.lane, c.index, c.s_begin, c.s_end, best->state, id, gap});
      }
    }
  }
  for (const auto& l : truth.lanes) {
    if (!in_output.count(l.lane)) g.lane_mismatches.push_back({stamp, l.lane, true});
  }
  return g;
}

}  // namespace

}  // namespace eval
}  // namespace interaction_lane_grid
