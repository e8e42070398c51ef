// Lane map benchmarks: Lanelet2 load + lane-graph build of the Karlsruhe map (371 lanelets), one route query.
// Targets (issue "Foundation"): load + graph < 200 ms, a route < 1 ms.

#include <fstream>
#include <sstream>
#include <string>

#include <benchmark/benchmark.h>

#include "interaction_lane_grid/core/lane_map.hpp"
#include "interaction_lane_grid/core/map_source.hpp"
#include "interaction_lane_grid/core/routing.hpp"

namespace core = interaction_lane_grid::core;

namespace {

std::string karlsruhe() { return std::string(ILG_SHARED_DATA_DIR) + "/maps/lanelet2_mapping_example_karlsruhe.osm"; }

bool present(benchmark::State& state, const std::string& path) {
  if (std::ifstream(path).good()) return true;
  state.SkipWithError(("shared data not present: " + path).c_str());
  return false;
}

void BM_LoadAndBuildGraph_Karlsruhe(benchmark::State& state) {
  const std::string path = karlsruhe();
  if (!present(state, path)) return;
  std::size_t lanes = 0;
  for (auto _ : state) {
    core::LaneMap m = core::loadLaneMap(path);  // file read + XML parse + projection + lanes + graph
    lanes = m.size();
    benchmark::DoNotOptimize(m);
  }
  state.counters["lanes"] = static_cast<double>(lanes);
}
BENCHMARK(BM_LoadAndBuildGraph_Karlsruhe)->Unit(benchmark::kMillisecond);

void BM_Route_Karlsruhe(benchmark::State& state) {
  const std::string path = karlsruhe();
  if (!present(state, path)) return;
  const core::LaneMap m = core::loadLaneMap(path);
  // The longest route among a fixed sample of start/goal pairs: a worst-ish case for Dijkstra on this map.
  core::LaneId best_from = 0, best_to = 0;
  double best = -1.0;
  for (std::size_t i = 0; i < m.size(); i += 5) {
    for (std::size_t j = 0; j < m.size(); j += 5) {
      const auto r = core::planRoute(m, m.lanes()[i].id, m.lanes()[j].id);
      if (r && r->length > best) {
        best = r->length;
        best_from = m.lanes()[i].id;
        best_to = m.lanes()[j].id;
      }
    }
  }
  for (auto _ : state) {
    auto r = core::planRoute(m, best_from, best_to);
    benchmark::DoNotOptimize(r);
  }
  state.counters["route_m"] = best;
}
BENCHMARK(BM_Route_Karlsruhe)->Unit(benchmark::kMicrosecond);

void BM_LoadAndBuildGraph_TIntersection(benchmark::State& state) {
  for (auto _ : state) {
    core::LaneMap m = core::loadMapSource("builtin:t_intersection");
    benchmark::DoNotOptimize(m);
  }
}
BENCHMARK(BM_LoadAndBuildGraph_TIntersection)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
