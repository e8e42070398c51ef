// One full LiDAR revolution over a street scene: 20 cars (half of them driving) and two building facades.
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <vector>

#include "interaction_lane_grid/core/sim/lidar_model.hpp"
#include "interaction_lane_grid/core/sim/lidar_world.hpp"

namespace ilg = interaction_lane_grid::core;

namespace {

enum class Ground { kFlat, kCamberKerb };

ilg::LidarWorld streetScene(Ground ground_kind) {
  ilg::GroundModel ground;
  if (ground_kind == Ground::kCamberKerb) {
    ilg::RoadProfile road;  // 7 m carriageway, 2.5 % camber, 15 cm kerbs, sidewalks up to the facades
    road.centre_line = {{-150.0, 0.0}, {0.0, 0.0}, {150.0, 10.0}};
    ground.addRoad(road);
  }
  ilg::LidarWorld world(ground);
  std::mt19937_64 layout(2024);
  std::uniform_real_distribution<double> jitter(-1.5, 1.5);
  for (int i = 0; i < 20; ++i) {
    ilg::BoxObstacle car;
    const bool oncoming = i % 2 == 1;
    const double x = -60.0 + 6.0 * i + jitter(layout);
    car.center_xy = {x, oncoming ? 1.75 : -1.75};
    if (i % 5 == 0) car.center_xy.y() = oncoming ? 4.6 : -4.6;  // parked on the sidewalk edge
    car.yaw_rad = oncoming ? 3.14159265358979 : 0.0;
    car.velocity_xy = {i % 5 == 0 ? 0.0 : (oncoming ? -12.0 : 12.0), 0.0};
    car.object_id = i + 1;
    if (std::abs(car.center_xy.x()) < 5.0 && std::abs(car.center_xy.y()) < 3.0) continue;  // the ego's own lane
    world.addBox(car);
  }
  world.addPrism(ilg::PrismObstacle::wall({-100.0, 10.0}, {100.0, 10.0}, 0.5, 15.0, -1.0, 1001));
  world.addPrism(ilg::PrismObstacle::wall({-100.0, -10.0}, {100.0, -10.0}, 0.5, 15.0, -1.0, 1002));
  return world;
}

void runScans(benchmark::State& state, const ilg::LidarSpec& spec, Ground ground, bool moving) {
  const ilg::LidarWorld world = streetScene(ground);
  const ilg::LidarMount mount;
  const Eigen::Isometry3d start = mount.sensorInWorld(ilg::planarPose(-2.0, 0.0, 0.0, 0.0));
  const Eigen::Isometry3d end = mount.sensorInWorld(ilg::planarPose(moving ? -0.5 : -2.0, 0.0, 0.0, 0.0));
  const ilg::SensorPoseAtTime pose = ilg::linearSweep(start, end, spec.sweepPeriod());  // 15 m/s when moving
  std::mt19937_64 rng(7);
  std::vector<ilg::LidarPoint> out;
  ilg::ScanStats stats;
  for (auto _ : state) {
    stats = ilg::scan(spec, pose, world, rng, out);
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  state.counters["rays"] = static_cast<double>(stats.rays);
  state.counters["points"] = static_cast<double>(stats.points);
  state.counters["obstacles"] = static_cast<double>(world.boxes().size() + world.prisms().size());
}

void BM_Vlp32cStreet(benchmark::State& state) { runScans(state, ilg::LidarSpec::vlp32c(), Ground::kFlat, false); }
void BM_Vlp32cStreetMoving(benchmark::State& state) { runScans(state, ilg::LidarSpec::vlp32c(), Ground::kFlat, true); }
void BM_Vlp32cStreetCamberKerb(benchmark::State& state) {
  runScans(state, ilg::LidarSpec::vlp32c(), Ground::kCamberKerb, true);
}
void BM_Hdl64eStreet(benchmark::State& state) { runScans(state, ilg::LidarSpec::hdl64e(), Ground::kFlat, false); }
void BM_Hdl64eStreetCamberKerb(benchmark::State& state) {
  runScans(state, ilg::LidarSpec::hdl64e(), Ground::kCamberKerb, true);
}

}  // namespace

BENCHMARK(BM_Vlp32cStreet)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Vlp32cStreetMoving)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Vlp32cStreetCamberKerb)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Hdl64eStreet)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Hdl64eStreetCamberKerb)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
