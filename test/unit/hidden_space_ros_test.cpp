// Issue 16 "Proof": the hidden space tracked over frames is sound on the simulator's truth. Shipped scenarios are
// simulated and run through offline_lane_grid (the characterizer with its hidden-space tracker, default
// parameters); in every frame no cell the stack marks provably_empty may hold a road user:
//  - against the truth grid: the truth cell of the same lane and station range is not OCCUPIED (known road users);
//  - against every true road user, known to the truth or not (/ground_truth/objects): its footprint covers less
//    than 0.01 m^2 of the cell's polygon (the truth's Occupied threshold), computed with GEOS here, apart from the
//    characterizer's geometry.
// and no true road user is ever inside a cell before that cell's published earliest_arrival (issue 16, tracked and
// unseen road users): for every cell of every frame with an arrival other than 0 ("may be there now"), no true
// footprint covers 0.01 m^2 of it (GEOS) in any later frame of the truth before the stamp plus the arrival (-1:
// never), the same frame included.
// The share of Hidden cells proven empty and the go / no-go per conflict are reported per scenario (usefulness, not
// bounded): the margin with the temporal reasoning (conflict_arrival - ego_clear_time) and without it (the
// per-frame worst_case_arrival, from the first cell left Hidden or Unknown at the speed limit, - ego_clear_time).
// The check bites: with hidden_speed_factor 1.2 (v_max 16.7 m/s in a 50 km/h street) beyond_horizon's car at 22 m/s
// stood in 2 provably empty cells (t = 8.6 s and 9.1 s, lane 1011): the default is 1.6 since.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <unistd.h>

#include <geos_c.h>
#include <gtest/gtest.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <tf2/utils.h>

#include "interaction_lane_grid/LaneGrid.h"
#include "interaction_lane_grid/TrackedObjectArray.h"

namespace fs = std::filesystem;
namespace ilg = interaction_lane_grid;

namespace {

// GEOS (reentrant C API) with its own handle: polygons as rings of (x, y).
class Geos {
 public:
  Geos() : h_(GEOS_init_r()) {}
  ~Geos() { GEOS_finish_r(h_); }
  Geos(const Geos&) = delete;
  Geos& operator=(const Geos&) = delete;
  using Geom = std::unique_ptr<GEOSGeometry, std::function<void(GEOSGeometry*)>>;
  Geom polygon(const std::vector<std::pair<double, double>>& ring) const {
    GEOSCoordSequence* seq = GEOSCoordSeq_create_r(h_, static_cast<unsigned>(ring.size() + 1), 2);
    for (std::size_t i = 0; i <= ring.size(); ++i) {
      const auto& p = ring[i % ring.size()];
      GEOSCoordSeq_setX_r(h_, seq, static_cast<unsigned>(i), p.first);
      GEOSCoordSeq_setY_r(h_, seq, static_cast<unsigned>(i), p.second);
    }
    GEOSGeometry* shell = GEOSGeom_createLinearRing_r(h_, seq);
    GEOSContextHandle_t h = h_;
    return Geom(GEOSGeom_createPolygon_r(h_, shell, nullptr, 0), [h](GEOSGeometry* g) { GEOSGeom_destroy_r(h, g); });
  }
  double overlapArea(const GEOSGeometry* a, const GEOSGeometry* b) const {
    GEOSGeometry* i = GEOSIntersection_r(h_, a, b);
    if (i == nullptr) return std::nan("");  // GEOS failed: reported as a failure by the caller
    double area = 0.0;
    GEOSArea_r(h_, i, &area);
    GEOSGeom_destroy_r(h_, i);
    return area;
  }

