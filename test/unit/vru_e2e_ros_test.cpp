// End to end with pedestrians and cyclists (issue 17): the urban-crossing scenarios (builtin map) and the vm03 ones
// (shared data, skipped without it) simulated, run through the pipeline's stages by offline_lane_grid (the same
// stages as the nodelets: pipeline_equivalence*.test), and judged against the simulator's truth: by class, as the
// other scenarios (docs/ground_truth.md), and by the rule for vulnerable road users (docs/vru.md): every VRU
// in view is Occupied in its cells and none is missed over more than one scan after its track is confirmed.
//
// A VRU in view (defined by the truth alone, not by the stack): the truth's ideal observer knows it (at least
// 0.5 m of the part of its outline facing the sensor is hit by an unshadowed beam within range: for a 0.6 m person
// that is most of its visible side) and it covers AOI cells (the truth's cells Occupied by it). Its cells: those
// truth cells. Fully Occupied: the stack's cell of the same lane overlapping each of them most (stations) is
// Occupied. Confirmed: from the first scan where the stack publishes a track (the tracker publishes confirmed tracks
// only) whose centre is within 1.5 m of the VRU's.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>

#include "interaction_lane_grid/LaneGrid.h"
#include "interaction_lane_grid/TrackedObjectArray.h"
#include "interaction_lane_grid/core/sim/scenario.hpp"
#include "interaction_lane_grid/eval/lane_grid_compare.hpp"

namespace fs = std::filesystem;
namespace ilg = interaction_lane_grid;

