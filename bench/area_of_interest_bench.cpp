// Per-update cost of the area of interest (lanes, ranges and 1 m cells, 100 m horizon) along fixed routes: through
// the Karlsruhe roundabout and its big intersection, and along the 4+4-lane highway. Each iteration is one update
// at the next ego pose along the route (poses every 2 m), so the timing averages over the whole drive.

#include <benchmark/benchmark.h>

#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "interaction_lane_grid/core/aoi/area_of_interest.hpp"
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

/// Loads a map once per file and plans the route; the poses sample the route lanes' centerlines every 2 m.
const Scenario& scenario(const std::string& file, core::LaneId from, core::LaneId to) {
  static std::map<std::string, Scenario> cache;
  const std::string key = file + ":" + std::to_string(from) + ":" + std::to_string(to);
  auto it = cache.find(key);
  if (it != cache.end()) return it->second;
  Scenario& sc = cache[key];
  const std::string path = dataDir() + "/maps/" + file;
  if (!std::filesystem::exists(path)) {
    sc.error = "map " + path + " not found (shared data folder absent)";
    return sc;
  }
  try {
    sc.map = std::make_unique<core::LaneMap>(core::loadLaneMap(path));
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

void aoiAlongRoute(benchmark::State& state, const std::string& file, core::LaneId from, core::LaneId to) {
  const Scenario& sc = scenario(file, from, to);
  if (!sc.error.empty()) {
    state.SkipWithError(sc.error.c_str());
    return;
  }
  core::AoiParams params;  // 100 m horizon, 1 m cells
  std::size_t k = 0, cells = 0, lanes = 0;
  for (auto _ : state) {
    const Pose& p = sc.poses[k++ % sc.poses.size()];
    core::AreaOfInterest aoi = core::computeAreaOfInterest(*sc.map, sc.route, p.xy, p.yaw, 10.0, params);
    cells += aoi.cellCount();
    lanes += aoi.lanes.size();
    benchmark::DoNotOptimize(aoi);
  }
  const double n = static_cast<double>(std::max<std::size_t>(1, k));
  state.counters["cells"] = static_cast<double>(cells) / n;
  state.counters["lanes"] = static_cast<double>(lanes) / n;
  state.counters["poses"] = static_cast<double>(sc.poses.size());
}

const char* const kKarlsruhe = "lanelet2_mapping_example_karlsruhe.osm";
const char* const kHighway = "ss2v2_four_track_highway_lanelet2_map.osm";

// Karlsruhe roundabout: from the north arm into the ring, merging with the circulating traffic, out to the west.
BENCHMARK_CAPTURE(aoiAlongRoute, karlsruhe_roundabout, kKarlsruhe, 3372255899520750209LL, 7697222576222483732LL)
    ->Unit(benchmark::kMicrosecond)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true);
// Karlsruhe big intersection: west approach (lane change right) straight through, about 30 crossing lanes.
BENCHMARK_CAPTURE(aoiAlongRoute, karlsruhe_intersection, kKarlsruhe, 44966LL, 45112LL)
    ->Unit(benchmark::kMicrosecond)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true);
// 4+4-lane highway, second lane: three lane-changing neighbours (one of them secondary), 200 m.
BENCHMARK_CAPTURE(aoiAlongRoute, highway_4_lanes, kHighway, 196LL, 3002172LL)
    ->Unit(benchmark::kMicrosecond)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true);

}  // namespace

BENCHMARK_MAIN();
