// Ground segmentation of one scan, single thread, the segmenter reused across scans as in the nodelet:
//  - a simulated VLP-32C street scan (cambered road with kerbs, 20 cars, two facades), dense (~54k returns) and
//    organised (57,600 entries, misses as NaN);
//  - a simulated HDL-64E scan of the same street;
//  - the real KITTI HDL-64E scan kitti_patchworkpp_000000.bin (124,668 points), skipped when the data is absent.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "interaction_lane_grid/core/perception/cloud_io.hpp"
#include "interaction_lane_grid/core/perception/ground_segmentation.hpp"
#include "interaction_lane_grid/core/sim/lidar_model.hpp"
#include "interaction_lane_grid/core/sim/lidar_world.hpp"

namespace ilg = interaction_lane_grid::core;

namespace {

ilg::LidarWorld streetScene() {
  ilg::GroundModel ground;
  ilg::RoadProfile road;  // 7 m carriageway, 2.5 % camber, 15 cm kerbs, sidewalks up to the facades
  road.centre_line = {{-150.0, 0.0}, {0.0, 0.0}, {150.0, 10.0}};
  ground.addRoad(road);
  ilg::LidarWorld world(ground);
  std::mt19937_64 layout(2024);
  std::uniform_real_distribution<double> jitter(-1.5, 1.5);
  for (int i = 0; i < 20; ++i) {
    ilg::BoxObstacle car;
    const bool oncoming = i % 2 == 1;
    car.center_xy = {-60.0 + 6.0 * i + jitter(layout), oncoming ? 1.75 : -1.75};
    if (i % 5 == 0) car.center_xy.y() = oncoming ? 4.6 : -4.6;  // parked on the sidewalk
    car.yaw_rad = oncoming ? 3.14159265358979 : 0.0;
    car.z_bottom_m = -0.2;  // sunk below the cambered surface: no gap under the body
    car.object_id = i + 1;
    if (std::abs(car.center_xy.x()) < 5.0 && std::abs(car.center_xy.y()) < 3.0) continue;  // the ego's own lane
    world.addBox(car);
  }
  world.addPrism(ilg::PrismObstacle::wall({-100.0, 10.0}, {100.0, 10.0}, 0.5, 15.0, -1.0, 1001));
  world.addPrism(ilg::PrismObstacle::wall({-100.0, -10.0}, {100.0, -10.0}, 0.5, 15.0, -1.0, 1002));
  return world;
}

std::vector<ilg::LidarPoint> simulatedScan(const ilg::LidarSpec& spec, bool organized) {
  const ilg::LidarMount mount = ilg::LidarMount::renaultZoeRoof();
  std::mt19937_64 rng(7);
  std::vector<ilg::LidarPoint> points;
  ilg::ScanOptions options;
  options.organized = organized;
  ilg::scan(spec, mount.sensorInWorld(ilg::planarPose(0.0, 0.0, 0.0, 0.0)), streetScene(), rng, points, options);
  return points;
}

void runSegmenter(benchmark::State& state, const ilg::PointCloudView& view, const ilg::GroundSegmentationParams& p) {
  ilg::GroundSegmenter segmenter(p);
  std::vector<std::uint8_t> labels;
  segmenter.segment(view, labels);  // first call sizes every buffer
  for (auto _ : state) {
    segmenter.segment(view, labels);
    benchmark::DoNotOptimize(labels.data());
    benchmark::ClobberMemory();
  }
  const ilg::GroundSegmentationStats& stats = segmenter.stats();
  state.counters["points"] = static_cast<double>(view.count);
  state.counters["ground_frac"] = stats.groundFraction();
  state.counters["invalid"] = static_cast<double>(stats.invalid());
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * static_cast<std::int64_t>(view.count));
}

void runSimulated(benchmark::State& state, const ilg::LidarSpec& spec, bool organized) {
  const std::vector<ilg::LidarPoint> points = simulatedScan(spec, organized);
  ilg::PointCloudView view = ilg::PointCloudView::of(points.data(), points.size());
  view.ring_offset = static_cast<int>(offsetof(ilg::LidarPoint, ring));
  view.time_offset = static_cast<int>(offsetof(ilg::LidarPoint, time));
  runSegmenter(state, view, ilg::GroundSegmentationParams());  // ZOE roof mount: the defaults
}

void BM_Vlp32cStreet(benchmark::State& state) { runSimulated(state, ilg::LidarSpec::vlp32c(), false); }
void BM_Vlp32cStreetOrganized(benchmark::State& state) { runSimulated(state, ilg::LidarSpec::vlp32c(), true); }
void BM_Hdl64eStreet(benchmark::State& state) { runSimulated(state, ilg::LidarSpec::hdl64e(), false); }

void BM_KittiHdl64e(benchmark::State& state) {
  const std::string path = std::string(ILG_SHARED_DATA_DIR) + "/lidar/kitti_patchworkpp_000000.bin";
  if (!std::ifstream(path).good()) {
    state.SkipWithError(("KITTI scan not found: " + path).c_str());
    return;
  }
  const ilg::LoadedCloud cloud = ilg::readKittiBin(path);
  ilg::GroundSegmentationParams p;  // KITTI velodyne frame: x forward, z up, sensor ~1.73 m above the road
  p.sensor_x_m = 0.0;
  p.sensor_height_m = 1.73;
  runSegmenter(state, cloud.view(), p);
}

}  // namespace

BENCHMARK(BM_Vlp32cStreet)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Vlp32cStreetOrganized)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Hdl64eStreet)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_KittiHdl64e)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