namespace {

template <class M>
using ByStamp = std::map<uint64_t, typename M::ConstPtr>;

struct Run {
  ByStamp<ilg::LaneGrid> truth, out;
  ByStamp<ilg::TrackedObjectArray> truth_objects, objects;
};

template <class M>
ByStamp<M> read(const fs::path& bag, const std::string& topic) {
  ByStamp<M> into;
  rosbag::Bag b(bag.string());
  for (const auto& m : rosbag::View(b, rosbag::TopicQuery(topic))) {
    auto g = m.instantiate<M>();
    if (g) into[g->header.stamp.toNSec()] = g;
  }
  return into;
}

/// Simulates the scenario and runs offline_lane_grid over it with the scenario's own route.
Run simulateAndRun(const std::string& name, const ilg::core::Scenario& s) {
  Run r;
  const fs::path dir = fs::temp_directory_path() / ("ilg_vru_e2e_" + std::to_string(::getpid()) + "_" + name);
  fs::create_directories(dir);
  const std::string yaml = std::string(ILG_SOURCE_DIR) + "/scenarios/" + name + ".yaml";
  const std::string sim =
      std::string(ILG_TOOL_DIR) + "/simulate_scenario - " + yaml + " " + (dir / "in.bag").string() + " > /dev/null";
  EXPECT_EQ(std::system(sim.c_str()), 0) << sim;
  std::string route;
  for (auto id : s.ego.route) route += (route.empty() ? "" : ",") + std::to_string(id);
  const std::string off = std::string(ILG_TOOL_DIR) + "/offline_lane_grid " + (dir / "in.bag").string() + " " +
                          (dir / "out.bag").string() + " --map " + s.map_source + " --route " + route + " > /dev/null";
  EXPECT_EQ(std::system(off.c_str()), 0) << off;
  if (!fs::exists(dir / "out.bag")) return r;
  r.truth = read<ilg::LaneGrid>(dir / "in.bag", "/ground_truth/lane_grid");
  r.truth_objects = read<ilg::TrackedObjectArray>(dir / "in.bag", "/ground_truth/objects");
  r.out = read<ilg::LaneGrid>(dir / "out.bag", "/lane_grid");
  r.objects = read<ilg::TrackedObjectArray>(dir / "out.bag", "/objects");
  fs::remove_all(dir);
  return r;
}

bool vulnerable(uint8_t cls) {
  return cls == ilg::TrackedObject::CLASS_PEDESTRIAN || cls == ilg::TrackedObject::CLASS_TWO_WHEELER;
}

/// One VRU over the run.
struct VruRecord {
  int32_t id = 0;
  uint8_t cls = 0;
  int in_view = 0;                  ///< scans in view
  int in_view_full = 0;             ///< ... with every cell Occupied
  int64_t confirmed = -1;           ///< scan index of confirmation, -1 never
  int after = 0;                    ///< scans in view from confirmation
  int after_full = 0;               ///< ... with every cell Occupied
  int longest_miss = 0;             ///< longest run of consecutive in-view scans after confirmation with a cell missed
  std::vector<std::string> misses;  ///< what was missed, scan by scan (after confirmation)
};

struct VruFigures {
  std::map<int32_t, VruRecord> users;
  int scans_in_view = 0;  ///< scans with at least one VRU in view after its confirmation
  int scans_full = 0;     ///< ... with every such VRU fully Occupied
  int longestMiss() const {
    int m = 0;
    for (const auto& [id, u] : users) m = std::max(m, u.longest_miss);
    return m;
  }
  double share() const { return scans_in_view > 0 ? static_cast<double>(scans_full) / scans_in_view : 0.0; }
};

const ilg::LaneGridCell* bestMatch(const ilg::LaneGridLane& lane, const ilg::LaneGridCell& t) {
  const ilg::LaneGridCell* best = nullptr;
  double best_overlap = 0.5 * (t.s_end - t.s_begin);  // at least half of the truth cell
  for (const auto& c : lane.cells) {
    const double o = std::min(c.s_end, t.s_end) - std::max(c.s_begin, t.s_begin);
    if (o >= best_overlap) {
      best_overlap = o;
      best = &c;
    }
  }
  return best;
}

VruFigures vruFigures(const Run& r) {
  VruFigures f;
  std::map<int32_t, int> run;  // current miss run per VRU
  int64_t scan = -1;
  for (const auto& [stamp, truth] : r.truth) {
    ++scan;
    auto out = r.out.find(stamp);
    auto to = r.truth_objects.find(stamp);
    if (to == r.truth_objects.end()) continue;
    std::map<int32_t, const ilg::TrackedObject*> vrus;
    for (const auto& o : to->second->objects)
      if (vulnerable(o.classification)) vrus[o.id] = &o;
    // Its cells: the truth's cells Occupied by it.
    std::map<int32_t, std::vector<std::pair<const ilg::LaneGridLane*, const ilg::LaneGridCell*>>> cells;
    for (const auto& l : truth->lanes)
      for (const auto& c : l.cells)
        if (c.state == ilg::LaneGridCell::OCCUPIED && vrus.count(c.occupying_object))
          cells[c.occupying_object].emplace_back(&l, &c);
    auto tracks = r.objects.find(stamp);
    bool any = false, all = true;
    for (const auto& [id, cs] : cells) {
      VruRecord& u = f.users[id];
      u.id = id;
      u.cls = vrus[id]->classification;
      const auto& p = vrus[id]->pose.position;
      double nearest = 1e9;
      const ilg::TrackedObject* track = nullptr;
      if (tracks != r.objects.end())
        for (const auto& t : tracks->second->objects) {
          const double d = std::hypot(t.pose.position.x - p.x, t.pose.position.y - p.y);
          if (d < nearest) {
            nearest = d;
            track = &t;
          }
        }
      if (u.confirmed < 0 && nearest < 1.5) u.confirmed = scan;
      std::ostringstream miss;
      int missed = 0;
      for (const auto& [tl, tc] : cs) {
        const ilg::LaneGridLane* ol = nullptr;
        if (out != r.out.end())
          for (const auto& l : out->second->lanes)
            if (l.lane == tl->lane) ol = &l;
        const ilg::LaneGridCell* oc = ol != nullptr ? bestMatch(*ol, *tc) : nullptr;
        if (oc != nullptr && oc->state == ilg::LaneGridCell::OCCUPIED) continue;
        ++missed;
        char buf[256];
        std::snprintf(buf, sizeof(buf),
                      " lane %lld cell %u [%.1f, %.1f] truth occ %.2f: ", static_cast<long long>(tl->lane), tc->index,
                      tc->s_begin, tc->s_end, tc->occupied_fraction);
        miss << buf;
        if (ol == nullptr) {
          miss << "lane absent";
        } else if (oc == nullptr) {
          miss << "no cell";
        } else {
          std::snprintf(buf, sizeof(buf), "state %d base %d occ %.2f free %.2f hid %.2f unk %.2f obj %d", oc->state,
                        oc->base_state, oc->occupied_fraction, oc->free_fraction, oc->hidden_fraction,
                        oc->unknown_fraction, oc->occupying_object);
          miss << buf;
        }
      }
      ++u.in_view;
      const bool full = missed == 0;
      u.in_view_full += full ? 1 : 0;
      if (u.confirmed < 0) continue;
      any = true;
      all = all && full;
      ++u.after;
      u.after_full += full ? 1 : 0;
      run[id] = full ? 0 : run[id] + 1;
      u.longest_miss = std::max(u.longest_miss, run[id]);
      if (!full) {
        char head[200];
        if (track != nullptr) {
          std::snprintf(head, sizeof(head),
                        "scan %lld: %d of %zu cells missed; nearest track %.2f m (id %d class %d "
                        "%.2f x %.2f m)",
                        static_cast<long long>(scan), missed, cs.size(), nearest, track->id, track->classification,
                        track->dimensions.x, track->dimensions.y);
        } else {
          std::snprintf(head, sizeof(head), "scan %lld: %d of %zu cells missed; no track", static_cast<long long>(scan),
                        missed, cs.size());
        }
        u.misses.push_back(std::string(head) + miss.str());
      }
    }
    // A VRU that left view resets its miss run (the rule counts consecutive scans in view).
    for (auto& [id, n] : run)
      if (!cells.count(id)) n = 0;
    if (any) {
      ++f.scans_in_view;
      f.scans_full += all ? 1 : 0;
    }
  }
  return f;
}

struct Expect {
  ilg::eval::ClassBounds bounds;
  std::set<int32_t> vrus_in_view;  ///< these must be in view (after confirmation) in some scans
  int min_scans_in_view = 1;       ///< scans with a confirmed VRU in view: the rule is not judged over nothing
  /// The longest miss after confirmation allowed (the issue: 1 scan); a scenario that misses it states why.
  int max_miss = 1;
  /// Worst-case arrival (docs/vru.md): the VRU lane whose per-lane worst_case_arrival is judged against the hidden
  /// VRU's true arrival on the ego's path (0: not judged), and that VRU's id.
  int64_t arrival_lane = 0;
  int32_t arrival_vru = 0;
};

/// The worst-case arrival on @p lane against the true arrival of VRU @p id on the ego's path (the first scan where
/// the truth has it on a cell of a Keeping lane): never later (sound), and its value while the VRU is unseen.
void judgeArrival(const std::string& name, const Run& r, int64_t lane, int32_t id) {
  uint64_t arrive = 0;
  for (const auto& [stamp, truth] : r.truth) {
    for (const auto& l : truth->lanes) {
      if (l.type != 0 || l.order != 1) continue;  // AoiLane.KEEPING
      for (const auto& c : l.cells)
        if (c.state == ilg::LaneGridCell::OCCUPIED && c.occupying_object == id) arrive = stamp;
      if (arrive != 0) break;
    }
    if (arrive != 0) break;
  }
  ASSERT_NE(arrive, 0u) << name << ": VRU " << id << " never reaches the ego's path";
  double lo = 1e9, hi = -1.0;
  int judged = 0;
  for (const auto& [stamp, grid] : r.out) {
    if (stamp >= arrive) break;
    // Only while the truth does not know it (it is hidden): then the worst case is all there is.
    bool known = false;
    auto t = r.truth.find(stamp);
    if (t != r.truth.end())
      for (const auto& l : t->second->lanes)
        for (const auto& c : l.cells) known = known || c.occupying_object == id;
    if (known) continue;
    for (const auto& l : grid->lanes) {
      if (l.lane != lane || l.worst_case_arrival < 0.0) continue;
      const double left = 1e-9 * static_cast<double>(arrive - stamp);
      EXPECT_LE(l.worst_case_arrival, left + 1e-6)
          << name << ": lane " << lane << " at " << 1e-9 * static_cast<double>(stamp - r.out.begin()->first)
          << " s says a pedestrian arrives in " << l.worst_case_arrival << " s at the earliest; VRU " << id
          << " does in " << left << " s";
      lo = std::min(lo, l.worst_case_arrival);
      hi = std::max(hi, l.worst_case_arrival);
      ++judged;
    }
  }
  std::printf(
      "[ report ] %s: worst-case arrival on lane %lld while VRU %d is hidden: %.2f..%.2f s over %d scans "
      "(it reaches the path at %.1f s)\n",
      name.c_str(), static_cast<long long>(lane), id, lo, hi, judged,
      1e-9 * static_cast<double>(arrive - r.truth.begin()->first));
  EXPECT_GT(judged, 0) << name << ": no worst-case arrival on lane " << lane << " while VRU " << id << " is hidden";
}

/// Runs the scenario, judges it by class and by the VRU rule; prints the figures (docs/vru.md).
void judge(const std::string& name, const Expect& e) {
  const ilg::core::Scenario s = ilg::core::loadScenario(std::string(ILG_SOURCE_DIR) + "/scenarios/" + name + ".yaml");
  const Run r = simulateAndRun(name, s);
  ASSERT_FALSE(r.out.empty()) << name << ": no LaneGrid";
  EXPECT_EQ(r.out.size(), r.truth.size()) << "one LaneGrid per scan";
  ilg::eval::GridAgreement total;
  for (const auto& [stamp, t] : r.truth) {
    auto it = r.out.find(stamp);
    if (it != r.out.end()) total.add(ilg::eval::compare(*it->second, *t));
  }
  std::printf("[ report ] %s: %zu frames, %llu cells, agreement %.4f\n%s%s", name.c_str(), r.out.size(),
              static_cast<unsigned long long>(total.compared), total.rate(), total.table().c_str(),
              total.classes().c_str());
  const uint64_t t0 = r.truth.empty() ? 0 : r.truth.begin()->first;
  for (const std::string& v : total.violations(e.bounds, t0)) ADD_FAILURE() << name << ": " << v;

  const VruFigures f = vruFigures(r);
  std::printf("[ report ] %s VRUs: id class in-view full confirmed-at after full-after longest-miss\n", name.c_str());
  for (const auto& [id, u] : f.users) {
    std::printf("[ report ]   %d %s %d %d %lld %d %d %d\n", id, u.cls == 4 ? "pedestrian" : "two-wheeler", u.in_view,
                u.in_view_full, static_cast<long long>(u.confirmed), u.after, u.after_full, u.longest_miss);
    for (const std::string& m : u.misses) std::printf("[ miss ] %s id %d %s\n", name.c_str(), id, m.c_str());
  }
  int vru_scans = 0, vru_full = 0;
  for (const auto& [id, u] : f.users) vru_scans += u.after, vru_full += u.after_full;
  std::printf(
      "[ report ] %s: %d of %d scans with every confirmed VRU in view fully Occupied (%.1f %%; %d of %d "
      "VRU-scans), longest miss %d scans\n",
      name.c_str(), f.scans_full, f.scans_in_view, 100.0 * f.share(), vru_full, vru_scans, f.longestMiss());
  for (int32_t id : e.vrus_in_view) {
    auto it = f.users.find(id);
    EXPECT_TRUE(it != f.users.end() && it->second.after > 0) << name << ": VRU " << id << " never in view confirmed";
  }
  EXPECT_GE(f.scans_in_view, e.min_scans_in_view) << name;
  if (e.arrival_lane != 0) judgeArrival(name, r, e.arrival_lane, e.arrival_vru);
  for (const auto& [id, u] : f.users) {
    EXPECT_LE(u.longest_miss, e.max_miss)
        << name << ": VRU " << id << " missed in " << u.longest_miss
        << " consecutive scans after its track was confirmed (scan " << u.confirmed << ")";
  }
}

ilg::eval::ClassBounds bounds(double agreement, double max_unsafe, std::array<double, 6> recall,
                              std::array<double, 6> precision) {
  ilg::eval::ClassBounds b;
  b.agreement = agreement;
  b.max_unsafe_fraction = max_unsafe;
  b.recall = recall;
  b.precision = precision;
  return b;
}

bool sharedMapPresent(const std::string& name) {
  const ilg::core::Scenario s = ilg::core::loadScenario(std::string(ILG_SOURCE_DIR) + "/scenarios/" + name + ".yaml");
  return fs::exists(s.map_source);
}

}  // namespace

