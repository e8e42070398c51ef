// City-scale maps (issue 20): the Karlsruhe example tiled N times side by side (ids renumbered, each copy shifted
// by 1.2 times the map's extent, so that the copies do not overlap), ~371 lanelets per copy: 81 copies = 30,051
// lanelets. Measures what a 30,000-lanelet map costs each stage: loading and building the graph, the lane-map
// server's message, a consumer rebuilding the map from it, ego matching and the AOI per scan.
// Needs ../shared/data (skips with a message otherwise).

#include <benchmark/benchmark.h>

#include <pugixml.hpp>

#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <unordered_map>

#include <ros/serialization.h>

#include "interaction_lane_grid/LaneMap.h"
#include "interaction_lane_grid/core/aoi/area_of_interest.hpp"
#include "interaction_lane_grid/core/map/lane_map.hpp"
#include "interaction_lane_grid/core/map/local_map.hpp"
#include "interaction_lane_grid/core/map/route_follower.hpp"
#include "interaction_lane_grid/core/map/routing.hpp"
#include "interaction_lane_grid/ros/lane_map_conversions.hpp"

namespace {

namespace core = interaction_lane_grid::core;

const std::string kKarlsruhe = std::string(ILG_SHARED_DATA_DIR) + "/maps/lanelet2_mapping_example_karlsruhe.osm";

/// The Karlsruhe map tiled `copies` times on a square grid of copies (row by row), as OSM XML.
std::string tiledKarlsruhe(int copies) {
  pugi::xml_document src;
  if (!src.load_file(kKarlsruhe.c_str())) return {};
  const pugi::xml_node osm = src.child("osm");
  std::unordered_map<long long, long long> index;  // original id -> dense index
  double lat_min = 1e9, lat_max = -1e9, lon_min = 1e9, lon_max = -1e9;
  for (const pugi::xml_node& e : osm.children()) {
    if (const pugi::xml_attribute id = e.attribute("id")) index.emplace(id.as_llong(), index.size());
    if (e.attribute("lat")) {
      lat_min = std::min(lat_min, e.attribute("lat").as_double());
      lat_max = std::max(lat_max, e.attribute("lat").as_double());
      lon_min = std::min(lon_min, e.attribute("lon").as_double());
      lon_max = std::max(lon_max, e.attribute("lon").as_double());
    }
  }
  const long long n = static_cast<long long>(index.size()) + 1;
  const double dlat = 1.2 * (lat_max - lat_min), dlon = 1.2 * (lon_max - lon_min);
  int side = 1;
  while (side * side < copies) ++side;
  pugi::xml_document out;
  pugi::xml_node root = out.append_child("osm");
  root.append_attribute("version") = "0.6";
  char buf[32];
  for (int k = 0; k < copies; ++k) {
    const auto renumber = [&](pugi::xml_attribute a) {
      const auto it = index.find(a.as_llong());
      if (it != index.end()) a.set_value(static_cast<long long>(1 + k * n + it->second));
    };
    for (const pugi::xml_node& e : osm.children()) {
      if (e.type() != pugi::node_element || std::string(e.name()) == "bounds") continue;
      pugi::xml_node c = root.append_copy(e);
      renumber(c.attribute("id"));
      if (c.attribute("lat")) {
        std::snprintf(buf, sizeof buf, "%.11f", c.attribute("lat").as_double() + (k / side) * dlat);
        c.attribute("lat").set_value(buf);
        std::snprintf(buf, sizeof buf, "%.11f", c.attribute("lon").as_double() + (k % side) * dlon);
        c.attribute("lon").set_value(buf);
      }
      for (pugi::xml_node child : c.children()) {
        if (pugi::xml_attribute ref = child.attribute("ref")) renumber(ref);
      }
    }
  }
  std::ostringstream s;
  out.save(s, "", pugi::format_raw);
  return s.str();
}

core::LaneMapOptions options() {
  core::LaneMapOptions o;
  o.origin = core::GeoOrigin{49.0, 8.42};  // one frame for every copy (the map has no geoReference)
  return o;
}

bool haveData(benchmark::State& state) {
  if (std::ifstream(kKarlsruhe).good()) return true;
  state.SkipWithError(("shared data absent: " + kKarlsruhe).c_str());
  return false;
}

const core::LaneMap& tiledMap(int copies) {
  static std::map<int, core::LaneMap> maps;
  auto it = maps.find(copies);
  if (it == maps.end()) it = maps.emplace(copies, core::loadLaneMapFromString(tiledKarlsruhe(copies), options())).first;
  return it->second;
}

void setLanelets(benchmark::State& state, const core::LaneMap& map) {
  state.counters["lanes"] = static_cast<double>(map.lanes().size());
}

void BM_Load(benchmark::State& state) {
  if (!haveData(state)) return;
  const std::string xml = tiledKarlsruhe(static_cast<int>(state.range(0)));
  std::size_t lanes = 0;
  for (auto _ : state) {
    const core::LaneMap map = core::loadLaneMapFromString(xml, options());
    lanes = map.lanes().size();
    benchmark::DoNotOptimize(lanes);
  }
  state.counters["lanes"] = static_cast<double>(lanes);
}
BENCHMARK(BM_Load)->Arg(1)->Arg(9)->Arg(81)->Unit(benchmark::kMillisecond)->Iterations(1);

void BM_ToMsg(benchmark::State& state) {
  if (!haveData(state)) return;
  const core::LaneMap& map = tiledMap(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    interaction_lane_grid::LaneMap msg;
    interaction_lane_grid::ros_glue::toMsg(map, msg);
    benchmark::DoNotOptimize(msg.lanes.data());
    state.counters["MB"] = ros::serialization::serializationLength(msg) / 1e6;
  }
  setLanelets(state, map);
}
BENCHMARK(BM_ToMsg)->Arg(1)->Arg(81)->Unit(benchmark::kMillisecond)->Iterations(1);

void BM_FromMsg(benchmark::State& state) {  // what every consumer of /lane_map does once
  if (!haveData(state)) return;
  const core::LaneMap& map = tiledMap(static_cast<int>(state.range(0)));
  interaction_lane_grid::LaneMap msg;
  interaction_lane_grid::ros_glue::toMsg(map, msg);
  for (auto _ : state) {
    const core::LaneMap rebuilt = interaction_lane_grid::ros_glue::fromMsg(msg);
    benchmark::DoNotOptimize(rebuilt.lanes().data());
  }
  setLanelets(state, map);
}
BENCHMARK(BM_FromMsg)->Arg(1)->Arg(81)->Unit(benchmark::kMillisecond)->Iterations(1);

void BM_MapMarkers(benchmark::State& state) {  // the server's latched /lane_map_markers
  if (!haveData(state)) return;
  const core::LaneMap& map = tiledMap(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    const visualization_msgs::MarkerArray markers = interaction_lane_grid::ros_glue::mapMarkers(map, "map", true);
    benchmark::DoNotOptimize(markers.markers.data());
  }
  setLanelets(state, map);
}
BENCHMARK(BM_MapMarkers)->Arg(1)->Arg(81)->Unit(benchmark::kMillisecond)->Iterations(1);

/// A vehicle lane of the first copy with a successor chain, and a route of ~10 lanes from it.
struct Drive {
  core::LaneId start = 0;
  core::Route route;
};
Drive drive(const core::LaneMap& map) {
  for (const core::Lane& l : map.lanes()) {
    if (!l.vehicle || l.length() < 20.0 || map.relations(l.id).successors.empty()) continue;
    core::LaneId goal = l.id;
    for (int i = 0; i < 10; ++i) {
      const auto& next = map.relations(goal).successors;
      if (next.empty()) break;
      goal = next.front();
    }
    if (goal == l.id) continue;
    if (auto r = core::planRoute(map, l.id, goal)) return {l.id, *r};
  }
  return {};
}

void BM_EgoMatchAndAoi(benchmark::State& state) {  // per scan on the lane-map server
  if (!haveData(state)) return;
  const core::LaneMap& map = tiledMap(static_cast<int>(state.range(0)));
  const Drive d = drive(map);
  if (d.start == 0) {
    state.SkipWithError("no drivable route found");
    return;
  }
  const core::Lane& lane = map.lane(d.start);
  const double s = 0.5 * lane.length();
  const core::Point2 ego = lane.centerline.pointAt(s);
  const double yaw = lane.centerline.headingAt(s);
  std::size_t cells = 0;
  for (auto _ : state) {
    const auto match = core::matchEgoLane(map, &d.route, ego, yaw, d.start);
    const core::AreaOfInterest aoi =
        core::computeAreaOfInterest(map, d.route, ego, yaw, 10.0, {}, match ? &*match : nullptr);
    cells = aoi.cellCount();
    benchmark::DoNotOptimize(cells);
  }
  state.counters["cells"] = static_cast<double>(cells);
  setLanelets(state, map);
}
BENCHMARK(BM_EgoMatchAndAoi)->Arg(1)->Arg(81)->Unit(benchmark::kMillisecond);

// A re-cut of lane_map_local (issue 20: what a consumer gets instead of the whole map) around a lane of the first
// copy: the server's cut and message, and the characterizer's rebuild of it. Arg: the window's radius [m].
void BM_LocalMapCut(benchmark::State& state) {
  if (!haveData(state)) return;
  const core::LaneMap& map = tiledMap(81);
  const Drive d = drive(map);
  if (d.start == 0) {
    state.SkipWithError("no drivable route found");
    return;
  }
  const core::Point2 centre = map.lane(d.start).centerline.pointAt(0.5 * map.lane(d.start).length());
  const double radius = static_cast<double>(state.range(0));
  std::size_t lanes = 0;
  double mb = 0.0;
  for (auto _ : state) {
    const core::LaneMap local = core::extractLocalMap(map, centre, radius);
    interaction_lane_grid::LaneMap msg;
    interaction_lane_grid::ros_glue::toMsg(local, msg);
    const core::LaneMap rebuilt = interaction_lane_grid::ros_glue::fromMsg(msg);
    lanes = rebuilt.size();
    mb = ros::serialization::serializationLength(msg) / 1e6;
    benchmark::DoNotOptimize(lanes);
  }
  state.counters["local_lanes"] = static_cast<double>(lanes);
  state.counters["MB"] = mb;
  setLanelets(state, map);
}
BENCHMARK(BM_LocalMapCut)->Arg(500)->Arg(1000)->Arg(2000)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
