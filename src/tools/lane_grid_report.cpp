// lane_grid_report: listens to /lane_grid (and /ground_truth/lane_grid when a simulator bag plays) and, when the
// node shuts down, writes a short text report: per AOI lane over time, the visible distance and the protected,
// hidden and unknown stretches, the hidden space's earliest arrival at the interaction point and the share of Hidden
// cells provably empty (issue 16); against the truth (truth::LaneGridTruth, docs/ground_truth.md): the confusion
// matrix, per-class recall and precision, the unsafe cells, and the issue-14 targets met or missed. For people
// without RViz.
//   ~output  report file (default: stdout only)
//   ~period  seconds between report rows (default 1.0, in (0, 3600])
// Exit codes: 0 report written, 1 no LaneGrid received or the output file cannot be written, 2 bad parameter.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <string>

#include <ros/ros.h>

#include "interaction_lane_grid/LaneGrid.h"
#include "interaction_lane_grid/eval/lane_grid_compare.hpp"
#include "interaction_lane_grid/ros/lane_grid_conversions.hpp"

namespace ilg = interaction_lane_grid;

namespace {
const char* typeName(uint8_t t) {
  switch (t) {
    case 0:
      return "keeping";
    case 1:
      return "changing";
    case 2:
      return "merging";
    case 3:
      return "crossing";
  }
  return "?";
}
}  // namespace