// Bounds: the figures measured on branch vru_e2e (2026-12-18; offline, deterministic) less a margin (agreement about
// 1.5 points, recall / precision 2-4 points, unsafe about twice); order free, occupied, protected, safety, hidden,
// unknown; -1 not judged (classes under 50 cells are not judged anyway). docs/vru.md has the figures and causes. The
// VRU rule (max_miss 1) failed on every vm03 scenario before VRU footprints were grown by their position uncertainty
// (longest misses 41, 2 and 3 scans); the urban van scenario had a longest miss of 1 already.
TEST(VruEndToEnd, PedestrianFromBehindAParkedVanOntoTheCrosswalk) {
  // Measured: agreement 97.92 %, unsafe 1.145 % (240 truth-Hidden cells called Free: not investigated); recall 98.2
  // 99.0 - - 87.5 99.9; precision 97.7 85.5 - - 92.9 100 (Occupied precision was 97.9 % before the VRU footprint
  // was grown by its position uncertainty: the cells beside a person, on the safe side). VRUs: 98 of 98 scans
  // fully Occupied, longest miss 0. Worst-case arrival on the hidden ramp 4042: 0.50 s (1.5 m at 3 m/s); before
  // the pedestrians' own speed it was the crosswalk lanelet's 30 km/h limit (0.18 s).
  // Session 8, against the sweep observer (the truth's default since then) and the stack's FOV along the sweep:
  // agreement 96.26 %, unsafe 2.666 % (561 cells: 529 truth-Hidden called Free, e.g. lane 4001 at 106-113 m at
  // t = 6.4-6.7 s); recall 97.8 98.2 - - 76.9 99.6; precision 94.6 84.4 - - 92.3 99.9. The truth's Hidden grew (2295
  // cells) though the ego is nearly stopped, where the two observers should differ little: **a defect of the truth or
  // the stack, not analysed; the bounds below were re-measured to it (agreement 0.965 -> 0.95, unsafe 0.02 -> 0.03,
  // free precision 0.96 -> 0.93, hidden recall 0.85 -> 0.74) and must be tightened again once it is found.**
  // Session 9 (branch truth): it was the truth's. GEOS's union of the sweep sectors lost visible ground (cells
  // Hidden behind the stopped ego); the truth now sums disjoint sector pieces (docs/ground_truth.md "Pieces, not a
  // union"). Measured: agreement 98.26 %, unsafe 0.114 % (24 cells); recall 96.8 98.2 - - 98.8 100; precision 99.8
  // 84.4 - - 87.9 99.9. The four bounds above are back (unsafe tighter: 0.005). Free recall 0.97 -> 0.95 and
  // hidden precision 0.90 -> 0.86 are the STACK's change b50ec2d (the speckle closing no longer fills a cell behind
  // an obstacle of its bin): 254 truth-Free cells it calls Hidden (the safe side; mostly cells whose free share is
  // 0.9-0.99 in the truth and 0.8-0.9 in the stack, lanes 4001/4002 at t = 6-9 s), the same against the stamp
  // observer (259 cells, free recall 96.8 %, hidden precision 87.7 %); the stack of 3a5ec78 on the same bag: free
  // recall 97.9 %, hidden precision 92.3 %, but unsafe 0.865 %. Why the stack's shadows are wider: a bin is shadowed
  // behind any obstacle return in it, so a shadow's edges are rounded outward to the 0.2 deg bins (0.26 m at 75 m,
  // e.g. lane 4003 at x = 40-49 m at t = 8 s: hidden share 0.17 in the stack, 0.05-0.10 in the truth); the closing
  // used to shave that rounding off, and the narrow shadows with it. Session 9 merged (with the tracker's cross-range
  // noise, azimuth_sigma): agreement 98.18 %, unsafe 0.081 % (17 cells); Occupied precision 84.4 -> 81.5 % (bound
  // 0.82 -> 0.80): 86 truth-Free cells Occupied, all beside the two pedestrians (49 and 37, before 37 and 33), whose
  // footprints grow by their position uncertainty, which now grows with range across the line of sight (the safe
  // side, as the footprint growth above).
  // Session 10 (branch seen15: the seen part of a box, van priors; occ15's rule that a road user on no AOI lane fills
  // the unseen cells under it landed on top): agreement 98.18 %, unsafe 0.081 %; recall 96.6 98.7 - - 99.0 100;
  // precision 99.8 81.2 - - 87.8 99.9. The van is a 6.0 x 2.0 m van track now (it was a 10.0 x 2.5 m truck box, and
  // 10.0 x 2.8 m with the pedestrian joined to it as a truck's far end), and fills no cell the truth does not call
  // Occupied: with occ15's rule alone 318 truth-Hidden cells were. The 88 false Occupied cells are all the two
  // pedestrians' (79 of them footprint fills over cells the grid saw entirely free: their boxes grown by two sigma of
  // position, docs/vru.md; 9 with some occupied evidence); the 0.84 Occupied precision of before the cross-range noise
  // is not back (it is not the van's). Bounds kept.
  judge("urban_crossing_van_crosswalk",
        {bounds(0.965, 0.005, {0.95, 0.95, -1, -1, 0.85, 0.98}, {0.96, 0.80, -1, -1, 0.86, 0.98}),
         {1, 2},
         20,
         1,
         4042,
         1});
}