 private:
  GEOSContextHandle_t h_;
};

struct Case {
  std::string scenario;
  std::string map;
  std::string route;  // the scenario's own, so that the stack's AOI is the truth's; "goal:ID" plans to that goal
};

struct Figures {
  std::size_t frames = 0, hidden = 0, hidden_proven = 0, unknown = 0, unknown_proven = 0;
  std::size_t matched = 0;             // provably empty cells with a truth cell of the same lane and stations
  std::size_t truth_violations = 0;    // ... that the truth calls OCCUPIED
  std::size_t object_violations = 0;   // provably empty cells under a true road user's footprint
  std::size_t promised = 0;            // cells (per frame) with an earliest arrival other than 0
  std::size_t arrival_checks = 0;      // (cell, later frame, true road user) pairs whose boxes meet, checked by GEOS
  std::size_t arrival_violations = 0;  // a true road user inside a cell before its earliest arrival
  std::size_t entered = 0;             // promised cells a true road user enters later (the check could fail)
  double min_slack = 1e9;              // the least time between a cell's earliest arrival and a true entry [s]
  // Go / no-go per conflict: frames evaluated, go with and without the temporal reasoning, margins [s].
  std::size_t decisions = 0, go = 0, go_without = 0;
  // Go checked on the truth: go lane-frames, their conflict cells later entered by a true road user (the check could
  // fail), and true road users in a go's conflict area before its conflict_arrival (go was wrong).
  std::size_t go_entered = 0, go_violations = 0;
  double go_min_slack = 1e9;
  double margin_sum = 0.0, margin_without_sum = 0.0, margin_min = 1e9, margin_without_min = 1e9;
  std::vector<std::string> examples;
};

struct Box {
  double x0, y0, x1, y1;
  bool meets(const Box& o) const { return x0 <= o.x1 && o.x0 <= x1 && y0 <= o.y1 && o.y0 <= y1; }
};
template <typename Ring>
Box boxOf(const Ring& ring) {
  Box b{1e300, 1e300, -1e300, -1e300};
  for (const auto& p : ring) {
    b.x0 = std::min(b.x0, static_cast<double>(p.first));
    b.y0 = std::min(b.y0, static_cast<double>(p.second));
    b.x1 = std::max(b.x1, static_cast<double>(p.first));
    b.y1 = std::max(b.y1, static_cast<double>(p.second));
  }
  return b;
}

using Grids = std::map<uint64_t, ilg::LaneGrid::ConstPtr>;

Figures runCase(const Case& c, const Geos& geos) {
  Figures f;
  const fs::path dir = fs::temp_directory_path() / ("ilg_hidden_" + std::to_string(::getpid()) + "_" + c.scenario);
  fs::create_directories(dir);
  const std::string yaml = std::string(ILG_SOURCE_DIR) + "/scenarios/" + c.scenario + ".yaml";
  // The stamp-pose observer (about 15 x cheaper than the sweep observer, simulate_scenario's default; with it this
  // test took 14 minutes): the checks that decide soundness here are against every true road user's footprint (GEOS,
  // below), which no observer changes; the truth grid only adds "a provably empty cell is not OCCUPIED by a known
  // road user".
  const std::string sim = std::string(ILG_TOOL_DIR) + "/simulate_scenario - " + yaml + " " +
                          (dir / "in.bag").string() + " --stamp-observer > /dev/null";
  EXPECT_EQ(std::system(sim.c_str()), 0) << sim;
  const std::string off = std::string(ILG_TOOL_DIR) + "/offline_lane_grid " + (dir / "in.bag").string() + " " +
                          (dir / "out.bag").string() + " --map " + c.map +
                          (c.route.rfind("goal:", 0) == 0 ? " --goal " + c.route.substr(5) : " --route " + c.route) +
                          " > /dev/null";
  EXPECT_EQ(std::system(off.c_str()), 0) << off;
  Grids truth, out;
  std::map<uint64_t, ilg::TrackedObjectArray::ConstPtr> objects;
  {
    rosbag::Bag in((dir / "in.bag").string());
    for (const auto& m : rosbag::View(
             in, rosbag::TopicQuery(std::vector<std::string>{"/ground_truth/lane_grid", "/ground_truth/objects"}))) {
      if (auto g = m.instantiate<ilg::LaneGrid>()) truth[g->header.stamp.toNSec()] = g;
      if (auto o = m.instantiate<ilg::TrackedObjectArray>()) objects[o->header.stamp.toNSec()] = o;
    }
    rosbag::Bag o((dir / "out.bag").string());
    for (const auto& m : rosbag::View(o, rosbag::TopicQuery("/lane_grid"))) {
      if (auto g = m.instantiate<ilg::LaneGrid>()) out[g->header.stamp.toNSec()] = g;
    }
  }
  fs::remove_all(dir);
  EXPECT_GT(out.size(), 10u) << c.scenario;
  // The true footprints of every stamp (boxes and GEOS polygons), for both checks.
  struct Footprint {
    int32_t id;
    Box box;
    Geos::Geom poly;
  };
  std::map<uint64_t, std::vector<Footprint>> footprints;
  for (const auto& [stamp, arr] : objects) {
    auto& v = footprints[stamp];
    for (const auto& ob : arr->objects) {
      const double yaw = tf2::getYaw(ob.pose.orientation);
      const double cx = ob.pose.position.x, cy = ob.pose.position.y;
      const double hl = 0.5 * ob.dimensions.x, hw = 0.5 * ob.dimensions.y;
      const double c0 = std::cos(yaw), s0 = std::sin(yaw);
      std::vector<std::pair<double, double>> ring;
      for (const auto& [u, w] : std::vector<std::pair<double, double>>{{hl, hw}, {-hl, hw}, {-hl, -hw}, {hl, -hw}}) {
        ring.emplace_back(cx + c0 * u - s0 * w, cy + s0 * u + c0 * w);
      }
      v.push_back({ob.id, boxOf(ring), geos.polygon(ring)});
    }
  }
  const uint64_t t0 = out.empty() ? 0 : out.begin()->first;
  for (const auto& [stamp, grid] : out) {
    // Earliest arrival: no true road user inside a cell before it.
    for (const auto& lane : grid->lanes) {
      for (const auto& cell : lane.cells) {
        if (cell.earliest_arrival == 0.0f || cell.polygon.size() < 3) continue;
        ++f.promised;
        std::vector<std::pair<double, double>> ring;
        for (const auto& p : cell.polygon) ring.emplace_back(p.x, p.y);
        const Box cb = boxOf(ring);
        Geos::Geom poly;
        const double horizon = cell.earliest_arrival < 0.0f ? 1e300 : static_cast<double>(cell.earliest_arrival);
        // The first later frame a true road user is inside: before the horizon a violation, after it the slack.
        bool entered = false;
        for (auto it = footprints.lower_bound(stamp); it != footprints.end() && !entered; ++it) {
          const double dt = 1e-9 * static_cast<double>(it->first - stamp);
          for (const Footprint& fp : it->second) {
            if (!fp.box.meets(cb)) continue;
            if (!poly) poly = geos.polygon(ring);
            ++f.arrival_checks;
            const double a = geos.overlapArea(poly.get(), fp.poly.get());
            EXPECT_FALSE(std::isnan(a)) << c.scenario << ": GEOS failed";
            if (!(a >= 0.01)) continue;
            entered = true;
            ++f.entered;
            if (dt >= horizon) {
              f.min_slack = std::min(f.min_slack, dt - horizon);
              break;
            }
            ++f.arrival_violations;
            if (f.examples.size() < 10) {
              char buf[240];
              std::snprintf(buf, sizeof(buf),
                            "t=%.1f s lane %lld cell %u [%.1f, %.1f] state %u: earliest arrival %.2f s, true road "
                            "user %d inside after %.2f s (%.2f m^2)",
                            1e-9 * static_cast<double>(stamp - t0), static_cast<long long>(lane.lane), cell.index,
                            cell.s_begin, cell.s_end, cell.state, cell.earliest_arrival, fp.id, dt, a);
              f.examples.push_back(buf);
            }
            break;
          }
        }
      }
      // Go / no-go (reported), and every go checked: no true road user at all (lead vehicles included, stricter than
      // the decision's own claim) in the conflict area's cells before the stamp plus conflict_arrival.
      if (lane.conflict_evaluated && lane.go) {
        const double horizon = lane.conflict_arrival < 0.0 ? 1e300 : lane.conflict_arrival;
        double first = 1e300;  // the first true entry into the conflict area [s after the stamp]
        for (const auto& cell : lane.cells) {
          if (cell.s_end <= lane.conflict_s_begin || cell.s_begin >= lane.conflict_s_end || cell.polygon.size() < 3) {
            continue;
          }
          std::vector<std::pair<double, double>> ring;
          for (const auto& p : cell.polygon) ring.emplace_back(p.x, p.y);
          const Box cb = boxOf(ring);
          const Geos::Geom poly = geos.polygon(ring);
          for (auto it = footprints.lower_bound(stamp); it != footprints.end(); ++it) {
            const double dt = 1e-9 * static_cast<double>(it->first - stamp);
            if (dt >= first) break;
            bool in = false;
            for (const Footprint& fp : it->second) {
              if (!fp.box.meets(cb)) continue;
              const double a = geos.overlapArea(poly.get(), fp.poly.get());
              EXPECT_FALSE(std::isnan(a)) << c.scenario << ": GEOS failed";
              in = in || a >= 0.01;
            }
            if (in) {
              first = dt;
              break;
            }
          }
        }
        if (first < 1e299) {
          ++f.go_entered;
          if (first >= horizon) {
            f.go_min_slack = std::min(f.go_min_slack, first - horizon);
          } else {
            ++f.go_violations;
            if (f.examples.size() < 10) {
              char buf[200];
              std::snprintf(buf, sizeof(buf),
                            "t=%.1f s lane %lld: go (conflict arrival %.2f s, ego clears in %.2f s) but a true road "
                            "user is in the conflict area [%.1f, %.1f] after %.2f s",
                            1e-9 * static_cast<double>(stamp - t0), static_cast<long long>(lane.lane),
                            lane.conflict_arrival, lane.ego_clear_time, lane.conflict_s_begin, lane.conflict_s_end,
                            first);
              f.examples.push_back(buf);
            }
          }
        }
      }
      if (lane.conflict_evaluated) {
        ++f.decisions;
        f.go += lane.go ? 1 : 0;
        const double m = lane.conflict_arrival < 0.0 ? 1e9 : lane.decision_margin;
        f.margin_sum += std::min(m, 60.0);
        f.margin_min = std::min(f.margin_min, m);
        // Without the temporal reasoning: the per-frame worst case (nothing unseen: as far as the horizon, 60 s).
        const double w = (lane.worst_case_arrival < 0.0 ? 60.0 : lane.worst_case_arrival) - lane.ego_clear_time;
        f.go_without += w >= 0.5 ? 1 : 0;  // the characterizer's default arrival_min_margin
        f.margin_without_sum += std::min(w, 60.0);
        f.margin_without_min = std::min(f.margin_without_min, w);
      }
    }
    ++f.frames;
    // The truth's cells by (lane, index) with their stations, and the true footprints of this stamp.
    std::map<int64_t, const ilg::LaneGridLane*> truth_lanes;
    if (auto t = truth.find(stamp); t != truth.end()) {
      for (const auto& l : t->second->lanes) truth_lanes[l.lane] = &l;
    }
    static const std::vector<Footprint> kNone;
    const std::vector<Footprint>* here = &kNone;
    if (auto o = footprints.find(stamp); o != footprints.end()) {
      here = &o->second;
    } else {
      ADD_FAILURE() << c.scenario << ": no true objects at stamp " << stamp;
    }
    for (const auto& lane : grid->lanes) {
      for (const auto& cell : lane.cells) {
        const bool hidden = cell.state == ilg::LaneGridCell::HIDDEN, unknown = cell.state == ilg::LaneGridCell::UNKNOWN;
        f.hidden += hidden ? 1 : 0;
        f.unknown += unknown ? 1 : 0;
        if (!cell.provably_empty) continue;
        EXPECT_TRUE(hidden || unknown) << c.scenario << ": provably empty is for Hidden or Unknown cells only";
        f.hidden_proven += hidden ? 1 : 0;
        f.unknown_proven += unknown ? 1 : 0;
        char where[160];
        std::snprintf(where, sizeof(where), "t=%.1f s lane %lld cell %u [%.1f, %.1f]",
                      1e-9 * static_cast<double>(stamp - out.begin()->first), static_cast<long long>(lane.lane),
                      cell.index, cell.s_begin, cell.s_end);
        if (auto tl = truth_lanes.find(lane.lane); tl != truth_lanes.end()) {
          for (const auto& tc : tl->second->cells) {
            if (std::abs(tc.s_begin - cell.s_begin) > 1e-6 || std::abs(tc.s_end - cell.s_end) > 1e-6) continue;
            ++f.matched;
            if (tc.state == ilg::LaneGridCell::OCCUPIED) {
              ++f.truth_violations;
              if (f.examples.size() < 10) f.examples.push_back(std::string(where) + ": truth OCCUPIED");
            }
          }
        }
        if (cell.polygon.size() < 3) continue;
        std::vector<std::pair<double, double>> ring;
        for (const auto& p : cell.polygon) ring.emplace_back(p.x, p.y);
        const Geos::Geom poly = geos.polygon(ring);
        for (const Footprint& fp : *here) {
          const double a = geos.overlapArea(poly.get(), fp.poly.get());
          EXPECT_FALSE(std::isnan(a)) << c.scenario << ": GEOS failed on " << where;
          if (a >= 0.01) {
            ++f.object_violations;
            if (f.examples.size() < 10) {
              f.examples.push_back(std::string(where) + ": true road user " + std::to_string(fp.id) + " covers " +
                                   std::to_string(a) + " m^2");
            }
          }
        }
      }
    }
  }
  return f;
}

}  // namespace

