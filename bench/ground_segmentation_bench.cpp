// Ground segmentation of one scan, single thread, the segmenter reused across scans as in the nodelet. The real
// cases of issue 20, each with its time per point:
//  - simulated street scans (cambered road with kerbs, 20 cars, two facades) from a VLP-16, a VLP-32C (dense, and
//    organised: misses as NaN) and an HDL-64E on the ZOE roof mount;
//  - every KITTI HDL-64E scan kitti_*.bin in ../shared/data/lidar (about 124k points each; skipped with a message
//    when the data is absent);
//  - two HDL-64E scans merged into one cloud of ~250k points: KITTI scans 000000 + 000001, and two simulated sweeps
//    1 m apart expressed in the frame of the first.
// `ground_segmentation_bench --dump_labels=DIR` writes each case's labels instead of timing (DIR/CASE.labels, one
// GroundLabel byte per point; DIR/CASE.model, the ground model's cells; DIR/CASE.truth, the simulator's PointLabel
// per point, for simulated cases):
// scripts/ground_labels_compare.py compares two such folders (a speed change must not change the labels).
// `--repeat=N [--case=SUBSTRING]` segments the cases N times untimed, for a profiler or an instruction count;
// --case also limits --dump_labels and the timed run to the matching cases (the others are not even simulated).
#include <benchmark/benchmark.h>

#include <dirent.h>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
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

/// One scan of the street with the ego's base_link at (x, 0), in the sensor frame.
std::vector<ilg::LidarPoint> simulatedScan(const ilg::LidarSpec& spec, bool organized, double base_x_m = 0.0,
                                           unsigned seed = 7) {
  const ilg::LidarMount mount = ilg::LidarMount::renaultZoeRoof();
  std::mt19937_64 rng(seed);
  std::vector<ilg::LidarPoint> points;
  ilg::ScanOptions options;
  options.organized = organized;
  ilg::scan(spec, mount.sensorInWorld(ilg::planarPose(base_x_m, 0.0, 0.0, 0.0)), streetScene(), rng, points, options);
  return points;
}

/// A cloud to segment: its points, the view over them, the mounting, and the truth labels when simulated.
struct Case {
  std::string name;
  std::vector<ilg::LidarPoint> sim;  ///< simulated points (with truth), or empty
  ilg::LoadedCloud real;             ///< points read from a file, or empty
  ilg::GroundSegmentationParams params;

  ilg::PointCloudView view() const {
    if (!sim.empty()) {
      ilg::PointCloudView v = ilg::PointCloudView::of(sim.data(), sim.size());
      v.ring_offset = static_cast<int>(offsetof(ilg::LidarPoint, ring));
      v.time_offset = static_cast<int>(offsetof(ilg::LidarPoint, time));
      return v;
    }
    return real.view();
  }
};

ilg::GroundSegmentationParams kittiParams() {
  ilg::GroundSegmentationParams p;  // KITTI velodyne frame: x forward, z up, sensor ~1.73 m above the road
  p.sensor_x_m = 0.0;
  p.sensor_height_m = 1.73;
  return p;
}

std::string dataDir() { return std::string(ILG_SHARED_DATA_DIR) + "/lidar"; }

/// kitti_*.bin in the data folder, sorted by name.
std::vector<std::string> kittiFiles() {
  std::vector<std::string> files;
  if (DIR* d = opendir(dataDir().c_str())) {
    while (const dirent* e = readdir(d)) {
      const std::string name = e->d_name;
      if (name.rfind("kitti_", 0) == 0 && name.size() > 4 && name.compare(name.size() - 4, 4, ".bin") == 0) {
        files.push_back(name);
      }
    }
    closedir(d);
  }
  std::sort(files.begin(), files.end());
  return files;
}

/// Every case whose name contains @p filter (all when empty): simulated ones always, KITTI ones when the data is there
/// (names of the missing ones in *missing). Cases left out are not even simulated (a profiler run stays short).
std::vector<Case> makeCases(const std::string& filter, std::string* missing) {
  std::vector<Case> cases;
  const auto wanted = [&](const std::string& name) { return name.find(filter) != std::string::npos; };
  const auto simulated = [&](const std::string& name, const std::function<std::vector<ilg::LidarPoint>()>& points) {
    if (!wanted(name)) return;
    Case c;
    c.name = name;
    c.sim = points();
    cases.push_back(std::move(c));  // ZOE roof mount: the defaults
  };
  simulated("Vlp16Street", [] { return simulatedScan(ilg::LidarSpec::vlp16(), false); });
  simulated("Vlp32cStreet", [] { return simulatedScan(ilg::LidarSpec::vlp32c(), false); });
  simulated("Vlp32cStreetOrganized", [] { return simulatedScan(ilg::LidarSpec::vlp32c(), true); });
  simulated("Hdl64eStreet", [] { return simulatedScan(ilg::LidarSpec::hdl64e(), false); });
  simulated("Hdl64eStreetTwoMerged", [] {
    // Two sweeps 1 m apart (10 m/s at 10 Hz), the second moved into the first's sensor frame: a fused cloud.
    std::vector<ilg::LidarPoint> a = simulatedScan(ilg::LidarSpec::hdl64e(), false, 0.0, 7);
    const std::vector<ilg::LidarPoint> b = simulatedScan(ilg::LidarSpec::hdl64e(), false, 1.0, 8);
    for (ilg::LidarPoint p : b) {
      p.x += 1.0f;  // the mount is untilted: sensor frames differ by the base's translation alone
      a.push_back(p);
    }
    return a;
  });
  const std::vector<std::string> files = kittiFiles();
  if (files.empty()) *missing = "no kitti_*.bin in " + dataDir();
  for (const std::string& file : files) {
    Case c;
    c.name = "KittiHdl64e/" + file.substr(0, file.size() - 4);
    if (!wanted(c.name)) continue;
    c.real = ilg::readKittiBin(dataDir() + "/" + file);
    c.params = kittiParams();
    cases.push_back(std::move(c));
  }
  if (files.size() >= 2) {
    Case c;
    c.name = "KittiHdl64eTwoMerged/" + files[0].substr(0, files[0].size() - 4) + "+1";
    if (wanted(c.name)) {
      c.real = ilg::readKittiBin(dataDir() + "/" + files[0]);
      const ilg::LoadedCloud second = ilg::readKittiBin(dataDir() + "/" + files[1]);
      c.real.points.insert(c.real.points.end(), second.points.begin(), second.points.end());
      c.real.width = c.real.points.size();
      c.params = kittiParams();
      cases.push_back(std::move(c));
    }
  }
  return cases;
}