TEST(VruEndToEnd, PeopleShoulderToShoulderOnTheCrosswalk) {
  // A pair and a group of three walking 0.5 m apart (centres): one cluster each on the grid (and the fine split),
  // parted between their heads (Clusterer, docs/vru.md). Before that (main at d7bdd1d) the rule was missed: longest
  // miss 2 (the trio a car track 2 m off the people), 91 of 98 scans fully Occupied. Measured (branch vru2):
  // agreement 97.71 %, unsafe 0.808 % (148 truth-Hidden cells called Free, as in the van scenario: not analysed);
  // recall 97.2 99.4 - - 88.1 99.7; precision 98.4 82.3 - - 84.3 100. VRUs: 96 of 98 scans fully Occupied
  // (322 of 324 VRU-scans), longest miss 1.
  // Session 9 (branch truth, the sweep observer's union fixed, docs/ground_truth.md "Pieces, not a union"; main's
  // b50ec2d stack): agreement 97.90 %, unsafe 0.238 % (50 cells; 391 before, most of them the truth's Hidden behind
  // the stopped ego).
  judge("urban_crossing_pairs_crosswalk",
        {bounds(0.96, 0.016, {0.95, 0.96, -1, -1, 0.85, 0.97}, {0.96, 0.79, -1, -1, 0.81, 0.98}),
         {1, 2, 3, 4, 5},
         20,
         1});
}