TEST(HiddenSpaceProof, NoProvablyEmptyCellHoldsARoadUser) {
  std::vector<Case> cases = {
      {"t_intersection", "builtin:t_intersection", "1004,1031,1013"},
      {"t_intersection_building", "builtin:t_intersection", "1004,1031,1013"},
      {"beyond_horizon", "builtin:t_intersection", "1004,1031,1013"},
      {"left_turn_bus", "builtin:t_intersection", "1021,1034,1006"},
      {"overtaking_moving", "builtin:overtaking", "2012,2013,2014,2015"},
      {"overtaking_stopped", "builtin:overtaking", "2012,2013,2014,2015"},
      {"roundabout", "builtin:roundabout", "3024,3044,3008,3001,3002,3052,3032"},
      {"bus_overtaking", "builtin:overtaking", "2012,2013,2014,2015"},
      {"truck_parked", "builtin:overtaking", "2012,2013,2014,2015"},
      {"parked_half_off", "builtin:overtaking", "2021,2022,2023"},
      {"highway_lane_change", "builtin:overtaking", "2011,2012,2022,2023,2024"},
      {"ground_slope", "builtin:overtaking", "2012,2013"},
      {"ground_camber_kerbs", "builtin:overtaking", "2011,2012"},
      // Issue 16's own scenarios.
      {"emerging_behind_stopped", "builtin:t_intersection", "1021,1034,1006"},
      {"waiting_behind_truck", "builtin:t_intersection", "1004,1031,1013"},
      {"blocker_drives_away", "builtin:t_intersection", "1004,1031,1013"},
      {"side_lane_entry", "builtin:t_intersection", "1004,1031,1013"},
      {"clear_right_turn", "builtin:t_intersection", "1001,1002,1004,1031,1013"},
  };
  // The real map (its AOI may differ from the truth's in some frames: the footprint check does not need it).
  const std::string karlsruhe = std::string(ILG_SHARED_DATA_DIR) + "/maps/lanelet2_mapping_example_karlsruhe.osm";
  if (fs::exists(karlsruhe)) {
    cases.push_back({"karlsruhe", karlsruhe, "goal:45320"});
  } else {
    std::printf("[ report ] hidden space karlsruhe: skipped, shared data not present: %s\n", karlsruhe.c_str());
  }
  Geos geos;
  std::size_t proven = 0, promised = 0, go = 0, go_entered = 0;
  for (const Case& c : cases) {
    const Figures f = runCase(c, geos);
    std::printf(
        "[ report ] hidden space %s: %zu frames; Hidden cells %zu, proven empty %zu (%.1f %%); Unknown cells %zu, "
        "proven empty %zu (%.1f %%); %zu proven cells matched to truth cells; violations: truth %zu, true road "
        "users %zu\n",
        c.scenario.c_str(), f.frames, f.hidden, f.hidden_proven, f.hidden ? 100.0 * f.hidden_proven / f.hidden : 0.0,
        f.unknown, f.unknown_proven, f.unknown ? 100.0 * f.unknown_proven / f.unknown : 0.0, f.matched,
        f.truth_violations, f.object_violations);
    std::printf(
        "[ report ] earliest arrival %s: %zu cells with an arrival > 0 or never, %zu of them entered later by a true "
        "road user (least slack %.2f s), %zu overlaps computed, violations %zu\n",
        c.scenario.c_str(), f.promised, f.entered, f.entered ? f.min_slack : 0.0, f.arrival_checks,
        f.arrival_violations);
    if (f.decisions > 0) {
      std::printf(
          "[ report ] go / no-go %s: %zu lane-frames; with the temporal reasoning go %zu, margin mean %.2f s min %.2f "
          "s; without (per-frame worst case) go %zu, margin mean %.2f s min %.2f s\n",
          c.scenario.c_str(), f.decisions, f.go, f.margin_sum / f.decisions, f.margin_min, f.go_without,
          f.margin_without_sum / f.decisions, f.margin_without_min);
      std::printf(
          "[ report ] go checked %s: %zu go lane-frames, %zu of them with a true road user in the conflict area "
          "later (least slack %.2f s after the conflict arrival), wrong go %zu\n",
          c.scenario.c_str(), f.go, f.go_entered, f.go_entered ? f.go_min_slack : 0.0, f.go_violations);
    }
    EXPECT_EQ(f.go_violations, 0u) << c.scenario;
    go += f.go;
    go_entered += f.go_entered;
    EXPECT_EQ(f.truth_violations, 0u) << c.scenario;
    EXPECT_EQ(f.object_violations, 0u) << c.scenario;
    EXPECT_EQ(f.arrival_violations, 0u) << c.scenario;
    for (const auto& e : f.examples) ADD_FAILURE() << c.scenario << ": " << e;
    proven += f.hidden_proven + f.unknown_proven;
    promised += f.entered;
  }
  // Not vacuous: the scenarios do prove cells empty.
  EXPECT_GT(proven, 0u);
  EXPECT_GT(promised, 0u) << "the arrival check bites: true road users do enter cells that had an arrival > 0";
  // A go / no-go that never says go is useless: clear_right_turn is made for go near the junction.
  EXPECT_GT(go, 0u) << "no scenario said go";
  EXPECT_GT(go_entered, 0u) << "the go check bites: a true road user does reach a go's conflict area later";
}
