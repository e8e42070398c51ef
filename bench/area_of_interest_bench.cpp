// Per-update cost of the area of interest (lanes, ranges and 1 m cells, 100 m horizon) along fixed routes: through
// the Karlsruhe roundabout and its big intersection, and along the 4+4-lane highway. Each iteration is one update
// at the next ego pose along the route (poses every 2 m), so the timing averages over the whole drive.
// VRU lanes (issue 17): the same along routes over crosswalks (vm03, kashiwanoha) and the generated urban crossing,
// with the VRU lanes (default) and without them (`vru: false`), to show what they cost.

#include <benchmark/benchmark.h>

#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <tuple>
#include <vector>

#include "interaction_lane_grid/core/aoi/area_of_interest.hpp"
#include "interaction_lane_grid/core/case_study/case_study_maps.hpp"
#include "interaction_lane_grid/core/common/errors.hpp"
#include "interaction_lane_grid/core/map/lane_map.hpp"
#include "interaction_lane_grid/core/map/routing.hpp"

namespace core = interaction_lane_grid::core;

namespace {

std::string dataDir() {
#ifdef ILG_SHARED_DATA_DIR
  return ILG_SHARED_DATA_DIR;
#else
  return "/work/shared/data";
#endif
}

struct Pose {
  core::Point2 xy;
  double yaw;
};

struct Scenario {
  std::string error;  // non-empty: the benchmark is skipped with this message
  std::unique_ptr<core::LaneMap> map;
  core::Route route;
  std::vector<Pose> poses;
};

/// The route over the most crosswalks of a map: from a predecessor of the vehicle lane most VRU lanes conflict
/// with, to the end of its straightest-by-order successor chain (three lanes on). 0, 0 when no lane has any.
std::pair<core::LaneId, core::LaneId> crosswalkRoute(const core::LaneMap& map) {
  const core::Lane* best = nullptr;
  for (const core::Lane& l : map.lanes()) {
    if (l.vehicle && (best == nullptr || map.vruConflicts(l.id).size() > map.vruConflicts(best->id).size())) best = &l;
  }
  if (best == nullptr || map.vruConflicts(best->id).empty()) return {0, 0};
  const auto& preds = map.relations(best->id).predecessors;
  core::LaneId to = best->id;
  for (int k = 0; k < 3 && !map.relations(to).successors.empty(); ++k) to = map.relations(to).successors.front();
  return {preds.empty() ? best->id : preds.front(), to};
}

/// Loads a map once per file and plans the route (from == to == 0: crosswalkRoute); the poses sample the route
/// lanes' centerlines every 2 m. `file` "builtin:urban_crossing" is the generated map, from the demo to its goal.
const Scenario& scenario(const std::string& file, core::LaneId from, core::LaneId to) {
  static std::map<std::string, Scenario> cache;
  const std::string key = file + ":" + std::to_string(from) + ":" + std::to_string(to);
  auto it = cache.find(key);
  if (it != cache.end()) return it->second;
  Scenario& sc = cache[key];
  const bool builtin = file == "builtin:urban_crossing";
  const std::string path = dataDir() + "/maps/" + file;
  if (!builtin && !std::filesystem::exists(path)) {
    sc.error = "map " + path + " not found (shared data folder absent)";
    return sc;
  }
  try {
    if (builtin) {
      sc.map = std::make_unique<core::LaneMap>(
          core::loadLaneMapFromString(core::caseStudyMapXml(core::CaseStudy::UrbanCrossing)));
      const core::CaseStudyDemo demo = core::caseStudyDemo(core::CaseStudy::UrbanCrossing);
      from = demo.start_lanelet_id;
      to = demo.goal_lanelet_id;
    } else {
      sc.map = std::make_unique<core::LaneMap>(core::loadLaneMap(path));
    }
    if (from == 0 && to == 0) std::tie(from, to) = crosswalkRoute(*sc.map);
    core::RouteFailure why;
    const auto route = core::planRoute(*sc.map, from, to, {}, 0.0, &why);
    if (!route) {
      sc.error = "no route: " + why.reason;
      return sc;
    }
    sc.route = *route;
  } catch (const core::Error& e) {
    sc.error = e.what();
    return sc;
  }
  for (const core::RouteStep& step : sc.route.steps) {
    const core::Lane& l = sc.map->lane(step.lane);
    for (double s = 0.5; s < l.length(); s += 2.0) {
      sc.poses.push_back({l.centerline.pointAt(s), l.centerline.headingAt(s)});
    }
  }
  if (sc.poses.empty()) sc.error = "route without poses";
  return sc;
}

void aoiAlong(benchmark::State& state, const std::string& file, core::LaneId from, core::LaneId to, bool vru) {
  const Scenario& sc = scenario(file, from, to);
  if (!sc.error.empty()) {
    state.SkipWithError(sc.error.c_str());
    return;
  }
  core::AoiParams params;  // 100 m horizon, 1 m cells
  params.vru = vru;
  std::size_t k = 0, cells = 0, lanes = 0, vru_lanes = 0;
  for (auto _ : state) {
    const Pose& p = sc.poses[k++ % sc.poses.size()];
    core::AreaOfInterest aoi = core::computeAreaOfInterest(*sc.map, sc.route, p.xy, p.yaw, 10.0, params);
    cells += aoi.cellCount();
    lanes += aoi.lanes.size();
    for (const core::AoiLane& l : aoi.lanes) vru_lanes += (l.participants & core::kParticipantVehicle) ? 0 : 1;
    benchmark::DoNotOptimize(aoi);
  }
  const double n = static_cast<double>(std::max<std::size_t>(1, k));
  state.counters["cells"] = static_cast<double>(cells) / n;
  state.counters["lanes"] = static_cast<double>(lanes) / n;
  state.counters["vru_lanes"] = static_cast<double>(vru_lanes) / n;
  state.counters["poses"] = static_cast<double>(sc.poses.size());
}

void aoiAlongRoute(benchmark::State& state, const std::string& file, core::LaneId from, core::LaneId to) {
  aoiAlong(state, file, from, to, true);
}

// Routes over crosswalks (from == to == 0: crosswalkRoute), with and without the VRU lanes.
void aoiVru(benchmark::State& state, const std::string& file, bool vru) { aoiAlong(state, file, 0, 0, vru); }

const char* const kKarlsruhe = "lanelet2_mapping_example_karlsruhe.osm";
const char* const kHighway = "ss2v2_four_track_highway_lanelet2_map.osm";
const char* const kVm03 = "autoware_core_vm03_right_hand_intersection.osm";
const char* const kKashiwanoha = "kashiwanoha_lanelet2_map.osm";
const char* const kUrbanCrossing = "builtin:urban_crossing";

// Karlsruhe mini roundabout (the map's one ring of lanes, 45308..45336, 40 m around): the karlsruhe scenario's
// route, in at 45334, merging with the circulating traffic, out at 45320. (The north-arm route this case had,
// 3372255899520750209 -> 7697222576222483732, has no route since the graph follows Lanelet2: that ring is open.)
BENCHMARK_CAPTURE(aoiAlongRoute, karlsruhe_roundabout, kKarlsruhe, -45370LL, 45320LL)
    ->Unit(benchmark::kMicrosecond)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true);