TEST(VruEndToEnd, RightHookAcrossTheCycleLane) {
  // Measured (branch vru2): agreement 95.32 %, unsafe 0.071 %; recall 95.3 98.4 - 35.8(53) 93.5 98.4; precision
  // 99.9 74.6 - 70.4(27) 36.9 97.7; the first frame's AOI has the north ramp -4043 in the stack only (its VRU
  // horizon from the ego's speed estimate at the start). VRUs: 79 of 82 scans fully Occupied, longest miss 1 (edge
  // slivers, 0.02-0.08 of a cell). On branch vru_e2e the rule was missed here (69 of 82, longest miss 2: the
  // cyclist seen side-on beside the ego read as a car's end face, its track born again); main after session 7's
  // motion compensation already had 1, and the clusterer now classes side-on two-wheelers by their height profile
  // (VruClustering.SideOnAndEndOnCyclistsAndCarEndFacesOfTheirLength). Cyclist 2 stays outside the AOI's
  // cycle-lane reach.
  ilg::eval::ClassBounds b = bounds(0.935, 0.004, {0.93, 0.91, -1, 0.25, 0.86, 0.96}, {0.98, 0.63, -1, -1, 0.32, 0.95});
  b.max_lane_mismatch_frames = 1;
  judge("urban_crossing_right_hook", {b, {1}, 20, 1});
}

