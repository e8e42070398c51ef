// The characterizer on the case the issue claims (issue 20): cells of the default 1 m length on lanes at 0, 30 and 45
// degrees to the grid and on curved (ring) lanes, fed by the occupancy grid and field of view that the free-space
// stage makes from a simulated VLP-32C scan of the same scene (not a clean raster), with 20 cars on the lanes, half
// of them moving. Target: 2,000 cells at 30 degrees <= 0.6 ms median; the cost should be linear in cells
// (BM_FrontEndCellsAt30Deg from 200 to 8,000 cells, Google Benchmark's complexity fit).
// Only characterize() is timed; the scan and the free space are made once per scene.

#include <cmath>
#include <random>
#include <vector>

#include <benchmark/benchmark.h>
#include <Eigen/Geometry>

#include "interaction_lane_grid/core/aoi/area_of_interest.hpp"
#include "interaction_lane_grid/core/grid/lane_grid.hpp"
#include "interaction_lane_grid/core/map/lane_map.hpp"
#include "interaction_lane_grid/core/perception/free_space.hpp"
#include "interaction_lane_grid/core/sim/lidar_model.hpp"
#include "interaction_lane_grid/core/sim/lidar_world.hpp"

namespace core = interaction_lane_grid::core;

namespace {

constexpr double kLaneWidth = 3.5;   // [m]
constexpr double kCellLength = 1.0;  // the paper's and the default [m]

struct Scene {
  core::LaneMap map;
  core::AreaOfInterest aoi;
  std::vector<core::TrackedObject> objects;
  core::LocalOccupancyGrid grid;
  core::Ring2 fov;
  core::GridView view() const {
    core::GridView v;
    v.data = grid.cells.data();
    v.width = static_cast<int>(grid.width);
    v.height = static_cast<int>(grid.height);
    v.resolution = grid.resolution_m;
    v.origin = core::Point2(grid.origin_x_m, grid.origin_y_m);
    return v;
  }
};

core::LaneBound bound(std::vector<core::Point2> pts) {
  core::LaneBound b;
  b.type = "line_thin";
  b.subtype = "dashed";
  b.line = core::Polyline(std::move(pts));
  return b;
}

// One lane from its centre line sampled as `centre(t)`, t in [0, 1], with the normal pointing left.
template <typename Centre>
core::Lane laneAlong(core::LaneId id, Centre centre, int samples) {
  std::vector<core::Point2> left, right;
  for (int i = 0; i <= samples; ++i) {
    const double t = static_cast<double>(i) / samples;
    const double dt = 1e-4;
    const core::Point2 p = centre(t);
    const core::Point2 d = (centre(std::min(1.0, t + dt)) - centre(std::max(0.0, t - dt))).normalized();
    const core::Point2 n(-d.y(), d.x());
    left.push_back(p + 0.5 * kLaneWidth * n);
    right.push_back(p - 0.5 * kLaneWidth * n);
  }
  core::Lane l = core::makeLane(id, bound(left), bound(right));
  l.speed_limit_mps = 13.9;
  return l;
}

// Every lane of the map in the AOI, cut into 1 m cells: the first a path lane, the others crossing lanes whose
// interaction point is their downstream end (so the per-lane summaries are computed too).
void buildAoi(Scene& sc, double offset = 0.0) {
  for (const core::Lane& lane : sc.map.lanes()) {
    core::AoiLane a;
    a.lane = lane.id;
    a.order = 1;
    a.type = lane.id == 1 ? core::InteractionType::Keeping : core::InteractionType::Crossing;
    a.s_begin = 0.0;
    a.s_end = lane.length();
    a.interaction.lane = lane.id;
    a.interaction.s = lane.length();
    a.interaction.other = 1;
    a.interaction.distance = 20.0;
    a.distance_slope = a.type == core::InteractionType::Keeping ? 1 : -1;
    a.distance_ref_s = a.type == core::InteractionType::Keeping ? 0.5 * lane.length() : lane.length();
    a.distance_ref = a.type == core::InteractionType::Keeping ? 0.0 : 20.0;
    for (double s = 0.0; s + 1e-6 < lane.length(); s += kCellLength) {
      core::AoiCell c;
      c.lane = lane.id;
      c.index = a.cells.size();
      c.s_begin = s == 0.0 ? 0.0 : s - offset;
      c.s_end = std::min(lane.length(), s + kCellLength - offset);
      c.polygon = lane.slicePolygon(c.s_begin, c.s_end);
      c.center = lane.centerline.pointAt(0.5 * (c.s_begin + c.s_end));
      c.distance = a.distanceAt(0.5 * (c.s_begin + c.s_end));
      a.cells.push_back(std::move(c));
    }
    sc.aoi.lanes.push_back(std::move(a));
  }
}

// 20 cars on the lanes (every other one moving along its lane), facades beyond the outer lanes, one VLP-32C scan
// from the ego at the origin, and the free space of it.
void scanScene(Scene& sc, const std::vector<core::Ring2>& facades) {
  core::LidarWorld world;
  const auto& lanes = sc.map.lanes();
  for (int i = 0; i < 20; ++i) {
    const core::Lane& lane = lanes[static_cast<std::size_t>(1 + i) % lanes.size()];
    const double s = lane.length() * (0.05 + 0.9 * ((i * 7) % 20) / 20.0);
    const core::Point2 p = lane.centerline.pointAt(s);
    if (p.norm() < 6.0) continue;  // not on the ego
    const double yaw = lane.centerline.headingAt(s);
    const bool moving = i % 2 == 1;
    core::BoxObstacle car;
    car.center_xy = p;
    car.yaw_rad = yaw;
    car.object_id = i + 1;
    if (moving) car.velocity_xy = 10.0 * Eigen::Vector2d(std::cos(yaw), std::sin(yaw));
    world.addBox(car);
    core::TrackedObject ob;
    ob.id = i + 1;
    ob.cls = core::ObjectClass::Car;
    ob.box = core::OrientedBox2{p, yaw, car.length_m, car.width_m};
    ob.height = car.height_m;
    ob.velocity = car.velocity_xy;
    ob.moving = moving;
    sc.objects.push_back(ob);
  }
  for (const core::Ring2& f : facades) {
    for (std::size_t k = 0; k + 1 < f.size(); ++k) {
      world.addPrism(core::PrismObstacle::wall(f[k], f[k + 1], 0.5, 12.0, -1.0));
    }
  }
  const Eigen::Isometry3d sensor = core::LidarMount().sensorInWorld(core::planarPose(0.0, 0.0, 0.0, 0.0));
  std::mt19937_64 rng(42);
  std::vector<core::LidarPoint> points, ground, obstacles;
  core::scan(core::LidarSpec::vlp32c(), sensor, world, rng, points);
  for (const core::LidarPoint& p : points) (p.label == core::PointLabel::kGround ? ground : obstacles).push_back(p);
  core::FreeSpaceEstimator fs{core::FreeSpaceParams()};
  fs.update(core::PointCloudView::of(obstacles.data(), obstacles.size()),
            core::PointCloudView::of(ground.data(), ground.size()), sensor, 0);
  sc.grid = fs.grid();
  sc.fov = fs.fieldOfView();
}

// `n` straight parallel lanes of `length` [m] through the ego, at `angle_deg` to the grid's x axis.
Scene straightLanes(int n, double length, double angle_deg) {
  const double a = angle_deg * M_PI / 180.0;
  const core::Point2 dir(std::cos(a), std::sin(a)), nrm(-std::sin(a), std::cos(a));
  std::vector<core::Lane> lanes;
  for (int k = 0; k < n; ++k) {
    const double offset = (k - (n - 1) / 2.0) * kLaneWidth;
    lanes.push_back(laneAlong(
        k + 1, [&](double t) -> core::Point2 { return (t - 0.5) * length * dir + offset * nrm; },
        static_cast<int>(length / 10.0)));
  }
  std::vector<core::LaneRelations> rel(lanes.size());
  Scene sc{core::LaneMap(std::move(lanes), std::move(rel), core::LoadReport{}), {}, {}, {}, {}};
  buildAoi(sc);
  const double side = (n / 2.0 + 1.5) * kLaneWidth;
  scanScene(sc, {{-0.5 * length * dir + side * nrm, 0.5 * length * dir + side * nrm},
                 {-0.5 * length * dir - side * nrm, 0.5 * length * dir - side * nrm}});
  return sc;
}

// `n` concentric ring lanes around a centre 30 m from the ego (a large roundabout), innermost radius 12 m.
Scene ringLanes(int n) {
  const core::Point2 centre(30.0, 0.0);
  std::vector<core::Lane> lanes;
  for (int k = 0; k < n; ++k) {
    const double r = 12.0 + k * kLaneWidth;
    // Nearly a full circle (a lane may not close on itself), counter-clockwise.
    lanes.push_back(laneAlong(
        k + 1,
        [&](double t) -> core::Point2 { return centre + r * core::Point2(std::cos(6.2 * t), std::sin(6.2 * t)); },
        static_cast<int>(6.2 * r / 2.0)));
  }
  std::vector<core::LaneRelations> rel(lanes.size());
  Scene sc{core::LaneMap(std::move(lanes), std::move(rel), core::LoadReport{}), {}, {}, {}, {}};
  buildAoi(sc);
  const double outer = 12.0 + n * kLaneWidth + 3.0;
  core::Ring2 ring;
  for (int i = 0; i <= 36; ++i)
    ring.push_back(centre + outer * core::Point2(std::cos(i * M_PI / 18), std::sin(i * M_PI / 18)));
  scanScene(sc, {ring});
  return sc;
}

// The cells of the last frame and the time per cell.
void cellCounters(benchmark::State& state, std::size_t cells) {
  state.counters["cells"] = static_cast<double>(cells);
  state.counters["us_per_cell"] = benchmark::Counter(
      static_cast<double>(cells) * 1e-6, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

void run(benchmark::State& state, Scene& sc) {
  core::LaneGridCharacterizer ch;
  const core::GridView view = sc.view();
  std::size_t cells = 0;
  // The AOI stays from scan to scan (as it does while the ego waits or between its updates): the first frames plan
  // the coverage (CoverageBuffers::kPlanAfterFrames), the timed ones use the plans
  // (BM_FrontEnd2000CellsAngleNewCellsEachFrame times the other case).
  for (int k = 0; k <= core::detail::CoverageBuffers::kPlanAfterFrames; ++k) {
    ch.characterize(sc.map, sc.aoi, view, sc.fov, sc.objects);
  }
  for (auto _ : state) {
    core::LaneGridResult r = ch.characterize(sc.map, sc.aoi, view, sc.fov, sc.objects);
    cells = r.cellCount();
    benchmark::DoNotOptimize(r);
  }
  cellCounters(state, cells);
  state.counters["objects"] = static_cast<double>(sc.objects.size());
  state.SetComplexityN(static_cast<int64_t>(cells));
}

// The same with the cells cut elsewhere in every other frame (the ego-anchored cells of path lanes move with the
// ego): nothing planned can be kept (issue 20: the characterizer keeps its coverage plans while the AOI's cells stay).
void BM_FrontEnd2000CellsAngleNewCellsEachFrame(benchmark::State& state) {
  Scene sc = straightLanes(10, 200.0, static_cast<double>(state.range(0)));
  core::AreaOfInterest other = sc.aoi;
  std::swap(sc.aoi, other);
  sc.aoi.lanes.clear();
  buildAoi(sc, 0.5);
  std::swap(sc.aoi, other);
  core::LaneGridCharacterizer ch;
  const core::GridView view = sc.view();
  std::size_t cells = 0, frame = 0;
  for (auto _ : state) {
    core::LaneGridResult r = ch.characterize(sc.map, ++frame % 2 ? other : sc.aoi, view, sc.fov, sc.objects);
    cells = r.cellCount();
    benchmark::DoNotOptimize(r);
  }
  cellCounters(state, cells);
}
BENCHMARK(BM_FrontEnd2000CellsAngleNewCellsEachFrame)->ArgName("deg")->Arg(30)->Unit(benchmark::kMillisecond);

// A moving ego (issue 20): the path lane's cells are cut elsewhere in every frame (they are anchored to the ego)
// while the other lanes' cells stay, and the grid window moves by one grid cell per frame with the free-space
// message's float32 resolution: its origin snaps to multiples of the double step, so a moved window is off the
// lattice of the one before by ~1.5e-8 of a cell per cell moved, and no plan made on one frame's lattice holds on the
// next (CoverageBuffers::kPlanAfterFrames: such frames count as new cells).
void BM_FrontEnd2000CellsAngleMovingEgo(benchmark::State& state) {
  Scene sc = straightLanes(10, 200.0, static_cast<double>(state.range(0)));
  core::AreaOfInterest moved = sc.aoi;
  {
    core::AreaOfInterest keep = sc.aoi;
    sc.aoi.lanes.clear();
    buildAoi(sc, 0.5);
    moved.lanes[0] = sc.aoi.lanes[0];  // the path lane (lane 1), cut half a cell further on
    sc.aoi = keep;
  }
  core::GridView view = sc.view();
  view.resolution = static_cast<double>(static_cast<float>(sc.grid.resolution_m));  // as in the message
  const core::Point2 origin = view.origin;
  core::LaneGridCharacterizer ch;
  std::size_t cells = 0, frame = 0;
  for (auto _ : state) {
    ++frame;
    view.origin = origin + core::Point2((frame % 2) * sc.grid.resolution_m, 0.0);  // one grid cell on, and back
    core::LaneGridResult r = ch.characterize(sc.map, frame % 2 ? moved : sc.aoi, view, sc.fov, sc.objects);
    cells = r.cellCount();
    benchmark::DoNotOptimize(r);
  }
  cellCounters(state, cells);
}
BENCHMARK(BM_FrontEnd2000CellsAngleMovingEgo)->ArgName("deg")->Arg(30)->Unit(benchmark::kMillisecond);

// 2,000 cells: ten 200 m lanes of 1 m cells at 0, 30 and 45 degrees.
void BM_FrontEnd2000CellsAngle(benchmark::State& state) {
  Scene sc = straightLanes(10, 200.0, static_cast<double>(state.range(0)));
  run(state, sc);
}
BENCHMARK(BM_FrontEnd2000CellsAngle)->ArgName("deg")->Arg(0)->Arg(30)->Arg(45)->Unit(benchmark::kMillisecond);

// Curved: about 2,000 cells on nine ring lanes (radii 12 to 40 m).
void BM_FrontEndRingLanes(benchmark::State& state) {
  Scene sc = ringLanes(9);
  run(state, sc);
}
BENCHMARK(BM_FrontEndRingLanes)->Unit(benchmark::kMillisecond);

// Growth: 200 to 8,000 cells at 30 degrees (1 to 40 lanes of 200 m; the outermost reach 70 m to the side, inside
// the 200 m grid).
void BM_FrontEndCellsAt30Deg(benchmark::State& state) {
  Scene sc = straightLanes(static_cast<int>(state.range(0) / 200), 200.0, 30.0);
  run(state, sc);
}
BENCHMARK(BM_FrontEndCellsAt30Deg)
    ->ArgName("cells")
    ->Arg(200)
    ->Arg(1000)
    ->Arg(2000)
    ->Arg(4000)
    ->Arg(8000)
    ->Unit(benchmark::kMillisecond)
    ->Complexity(benchmark::oN);

}  // namespace
BENCHMARK_MAIN();
