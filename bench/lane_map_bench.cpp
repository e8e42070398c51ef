// Lane map benchmarks: Lanelet2 load + lane-graph build of the Karlsruhe map (371 lanelets), one route query.
// Targets: load + graph of Karlsruhe < 50 ms (issue 13), a route < 1 ms; a grid of 2,000 lanelets builds in time
// proportional to its size (the graph uses a spatial index, not all pairs: issue 18).

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>

#include <benchmark/benchmark.h>

#include "interaction_lane_grid/core/map/lane_map.hpp"
#include "interaction_lane_grid/core/case_study/map_source.hpp"
#include "interaction_lane_grid/core/map/routing.hpp"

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

// N lanelets in a grid of parallel 3 m x 20 m lanes with their own ways (no shared geometry): all pairs would be
// N^2 / 2 overlap tests; the spatial index tests only neighbours.
std::string gridMap(int n) {
  std::ostringstream o;
  o << "<osm>";
  int64_t node = 1, way = 1000000;
  auto line = [&](double x0, double y, double x1) {
    o << "<node id=\"" << node << "\" lat=\"0\" lon=\"0\"><tag k=\"local_x\" v=\"" << x0
      << "\"/><tag k=\"local_y\" v=\"" << y << "\"/></node>";
    o << "<node id=\"" << node + 1 << "\" lat=\"0\" lon=\"0\"><tag k=\"local_x\" v=\"" << x1
      << "\"/><tag k=\"local_y\" v=\"" << y << "\"/></node>";
    o << "<way id=\"" << way << "\"><nd ref=\"" << node << "\"/><nd ref=\"" << node + 1 << "\"/></way>";
    node += 2;
    return way++;
  };
  const int cols = 40;
  for (int i = 0; i < n; ++i) {
    const double x = 25.0 * (i % cols), y = 4.0 * (i / cols);
    const int64_t l = line(x, y + 1.5, x + 20.0), r = line(x, y - 1.5, x + 20.0);
    o << "<relation id=\"" << i + 1 << "\"><member type=\"way\" ref=\"" << l << "\" role=\"left\"/><member "
      << "type=\"way\" ref=\"" << r << "\" role=\"right\"/><tag k=\"type\" v=\"lanelet\"/></relation>";
  }
  o << "</osm>";
  return o.str();
}

void BM_LoadAndBuildGraph_Grid(benchmark::State& state) {
  const std::string xml = gridMap(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    core::LaneMap m = core::loadLaneMapFromString(xml);
    benchmark::DoNotOptimize(m);
  }
  state.SetComplexityN(state.range(0));
}
BENCHMARK(BM_LoadAndBuildGraph_Grid)->Arg(500)->Arg(2000)->Unit(benchmark::kMillisecond)->Complexity();

// One projection onto a straight centerline of N points at 0.5 m (the graph projects every vertex of an overlap onto
// both lanes' centerlines: a 40 km overlap is 8,000 projections onto 80,000 points). Chunks of segments are skipped
// by their bounding boxes, so the cost grows far slower than N (a plain scan was linear: ~1.3e9 segment tests for
// that overlap). test/unit/lane_map_long_overlap_test.cpp checks the result on such a map.
void BM_ProjectOntoLongCenterline(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  std::vector<core::Point2> pts;
  pts.reserve(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) pts.emplace_back(0.5 * i, 0.0);
  const core::Polyline line(pts);
  double x = 0.0;
  for (auto _ : state) {
    x = std::fmod(x + 7919.0, 0.5 * n);
    benchmark::DoNotOptimize(line.project(core::Point2(x, 1.7)));
  }
  state.SetComplexityN(n);
}
BENCHMARK(BM_ProjectOntoLongCenterline)->Arg(1000)->Arg(10000)->Arg(80000)->Unit(benchmark::kMicrosecond)->Complexity();

}  // namespace

BENCHMARK_MAIN();
