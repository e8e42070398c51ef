// Grid characterizer benchmark (target: 2,000 cells on the default 0.2 m grid with 20 objects, <= 1 ms median).

#include <cmath>
#include <limits>
#include <vector>

#include <benchmark/benchmark.h>
#include <Eigen/Geometry>

#include "interaction_lane_grid/core/aoi/area_of_interest.hpp"
#include "interaction_lane_grid/core/case_study/case_study_maps.hpp"
#include "interaction_lane_grid/core/case_study/map_source.hpp"
#include "interaction_lane_grid/core/grid/lane_grid.hpp"
#include "interaction_lane_grid/core/map/routing.hpp"
#include "support/visibility_grid.hpp"

namespace core = interaction_lane_grid::core;

namespace {

struct Scene {
  core::LaneMap map;
  core::AreaOfInterest aoi;
  interaction_lane_grid::test_support::VisibilityGrid visibility;
  std::vector<core::TrackedObject> objects;
};

// The default free-space grid (200 m x 200 m at 0.2 m) centred on the ego, made by exact 2D visibility around
// the scene's cars (so it has the spatial structure of a real one), a 100 m field of view, and 20 cars on the
// AOI's lanes, half of them moving.
void fillScene(Scene& sc, const core::Point2& ego) {
  std::vector<const core::AoiLane*> lanes;
  for (const auto& l : sc.aoi.lanes)
    if (!l.cells.empty()) lanes.push_back(&l);
  for (int i = 0; i < 20; ++i) {
    const core::AoiLane& l = *lanes[static_cast<std::size_t>(i) % lanes.size()];
    const core::Lane& lane = sc.map.lane(l.lane);
    const double s = l.s_begin + (l.s_end - l.s_begin) * (0.1 + 0.8 * ((i * 7) % 20) / 20.0);
    core::TrackedObject ob;
    ob.id = i + 1;
    const double yaw = lane.centerline.headingAt(s);
    ob.box = core::OrientedBox2{lane.centerline.pointAt(s), yaw, 4.5, 1.8};
    ob.velocity = (i % 2 ? 12.0 : 0.0) * Eigen::Vector2d(std::cos(yaw), std::sin(yaw));
    ob.moving = i % 2 == 1;  // the characterizer reads the flag, as the tracker sets it
    sc.objects.push_back(ob);
  }
  std::vector<core::OrientedBox2> boxes;
  for (const auto& o : sc.objects) boxes.push_back(o.box);
  sc.visibility = interaction_lane_grid::test_support::visibilityGrid(ego, 100.0, boxes, 100.0, 0.2, 720);
}

void run(benchmark::State& state, Scene& sc) {
  core::LaneGridCharacterizer ch;
  std::size_t cells = 0;
  for (auto _ : state) {
    core::LaneGridResult r = ch.characterize(sc.map, sc.aoi, sc.visibility.view, sc.visibility.fov, sc.objects);
    cells = r.cellCount();
    benchmark::DoNotOptimize(r);
  }
  state.counters["cells"] = static_cast<double>(cells);
  state.counters["objects"] = static_cast<double>(sc.objects.size());
}

// The map turned by `angle` [rad] about the origin (the grid stays axis-aligned): lanes at an angle to the grid cost
// more than axis-aligned ones, since their cell edges cross more grid rows and columns.
core::LaneMap rotatedMap(const core::LaneMap& m, double angle) {
  const Eigen::Rotation2Dd rot(angle);
  auto turn = [&](const core::Polyline& line) {
    std::vector<core::Point2> pts;
    for (const auto& p : line.points()) pts.push_back(rot * p);
    return core::Polyline(std::move(pts));
  };
  std::vector<core::Lane> lanes;
  std::vector<core::LaneRelations> relations;
  for (const core::Lane& l : m.lanes()) {
    core::LaneBound left = l.left, right = l.right;
    left.line = turn(l.left.line);
    right.line = turn(l.right.line);
    core::Lane t = core::makeLane(l.id, left, right);
    t.lanelet_id = l.lanelet_id;
    t.speed_limit_mps = l.speed_limit_mps;
    lanes.push_back(std::move(t));
    relations.push_back(m.relations(l.id));
  }
  return core::LaneMap(std::move(lanes), std::move(relations), m.report());
}

// The figure: 2,000 cells. Three lanes over 200 m around the ego in 0.3 m cells (all inside the grid), the
// road along the grid's x axis (argument 0) or at 30 degrees to it (argument 30).
void overtakingScene(double angle, Scene& sc) {
  namespace o = core::case_study::overtaking;
  sc.map = rotatedMap(core::loadMapSource("builtin:overtaking"), angle);
  const core::Point2 ego = Eigen::Rotation2Dd(angle) * core::Point2(150.0, 0.0);
  const auto m = sc.map.matchPose(ego, angle);
  const core::Route route = *core::planRoute(sc.map, m->lane, o::kMiddleLane[4], {}, m->s);
  core::AoiParams p;
  p.horizon = 100.0;
  p.behind = 95.0;
  p.lane_change_rear = 95.0;
  p.cell_length = 0.3;
  sc.aoi = core::computeAreaOfInterest(sc.map, route, ego, angle, 10.0, p);
  fillScene(sc, ego);
}

void BM_Characterize2000Cells20Objects(benchmark::State& state) {
  Scene sc;
  overtakingScene(static_cast<double>(state.range(0)) * M_PI / 180.0, sc);
  run(state, sc);
}
BENCHMARK(BM_Characterize2000Cells20Objects)->Arg(0)->Arg(30)->Unit(benchmark::kMillisecond);

// The paper's T-intersection with the default AOI (100 m horizon, 1 m cells).
void BM_CharacterizeTIntersectionDefaults(benchmark::State& state) {
  namespace t = core::case_study::t_intersection;
  Scene sc;
  sc.map = core::loadMapSource("builtin:t_intersection");
  const core::Point2 ego(3.5, -22.0);
  const auto m = sc.map.matchPose(ego, M_PI / 2);
  const core::Route route = *core::planRoute(sc.map, m->lane, t::kEastboundEast, {}, m->s);
  sc.aoi = core::computeAreaOfInterest(sc.map, route, ego, M_PI / 2, 0.0);
  fillScene(sc, ego);
  run(state, sc);
}
BENCHMARK(BM_CharacterizeTIntersectionDefaults)->Unit(benchmark::kMillisecond);

// Issue 16's figure: what the temporal state (the hidden-space tracker) and the earliest arrivals (tracked road
// users, go / no-go per conflict) add per frame: the 2,000-cell, 20-object scene at 0 deg, stamped frames 100 ms
// apart, with track_hidden_space off (argument 0) or on (1). Target: on - off <= 0.3 ms.
void BM_Temporal2000Cells20Objects(benchmark::State& state) {
  Scene sc;
  overtakingScene(0.0, sc);
  core::CharacterizerParams cp;
  cp.track_hidden_space = state.range(0) != 0;
  core::LaneGridCharacterizer ch(cp);
  int64_t stamp = 0;
  std::size_t cells = 0, open = 0;
  for (auto _ : state) {
    stamp += 100'000'000;  // 10 Hz
    core::LaneGridResult r = ch.characterize(sc.map, sc.aoi, sc.visibility.view, sc.visibility.fov, sc.objects, stamp);
    cells = r.cellCount();
    open = 0;
    for (const auto& l : r.lanes)
      for (const auto& c : l.cells) open += c.earliest_arrival > 0.0 ? 1 : 0;
    benchmark::DoNotOptimize(r);
  }
  state.counters["cells"] = static_cast<double>(cells);
  state.counters["objects"] = static_cast<double>(sc.objects.size());
  state.counters["cells_arrival_gt_0"] = static_cast<double>(open);
}
BENCHMARK(BM_Temporal2000Cells20Objects)->ArgName("track")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// The tracked road users' arrivals and the go / no-go alone, at their worst: in the scene above every lane is open to
// unseen road users (arrival 0 everywhere, so the tracked prediction has nothing to do); here every cell starts at
// +infinity, so all 20 objects are predicted over all 2,000 cells each frame (the reset of the 2,000 arrivals is
// timed with them).
void BM_TrackedArrivals2000Cells20ObjectsWorst(benchmark::State& state) {
  Scene sc;
  overtakingScene(0.0, sc);
  core::LaneGridCharacterizer ch;
  core::LaneGridResult r = ch.characterize(sc.map, sc.aoi, sc.visibility.view, sc.visibility.fov, sc.objects, 0);
  const core::ArrivalParams params;
  const std::vector<core::SealedStretch> stream = core::egoStream(sc.aoi);  // the decision view's reach too
  std::size_t finite = 0;
  for (auto _ : state) {
    for (auto& l : r.lanes)
      for (auto& c : l.cells) c.earliest_arrival = c.decision_arrival = std::numeric_limits<double>::infinity();
    core::trackedArrivals(sc.map, sc.objects, params, 13.9, r, stream);
    core::decideConflicts(sc.map, sc.aoi, params, r);
    benchmark::DoNotOptimize(r);
  }
  for (const auto& l : r.lanes)
    for (const auto& c : l.cells) finite += std::isfinite(c.earliest_arrival) ? 1 : 0;
  state.counters["cells"] = static_cast<double>(r.cellCount());
  state.counters["objects_used"] = static_cast<double>(r.objects.size());
  state.counters["cells_reached"] = static_cast<double>(finite);
}
BENCHMARK(BM_TrackedArrivals2000Cells20ObjectsWorst)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