// Karlsruhe big intersection: west approach (lane change right) straight through, about 30 crossing lanes.
// (Goal 45164, the exit lane straight ahead: 45112 is no longer reachable from 44966 in the Lanelet2 graph.)
BENCHMARK_CAPTURE(aoiAlongRoute, karlsruhe_intersection, kKarlsruhe, 44966LL, 45164LL)
    ->Unit(benchmark::kMicrosecond)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true);
// 4+4-lane highway, second lane: three lane-changing neighbours (one of them secondary), 200 m.
BENCHMARK_CAPTURE(aoiAlongRoute, highway_4_lanes, kHighway, 196LL, 3002172LL)
    ->Unit(benchmark::kMicrosecond)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true);

// VRU lanes (issue 17): vm03's signalised intersection (crosswalks, cycle lanes), kashiwanoha (crosswalks), Karlsruhe
// (the lane most VRU lanes cross: crosswalks, cycle lanes, shared paths), the
// generated urban crossing (crosswalk, right turn across a cycle lane); each with and without the VRU lanes.
BENCHMARK_CAPTURE(aoiVru, vm03_crosswalks, kVm03, true)
    ->Unit(benchmark::kMicrosecond)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true);
BENCHMARK_CAPTURE(aoiVru, vm03_crosswalks_no_vru, kVm03, false)
    ->Unit(benchmark::kMicrosecond)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true);
BENCHMARK_CAPTURE(aoiVru, kashiwanoha_crosswalks, kKashiwanoha, true)
    ->Unit(benchmark::kMicrosecond)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true);
BENCHMARK_CAPTURE(aoiVru, kashiwanoha_crosswalks_no_vru, kKashiwanoha, false)
    ->Unit(benchmark::kMicrosecond)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true);
BENCHMARK_CAPTURE(aoiVru, karlsruhe_crosswalks, kKarlsruhe, true)
    ->Unit(benchmark::kMicrosecond)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true);
BENCHMARK_CAPTURE(aoiVru, karlsruhe_crosswalks_no_vru, kKarlsruhe, false)
    ->Unit(benchmark::kMicrosecond)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true);
BENCHMARK_CAPTURE(aoiVru, urban_crossing, kUrbanCrossing, true)
    ->Unit(benchmark::kMicrosecond)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true);
BENCHMARK_CAPTURE(aoiVru, urban_crossing_no_vru, kUrbanCrossing, false)
    ->Unit(benchmark::kMicrosecond)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true);

}  // namespace

BENCHMARK_MAIN();