int main(int argc, char** argv) {
  // A ROS node waits for its master: say what it does before that, so --help never hangs.
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::printf(
          "usage: rosrun interaction_lane_grid lane_grid_report [_output:=FILE] [_period:=SECONDS]\n"
          "  a ROS node: listens to /lane_grid (and /ground_truth/lane_grid) and writes its report at shutdown\n"
          "  ~output  report file (default: stdout only)\n"
          "  ~period  seconds between report rows (default 1.0, in (0, 3600])\n"
          "  exit codes: 0 report written, 1 no LaneGrid received or output not writable, 2 bad parameter\n");
      return 0;
    }
  }
  ros::init(argc, argv, "lane_grid_report");
  ros::NodeHandle nh, pnh("~");
  const std::string output = pnh.param<std::string>("output", "");
  const double period = pnh.param("period", 1.0);
  if (!(period > 0.0 && period <= 3600.0)) {
    std::fprintf(stderr, "lane_grid_report: ~period = %g must be in (0, 3600] s\n", period);
    return 2;
  }
  if (!output.empty() && !std::ofstream(output, std::ios::app)) {
    std::fprintf(stderr, "lane_grid_report: cannot write ~output %s\n", output.c_str());
    return 1;
  }
  std::mutex m;
  std::ostringstream rows;
  std::map<uint64_t, ilg::LaneGrid::ConstPtr> grids, truths;
  ros::Time first, last_row;
  int frames = 0, degraded = 0;
  std::map<std::string, int> missing_count;
  std::size_t hidden_cells = 0, hidden_proven = 0;  // over every message, not only the rows
  auto on_grid = [&](const ilg::LaneGrid::ConstPtr& g) {
    std::lock_guard<std::mutex> l(m);
    ++frames;
    if (g->status != ilg::LaneGrid::OK) {
      ++degraded;
      for (const auto& x : g->missing) ++missing_count[x];
    }
    grids[g->header.stamp.toNSec()] = g;
    for (const auto& l : g->lanes) {
      for (const auto& c : l.cells) {
        if (c.state != ilg::LaneGridCell::HIDDEN) continue;
        ++hidden_cells;
        hidden_proven += c.provably_empty ? 1 : 0;
      }
    }
    if (first.isZero()) first = g->header.stamp;
    // Differences in double seconds: ros::Duration throws beyond 2^31 s (a stamp in 2096 after one in 2021).
    const double since_row = g->header.stamp.toSec() - last_row.toSec();
    if (!last_row.isZero() && since_row >= 0.0 && since_row < period - 1e-3) return;
    last_row = g->header.stamp;
    char buf[256];
    std::snprintf(buf, sizeof(buf), "t = %5.1f s  status: %s\n", g->header.stamp.toSec() - first.toSec(),
                  g->status_message.c_str());
    rows << buf;
    for (const auto& l : g->lanes) {
      if (l.order != 1 || l.type == 0) continue;  // the lanes that interact with the path
      // The hidden space's earliest arrival at the cell nearest the interaction point (issue 16).
      const ilg::LaneGridCell* at = nullptr;
      for (const auto& c : l.cells) {
        if (at == nullptr ||
            std::abs(c.distance - l.interaction_distance) < std::abs(at->distance - l.interaction_distance))
          at = &c;
      }
      char arrival[64] = "no cells";
      if (at != nullptr) {
        if (at->earliest_arrival < 0.0f) {
          std::snprintf(arrival, sizeof(arrival), "none can reach the interaction point");
        } else if (at->earliest_arrival == 0.0f) {
          std::snprintf(arrival, sizeof(arrival), "one may be at the interaction point now");
        } else {
          std::snprintf(arrival, sizeof(arrival), "earliest arrival at the interaction point %.1f s",
                        at->earliest_arrival);
        }
      }
      std::snprintf(
          buf, sizeof(buf),
          "  lane %6lld %-9s visible %5.1f m | protected %5.1f m  hidden %5.1f m  unknown %5.1f m  "
          "safety %4.1f m | %s\n",
          static_cast<long long>(l.lane), typeName(l.type), l.visible_distance, l.protected_length, l.hidden_length,
          l.unknown_length, l.safety_length,
          l.worst_case_arrival >= 0.0
              ? ("a hidden car could arrive in " + std::to_string(l.worst_case_arrival).substr(0, 4) + " s").c_str()
              : "nothing unseen up to the horizon");
      rows << buf << "    hidden space: " << arrival << "\n";
      if (l.conflict_evaluated) rows << "    " << ilg::ros_glue::conflictSummary(l) << "\n";
    }
  };
  auto on_truth = [&](const ilg::LaneGrid::ConstPtr& g) {
    std::lock_guard<std::mutex> l(m);
    truths[g->header.stamp.toNSec()] = g;
  };
  auto s1 = nh.subscribe<ilg::LaneGrid>("lane_grid", 20, on_grid);
  auto s2 = nh.subscribe<ilg::LaneGrid>("ground_truth/lane_grid", 20, on_truth);
  ros::spin();

  std::lock_guard<std::mutex> l(m);
  std::ostringstream rep;
  rep << "=== interacting lane grid report\n";
  rep << frames << " LaneGrid messages";
  if (degraded > 0) {
    rep << ", " << degraded << " degraded (missing:";
    for (const auto& [k, v] : missing_count) rep << " " << k << " x" << v;
    rep << ")";
  }
  rep << "\n" << rows.str();
  {
    char buf[160];
    std::snprintf(buf, sizeof(buf), "hidden space: %zu of %zu Hidden cells provably empty (%.1f %%)\n", hidden_proven,
                  hidden_cells, hidden_cells > 0 ? 100.0 * static_cast<double>(hidden_proven) / hidden_cells : 0.0);
    rep << buf;
  }
  ilg::eval::GridAgreement total;
  int compared = 0;
  for (const auto& [stamp, t] : truths) {
    auto it = grids.find(stamp);
    if (it == grids.end()) continue;
    total.add(ilg::eval::compare(*it->second, *t));
    ++compared;
  }
  if (compared > 0) {
    char buf[256];
    std::snprintf(buf, sizeof(buf),
                  "=== against the simulator's ground truth (ideal observer): %d frames, %llu cells, agreement %.1f "
                  "%%\n",
                  compared, static_cast<unsigned long long>(total.compared), 100.0 * total.rate());
    rep << buf << total.table() << total.classes();
    // The targets of issue 14 (docs/ground_truth.md): reported, not enforced here (the rostests hold the bounds).
    struct Target {
      const char* what;
      double value, target;
      bool at_most;
    };
    const Target targets[] = {
        {"agreement", total.rate(), 0.985, false},
        {"occupied recall", total.recall(ilg::LaneGridCell::OCCUPIED), 0.95, false},
        {"safety recall", total.recall(ilg::LaneGridCell::SAFETY), 0.90, false},
        {"unsafe cells", total.unsafeFraction(), 0.001, true},
    };
    rep << "targets (issue 14):\n";
    for (const Target& t : targets) {
      if (t.value < 0.0) {
        std::snprintf(buf, sizeof(buf), "  %-16s  n/a (no such truth cell)  target %s %.1f %%\n", t.what,
                      t.at_most ? "<=" : ">=", 100.0 * t.target);
      } else {
        const bool met = t.at_most ? t.value <= t.target : t.value >= t.target;
        std::snprintf(buf, sizeof(buf), "  %-16s %7.2f %%  target %s %.1f %%  %s by %.2f points\n", t.what,
                      100.0 * t.value, t.at_most ? "<=" : ">=", 100.0 * t.target, met ? "met" : "MISSED",
                      100.0 * std::abs(t.value - t.target));
      }
      rep << buf;
    }
    const uint64_t t0 = truths.empty() ? 0 : truths.begin()->first;
    const std::size_t listed = std::min<std::size_t>(total.unsafe.size(), 20);
    if (listed > 0) {
      rep << "unsafe cells, the first " << listed << " of " << total.unsafe.size() << ":\n";
      for (std::size_t i = 0; i < listed; ++i) {
        const ilg::eval::UnsafeCell& u = total.unsafe[i];
        std::snprintf(buf, sizeof(buf), "  t = %6.2f s lane %lld cell %u (s %.1f..%.1f m): truth %s, output %s\n",
                      1e-9 * static_cast<double>(u.stamp_ns - t0), static_cast<long long>(u.lane), u.index, u.s_begin,
                      u.s_end, ilg::eval::stateName(u.truth), ilg::eval::stateName(u.output));
        rep << buf;
      }
    }
    if (!total.lane_mismatches.empty()) {
      rep << total.lane_mismatches.size() << " lanes present on one side only, in " << total.laneMismatchFrames()
          << " frames\n";
    }
  }
  std::fputs(rep.str().c_str(), stdout);
  if (!output.empty()) {
    std::ofstream f(output);
    f << rep.str();
    if (!f) {
      std::fprintf(stderr, "lane_grid_report: cannot write %s\n", output.c_str());
      return 1;
    }
    std::printf("report written to %s\n", output.c_str());
  }
  if (frames == 0) {
    std::fprintf(stderr, "lane_grid_report: no LaneGrid message on %s\n", s1.getTopic().c_str());
    return 1;
  }
  return 0;
}