void runSegmenter(benchmark::State& state, const Case& c) {
  const ilg::PointCloudView view = c.view();
  ilg::GroundSegmenter segmenter(c.params);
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
  // Seconds per point (printed with an SI prefix: "30n" is 30 ns per point).
  state.counters["per_point"] = benchmark::Counter(
      static_cast<double>(view.count), benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * static_cast<std::int64_t>(view.count));
}

bool writeFile(const std::string& path, const std::vector<std::uint8_t>& bytes) {
  std::ofstream f(path, std::ios::binary);
  f.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  return static_cast<bool>(f);
}

/// --dump_labels=DIR: every case's labels (and truth) into DIR; '/' in a case name becomes '_'. Returns the exit code.
int dumpLabels(const std::string& dir, const std::vector<Case>& cases) {
  for (const Case& c : cases) {
    std::string file = c.name;
    std::replace(file.begin(), file.end(), '/', '_');
    ilg::GroundSegmenter segmenter(c.params);
    std::vector<std::uint8_t> labels;
    segmenter.segment(c.view(), labels);
    if (!writeFile(dir + "/" + file + ".labels", labels)) {
      std::fprintf(stderr, "ground_segmentation_bench: cannot write %s/%s.labels\n", dir.c_str(), file.c_str());
      return 1;
    }
    // The ground model too (a, b, c, state per cell): what heightAboveGround() answers downstream.
    std::vector<std::uint8_t> model;
    for (const ilg::GroundCell& g : segmenter.cells()) {
      const float abc[3] = {g.a, g.b, g.c};
      const auto* bytes = reinterpret_cast<const std::uint8_t*>(abc);
      model.insert(model.end(), bytes, bytes + sizeof(abc));
      model.push_back(static_cast<std::uint8_t>(g.state));
    }
    if (!writeFile(dir + "/" + file + ".model", model)) return 1;
    if (!c.sim.empty()) {
      std::vector<std::uint8_t> truth(c.sim.size());
      for (std::size_t i = 0; i < c.sim.size(); ++i) truth[i] = static_cast<std::uint8_t>(c.sim[i].label);
      if (!writeFile(dir + "/" + file + ".truth", truth)) return 1;
    }
    std::printf("%s: %zu points, %zu ground\n", c.name.c_str(), labels.size(), segmenter.stats().ground);
  }
  return 0;
}

/// --repeat=N [--case=SUBSTRING]: segments each (matching) case N times, untimed: a fixed workload for a profiler or
/// an instruction count (valgrind --tool=callgrind), which a timed benchmark's varying iteration count is not.
int repeat(int times, const std::vector<Case>& cases) {
  std::size_t ground = 0;
  for (const Case& c : cases) {
    ilg::GroundSegmenter segmenter(c.params);
    std::vector<std::uint8_t> labels;
    for (int k = 0; k < times; ++k) ground += segmenter.segment(c.view(), labels).ground;
    std::printf("%s: segmented %d times\n", c.name.c_str(), times);
  }
  return ground > 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  std::string dump_dir, filter;
  int times = 0;
  int kept = 1;  // this tool's own flags are taken out of argv before the benchmark library reads it
  for (int i = 1; i < argc; ++i) {
    if (std::strncmp(argv[i], "--dump_labels=", 14) == 0) {
      dump_dir = argv[i] + 14;
    } else if (std::strncmp(argv[i], "--repeat=", 9) == 0) {
      times = std::atoi(argv[i] + 9);
    } else if (std::strncmp(argv[i], "--case=", 7) == 0) {
      filter = argv[i] + 7;
    } else {
      argv[kept++] = argv[i];
    }
  }
  argc = kept;
  std::string missing;
  static const std::vector<Case> cases = makeCases(filter, &missing);
  if (!missing.empty()) std::fprintf(stderr, "ground_segmentation_bench: KITTI cases skipped: %s\n", missing.c_str());
  if (!dump_dir.empty()) return dumpLabels(dump_dir, cases);
  if (times > 0) return repeat(times, cases);
  for (const Case& c : cases) {
    benchmark::RegisterBenchmark(("BM_" + c.name).c_str(), [&c](benchmark::State& s) {
      runSegmenter(s, c);
    })->Unit(benchmark::kMillisecond);
  }
  if (!missing.empty()) {
    benchmark::RegisterBenchmark("BM_KittiHdl64e",
                                 [missing](benchmark::State& s) { s.SkipWithError(missing.c_str()); });
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
