// Free space of one VLP-32C scan (57,600 rays) over a street scene: 20 cars, two facades, a branch over the road;
// and over an open field. Each scan is simulated once; the loop times FreeSpaceEstimator::update() alone (points,
// grid, clean-up, both polygons). BM_FreeSpaceWindow/m:100, 200, 400: the same street in windows of that side.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <random>
#include <vector>

#include "interaction_lane_grid/core/perception/free_space.hpp"
#include "interaction_lane_grid/core/sim/lidar_model.hpp"
#include "interaction_lane_grid/core/sim/lidar_world.hpp"

namespace ilg = interaction_lane_grid::core;

namespace {

constexpr double kPi = 3.14159265358979323846;

struct Scene {
  std::vector<ilg::LidarPoint> obstacles, ground;
  Eigen::Isometry3d sensor_in_map = Eigen::Isometry3d::Identity();
};

const Scene& streetScan() {
  static const Scene scene = [] {
    ilg::LidarWorld world;
    std::mt19937_64 layout(2024);
    std::uniform_real_distribution<double> jitter(-1.5, 1.5);
    for (int i = 0; i < 20; ++i) {
      ilg::BoxObstacle car;
      const bool oncoming = i % 2 == 1;
      car.center_xy = {-60.0 + 6.0 * i + jitter(layout), oncoming ? 1.75 : -1.75};
      if (i % 5 == 0) car.center_xy.y() = oncoming ? 4.6 : -4.6;                             // parked
      if (std::abs(car.center_xy.x()) < 5.0 && std::abs(car.center_xy.y()) < 3.0) continue;  // the ego's lane
      world.addBox(car);
    }
    world.addPrism(ilg::PrismObstacle::wall({-100.0, 10.0}, {100.0, 10.0}, 0.5, 15.0, -1.0));
    world.addPrism(ilg::PrismObstacle::wall({-100.0, -10.0}, {30.0, -10.0}, 0.5, 15.0, -1.0));
    ilg::BoxObstacle branch;
    branch.center_xy = {20.0, 0.0};
    branch.z_bottom_m = 3.5;
    branch.height_m = 1.0;
    branch.width_m = 6.0;
    world.addBox(branch);
    Scene s;
    s.sensor_in_map = ilg::LidarMount().sensorInWorld(ilg::planarPose(-2.0, 0.3, 0.0, 0.05));
    std::mt19937_64 rng(7);
    std::vector<ilg::LidarPoint> points;
    ilg::scan(ilg::LidarSpec::vlp32c(), s.sensor_in_map, world, rng, points);
    for (const ilg::LidarPoint& p : points) {
      (p.label == ilg::PointLabel::kGround ? s.ground : s.obstacles).push_back(p);
    }
    return s;
  }();
  return scene;
}

const Scene& openFieldScan() {
  static const Scene scene = [] {
    Scene s;
    s.sensor_in_map = ilg::LidarMount().sensorInWorld(ilg::planarPose(12.3, -4.5, 0.0, 0.7));
    std::mt19937_64 rng(11);
    std::vector<ilg::LidarPoint> points;
    ilg::scan(ilg::LidarSpec::vlp32c(), s.sensor_in_map, ilg::LidarWorld(), rng, points);
    s.ground = points;
    return s;
  }();
  return scene;
}

void runUpdates(benchmark::State& state, const Scene& s, const ilg::FreeSpaceParams& params) {
  ilg::FreeSpaceEstimator fs(params);
  const ilg::PointCloudView obstacles = ilg::PointCloudView::of(s.obstacles.data(), s.obstacles.size());
  const ilg::PointCloudView ground = ilg::PointCloudView::of(s.ground.data(), s.ground.size());
  std::int64_t stamp = 0;
  Eigen::Isometry3d pose = s.sensor_in_map;
  for (auto _ : state) {
    // Creep 1 cm per frame so the window origin changes now and then, as when driving.
    pose.translation().x() += 0.01;
    fs.update(obstacles, ground, pose, stamp);
    stamp += 100000000;
    benchmark::DoNotOptimize(fs.grid().cells.data());
    benchmark::ClobberMemory();
  }
  state.counters["points"] = static_cast<double>(s.obstacles.size() + s.ground.size());
  state.counters["cells"] = static_cast<double>(fs.grid().cells.size());
  state.counters["poly_vertices"] = static_cast<double>(fs.freeSpacePolygon().size());
  state.counters["fov_vertices"] = static_cast<double>(fs.fieldOfView().size());
}

void BM_FreeSpaceDefault200m(benchmark::State& state) { runUpdates(state, streetScan(), ilg::FreeSpaceParams()); }

/// Worst case for the cell passes: nothing in the way, a free disc of 80 m to classify and clean up.
void BM_FreeSpaceOpenField200m(benchmark::State& state) { runUpdates(state, openFieldScan(), ilg::FreeSpaceParams()); }

void BM_FreeSpaceNoCleanUp200m(benchmark::State& state) {
  ilg::FreeSpaceParams p;
  p.speckle_kernel_cells = 0;
  runUpdates(state, streetScan(), p);
}

void BM_FreeSpaceBlindRear200m(benchmark::State& state) {
  ilg::FreeSpaceParams p;
  p.blind_sectors = {{160.0 * kPi / 180.0, -160.0 * kPi / 180.0}};
  runUpdates(state, streetScan(), p);
}

void BM_FreeSpaceFusion200m(benchmark::State& state) {
  ilg::FreeSpaceParams p;
  p.temporal_fusion = true;
  runUpdates(state, streetScan(), p);
}

/// The field of view along the sweep (issue 15): the street scan's points with their firing times and the poses of
/// a sensor at 20 m/s turning at 0.5 rad/s over the sweep (knots every 10 ms), as deskewed clouds come.
void BM_FreeSpaceSweep200m(benchmark::State& state) {
  const Scene& s = streetScan();
  ilg::FreeSpaceEstimator fs;
  ilg::PointCloudView obstacles = ilg::PointCloudView::of(s.obstacles.data(), s.obstacles.size());
  ilg::PointCloudView ground = ilg::PointCloudView::of(s.ground.data(), s.ground.size());
  obstacles.time_offset = ground.time_offset = static_cast<int>(offsetof(ilg::LidarPoint, time));
  std::vector<ilg::PoseKnot> knots;
  for (int j = 0; j <= 10; ++j) {
    const double t = 0.01 * j;
    Eigen::Isometry3d p = s.sensor_in_map;
    p.translation().x() += 20.0 * t;
    p.linear() = Eigen::AngleAxisd(0.5 * t, Eigen::Vector3d::UnitZ()).toRotationMatrix() * p.linear();
    knots.push_back({t, p});
  }
  std::int64_t stamp = 0;
  for (auto _ : state) {
    fs.update(obstacles, ground, s.sensor_in_map, stamp, knots);
    stamp += 100000000;
    benchmark::DoNotOptimize(fs.grid().cells.data());
    benchmark::ClobberMemory();
  }
  state.counters["unswept_bins"] = static_cast<double>(fs.stats().bins_unswept);
  state.counters["followed"] = fs.stats().sweep_followed ? 1.0 : 0.0;
}

/// The window's side [m] as the benchmark's argument (issue 20: 100, 200 and 400 m; 0.2 m cells, street scan).
void BM_FreeSpaceWindow(benchmark::State& state) {
  ilg::FreeSpaceParams p;
  p.window_size_x_m = p.window_size_y_m = static_cast<double>(state.range(0));
  runUpdates(state, streetScan(), p);
}

}  // namespace

BENCHMARK(BM_FreeSpaceDefault200m)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FreeSpaceOpenField200m)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FreeSpaceNoCleanUp200m)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FreeSpaceBlindRear200m)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FreeSpaceFusion200m)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FreeSpaceSweep200m)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FreeSpaceWindow)->ArgName("m")->Arg(100)->Arg(200)->Arg(400)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