TEST(VruEndToEnd, Vm03GroupCrossingAtTheSignalisedIntersection) {
  if (!sharedMapPresent("vm03_crosswalk_group"))
    GTEST_SKIP() << "the shared vm03 map (../shared/data/maps/autoware_core_vm03_right_hand_intersection.osm) is "
                    "absent: scenario not run";
  // Measured: agreement 94.72 %. VRUs: 97 of 98 scans with all seven fully Occupied (603 of 604 VRU-scans), longest
  // miss 1. Before the footprint growth: 56 of 98 (545 of 604), longest miss 41 (person 5: slivers of 0.02-0.06 of
  // cells of the vehicle lanes 2263 / 2269 beside the crosswalk under its footprint's edge, its track 0.15-0.2 m off).
  judge("vm03_crosswalk_group", {bounds(0.93, -1, {-1, -1, -1, -1, -1, -1}, {-1, -1, -1, -1, -1, -1}), {}, 20, 1});
}

TEST(VruEndToEnd, Vm03PedestrianFromBehindAVanAndRightHook) {
  if (!sharedMapPresent("vm03_van_crosswalk"))
    GTEST_SKIP() << "the shared vm03 map (../shared/data/maps/autoware_core_vm03_right_hand_intersection.osm) is "
                    "absent: scenarios not run";
  // Measured: agreement 98.10 %, unsafe 0.447 %; recall 99.1 43.6 - - 60.6 100; precision 99.5 44.5 - - 45.8 99.6.
  // VRUs: 53 of 53 scans fully Occupied, longest miss 0 (before the footprint growth: 44 of 53, longest 2).
  judge("vm03_van_crosswalk",
        {bounds(0.965, 0.01, {0.975, 0.38, -1, -1, 0.57, 0.98}, {0.98, 0.41, -1, -1, 0.42, 0.98}), {1}, 10, 1});
  // VRUs: 110 of 110 VRU-scans fully Occupied, longest miss 0 (before: 85 of 110, longest 3, the pedestrian on 2291).
  judge("vm03_right_hook", {bounds(0.98, -1, {-1, -1, -1, -1, -1, -1}, {-1, -1, -1, -1, -1, -1}), {2}, 10, 1});
}
