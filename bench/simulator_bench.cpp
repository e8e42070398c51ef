// Scenario simulator: the T-intersection scenario (paper fig. 4) stretched to 30 s, i.e. 300 VLP-32C scans, each
// with its world, sweep poses and truth. Reports the total and the per-scan median.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <string>
#include <vector>

#include "interaction_lane_grid/core/case_study/map_source.hpp"
#include "interaction_lane_grid/core/sim/scenario.hpp"
#include "interaction_lane_grid/core/sim/simulator.hpp"

namespace ilg = interaction_lane_grid::core;

namespace {

// Used when the benchmark is built without the repository path (the shipped file is preferred): the same scene.
const char* kTIntersectionYaml = R"(
name: t_intersection_bench
map: builtin:t_intersection
duration: 30.0
seed: 4
ego:
  route: [1004, 1031, 1013]
  start_station: 3.0
  speed: {profile: braking, v0: 2.0, deceleration: 0.4, start_time: 2.0}
actors:
  - {id: 1, type: car, lanes: [1032, 1023], start_station: 7.0, speed: {profile: stopped}}
  - {id: 2, type: car, lanes: [1032, 1023], start_station: 12.5, speed: {profile: stopped}}
  - {id: 3, type: car, lanes: [1011, 1012, 1013], start_station: 78.0,
     speed: {profile: braking, v0: 8.33, deceleration: 2.0, start_time: 4.8}}
)";

ilg::Scenario thirtySecondTIntersection() {
  ilg::Scenario s;
#ifdef ILG_SOURCE_DIR
  const std::string file = std::string(ILG_SOURCE_DIR) + "/scenarios/t_intersection.yaml";
  if (std::filesystem::exists(file)) {
    s = ilg::loadScenario(file);
    s.duration_s = 30.0;
    return s;
  }
#endif
  return ilg::parseScenario(kTIntersectionYaml, ".", "t_intersection_bench");
}

void BM_TIntersection30s(benchmark::State& state) {
  const ilg::Scenario scenario = thirtySecondTIntersection();
  const ilg::LaneMap map = ilg::loadMapSource(scenario.map_source);
  std::vector<double> per_scan_ms;
  std::size_t points = 0;
  std::int64_t scans = 0;
  for (auto _ : state) {
    const ilg::Simulator sim(scenario, map);
    scans = sim.scanCount();
    ilg::Frame frame;
    per_scan_ms.clear();
    points = 0;
    for (std::int64_t k = 0; k < scans; ++k) {
      const auto t0 = std::chrono::steady_clock::now();
      sim.frame(k, &frame);
      per_scan_ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
      points += frame.points.size();
      benchmark::DoNotOptimize(frame.points.data());
    }
  }
  std::sort(per_scan_ms.begin(), per_scan_ms.end());
  state.counters["scans"] = static_cast<double>(scans);
  const double scan_count = static_cast<double>(std::max<std::int64_t>(1, scans));
  state.counters["points_per_scan"] = static_cast<double>(points) / scan_count;
  if (!per_scan_ms.empty()) {
    state.counters["scan_median_ms"] = per_scan_ms[per_scan_ms.size() / 2];
    state.counters["scan_max_ms"] = per_scan_ms.back();
  }
}

/// One scan alone (frame k of the 30 s run, cycling k), for a steady per-scan figure.
void BM_TIntersectionOneScan(benchmark::State& state) {
  const ilg::Scenario scenario = thirtySecondTIntersection();
  const ilg::LaneMap map = ilg::loadMapSource(scenario.map_source);
  const ilg::Simulator sim(scenario, map);
  ilg::Frame frame;
  std::int64_t k = 0;
  for (auto _ : state) {
    sim.frame(k, &frame);
    benchmark::DoNotOptimize(frame.points.data());
    k = (k + 37) % sim.scanCount();
  }
  state.counters["points"] = static_cast<double>(frame.points.size());
}

}  // namespace

BENCHMARK(BM_TIntersection30s)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_TIntersectionOneScan)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
