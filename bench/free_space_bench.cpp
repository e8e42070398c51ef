// Free space of one VLP-32C scan (57,600 rays) over a street scene: 20 cars, two facades, a branch over the road;
// and over an open field. Each scan is simulated once; the loop times FreeSpaceEstimator::update() alone (points,
// grid, clean-up, both polygons). BM_FreeSpaceWindow/m:100, 200, 400: the same street in windows of that side.
//
// Output check for speed work (issue 20), not a benchmark: `free_space_bench --write-outputs FILE` runs the
// estimator over a fixed set of simulated scans (static ego, fast ego, ego yawing either way, blind sector,
// temporal fusion, other windows and cells, a ground function) and writes every output (grid bytes, the four
// rings, the per-bin ranges and limits, the counters); `--check-outputs FILE` runs the same scans and compares:
// grid and per-bin values byte for byte, ring vertices to 1e-9 m. Write the file with the build before a change,
// check it with the build after (docs/performance.md, "Free space"); exits non-zero on any difference.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <random>
#include <string>
#include <vector>

#include "interaction_lane_grid/core/perception/deskew.hpp"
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

ilg::LidarWorld streetWorld() {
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
  return world;
}

const Scene& streetScan() {
  static const Scene scene = [] {
    const ilg::LidarWorld world = streetWorld();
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

// ------------------------------------------------------------------------------------------------ output check

/// One frame of a case: a scan (with its sweep poses when the sensor moves) and the pose given to update().
struct CheckFrame {
  std::vector<ilg::LidarPoint> obstacles, ground;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  std::vector<ilg::PoseKnot> knots;  // empty: the FOV about the stamp pose
};

/// A VLP-32C sweep of a base_link moving from (x, y, yaw) at speed_mps along its heading and turning at
/// yaw_rate_rps over the revolution; with @p follow the cloud is deskewed to the stamp and carries poses every
/// 10 ms (as the ground nodelet gives them), else it is the raw cloud at the stamp pose.
CheckFrame checkScan(const ilg::LidarWorld& world, double x, double y, double yaw, double speed_mps,
                     double yaw_rate_rps, bool follow, std::uint64_t seed) {
  const ilg::LidarSpec spec = ilg::LidarSpec::vlp32c();
  const ilg::LidarMount mount;
  const double period = spec.sweepPeriod();
  const double yaw1 = yaw + yaw_rate_rps * period;
  const ilg::SensorPoseAtTime pose = ilg::linearSweep(
      mount.sensorInWorld(ilg::planarPose(x, y, 0.0, yaw)),
      mount.sensorInWorld(ilg::planarPose(x + speed_mps * period * std::cos(0.5 * (yaw + yaw1)),
                                          y + speed_mps * period * std::sin(0.5 * (yaw + yaw1)), 0.0, yaw1)),
      period);
  std::mt19937_64 rng(seed);
  std::vector<ilg::LidarPoint> raw;
  ilg::scan(spec, pose, world, rng, raw);
  CheckFrame f;
  f.pose = pose(0.0);
  if (follow) {
    ilg::PointCloudView view = ilg::PointCloudView::of(raw.data(), raw.size());
    view.time_offset = static_cast<int>(offsetof(ilg::LidarPoint, time));
    const ilg::PointTimeSpan span = ilg::measurePointTimes(view);
    for (const double t : ilg::poseKnotTimes(span, 0.01)) f.knots.push_back({t, pose(t)});
    ilg::Deskewer deskewer;
    deskewer.deskew(view, span, f.knots, reinterpret_cast<std::uint8_t*>(raw.data()));
  }
  for (const ilg::LidarPoint& p : raw) (p.label == ilg::PointLabel::kGround ? f.ground : f.obstacles).push_back(p);
  return f;
}

/// Every output of one update(), flattened: bytes compared exactly, ring coordinates to a tolerance.
struct Outputs {
  std::vector<std::uint8_t> exact;
  std::vector<double> rings;
  template <typename T>
  void addExact(const T* p, std::size_t n) {
    const auto* b = reinterpret_cast<const std::uint8_t*>(p);
    const std::uint64_t bytes = n * sizeof(T);
    exact.insert(exact.end(), reinterpret_cast<const std::uint8_t*>(&bytes),
                 reinterpret_cast<const std::uint8_t*>(&bytes) + sizeof(bytes));
    exact.insert(exact.end(), b, b + bytes);
  }
  template <typename T>
  void addExact(const T& v) {
    addExact(&v, 1);
  }
  void addRing(const ilg::Ring2& ring) {
    const double n = static_cast<double>(ring.size());
    addExact(n);  // vertex counts must match exactly
    for (const ilg::Point2& p : ring) {
      rings.push_back(p.x());
      rings.push_back(p.y());
    }
  }
};

Outputs outputsOf(const ilg::FreeSpaceEstimator& fs) {
  Outputs o;
  const ilg::LocalOccupancyGrid& g = fs.grid();
  o.addExact(g.origin_x_m);
  o.addExact(g.origin_y_m);
  o.addExact(g.width);
  o.addExact(g.height);
  o.addExact(g.cells.data(), g.cells.size());
  o.addExact(fs.binFreeRange().data(), fs.binFreeRange().size());
  o.addExact(fs.binFarLimit().data(), fs.binFarLimit().size());
  o.addExact(fs.binNearLimit().data(), fs.binNearLimit().size());
  o.addExact(fs.binUnswept().data(), fs.binUnswept().size());
  const ilg::FreeSpaceStats& st = fs.stats();
  const std::size_t counters[] = {
      st.ground_points_used, st.obstacle_points_in_band, st.obstacle_points_below_band, st.obstacle_points_above_band,
      st.points_ignored,     st.bins_with_obstacle,      st.bins_ground_only,           st.bins_empty,
      st.bins_gap_filled,    st.speckle_cells_filled,    st.free_polygon_vertices,      st.bins_far_raised,
      st.bins_unswept};
  o.addExact(counters, sizeof(counters) / sizeof(counters[0]));
  const double limits[] = {st.fov.sensor_height_m, st.fov.near_m,     st.fov.ring_end_m,
                           st.fov.far_m,           st.sweep_travel_m, fs.nearLimit()};
  o.addExact(limits, sizeof(limits) / sizeof(limits[0]));
  const std::uint8_t flags[] = {st.fusion_reset, st.sweep_followed};
  o.addExact(flags, 2);
  o.addRing(fs.freeSpacePolygon());
  o.addRing(fs.fieldOfView());
  o.addRing(fs.fieldOfViewOuter());
  o.addRing(fs.fieldOfViewHole());
  return o;
}

struct CheckCase {
  std::string name;
  ilg::FreeSpaceParams params;
  std::vector<CheckFrame> frames;  // run in order through one estimator (scratch reuse between frames counts)
  bool flat_ground_function = false;
  bool xyz_only = false;  // the points repacked as x, y, z only (12-byte records, no time): the scalar point path
};

std::vector<CheckCase> checkCases() {
  const ilg::LidarWorld street = streetWorld();
  const ilg::LidarWorld field;
  std::vector<CheckCase> cases;
  auto add = [&](const std::string& name, const ilg::FreeSpaceParams& p, std::vector<CheckFrame> frames) {
    cases.push_back(CheckCase{name, p, std::move(frames), false});
  };
  const ilg::FreeSpaceParams defaults;
  // Static ego at several places and headings (window origins on and off the lattice).
  add("street_static", defaults,
      {checkScan(street, -2.0, 0.3, 0.05, 0.0, 0.0, false, 7), checkScan(street, 5.33, -1.71, 0.3, 0.0, 0.0, false, 8),
       checkScan(street, 17.94, 2.02, -1.2, 0.0, 0.0, false, 9),
       checkScan(street, 40.2, -6.5, 2.9, 0.0, 0.0, false, 10),
       checkScan(street, -55.1, 0.0, -3.1, 0.0, 0.0, false, 11)});
  add("open_field_static", defaults, {checkScan(field, 12.3, -4.5, 0.7, 0.0, 0.0, false, 11)});
  // Fast ego (22 m/s) and ego yawing with and against the spin, the FOV along the sweep.
  add("street_fast", defaults,
      {checkScan(street, -30.0, -1.75, 0.0, 22.0, 0.0, true, 12),
       checkScan(street, -27.8, -1.75, 0.0, 22.0, 0.0, true, 13),
       checkScan(street, 10.0, 1.75, kPi, 22.0, 0.0, true, 14)});
  add("street_yaw_left", defaults,
      {checkScan(street, -10.0, -1.75, 0.1, 12.0, 0.6, true, 15),
       checkScan(street, 20.0, 3.0, 1.4, 8.0, 0.9, true, 16)});
  add("street_yaw_right", defaults,
      {checkScan(street, -10.0, 1.75, -0.1, 12.0, -0.6, true, 17),
       checkScan(street, 20.0, -3.0, -1.4, 8.0, -0.9, true, 18)});
  add("open_field_yaw", defaults, {checkScan(field, 0.0, 0.0, 0.5, 15.0, -0.7, true, 19)});
  ilg::FreeSpaceParams blind;
  blind.blind_sectors = {{160.0 * kPi / 180.0, -160.0 * kPi / 180.0}, {0.5, 0.6}};
  add("street_blind_sectors", blind,
      {checkScan(street, -2.0, 0.3, 0.05, 0.0, 0.0, false, 20),
       checkScan(street, 3.0, -1.75, 0.2, 15.0, 0.5, true, 21)});
  ilg::FreeSpaceParams fusion;
  fusion.temporal_fusion = true;
  {
    std::vector<CheckFrame> frames;
    for (int j = 0; j < 4; ++j)
      frames.push_back(checkScan(street, -20.0 + 1.5 * j, -1.75, 0.0, 15.0, 0.0, j % 2 == 1, 30 + j));
    add("street_fusion", fusion, std::move(frames));
  }
  ilg::FreeSpaceParams coarse;  // 1 m cells, 100 m window, larger kernel, no gap filling, a min range
  coarse.resolution_m = 1.0;
  coarse.window_size_x_m = 100.0;
  coarse.window_size_y_m = 80.0;
  coarse.speckle_kernel_cells = 5;
  coarse.fill_single_bin_gaps = false;
  coarse.min_range_m = 2.5;
  add("street_1m_100x80", coarse,
      {checkScan(street, 0.0, 0.0, 0.4, 0.0, 0.0, false, 40), checkScan(street, 0.0, 0.0, 0.4, 20.0, 0.3, true, 41)});
  ilg::FreeSpaceParams wide;
  wide.window_size_x_m = wide.window_size_y_m = 400.0;
  add("street_400m", wide, {checkScan(street, 1.0, 1.0, 0.8, 0.0, 0.0, false, 50)});
  ilg::FreeSpaceParams nokernel;
  nokernel.speckle_kernel_cells = 0;
  add("street_no_cleanup", nokernel, {checkScan(street, -2.0, 0.3, 0.05, 10.0, 0.2, true, 60)});
  add("street_ground_function", defaults, {checkScan(street, 4.0, 0.5, -0.3, 0.0, 0.0, false, 70)});
  cases.back().flat_ground_function = true;
  add("street_xyz_only", defaults,
      {checkScan(street, -2.0, 0.3, 0.05, 0.0, 0.0, false, 7), checkScan(street, 9.0, 2.0, 2.2, 0.0, 0.0, false, 80)});
  cases.back().xyz_only = true;
  return cases;
}

/// Runs every case; writes (write = true) or compares with the file. Returns the process exit code.
int checkOutputs(const std::string& path, bool write) {
  std::vector<Outputs> all;
  std::vector<std::string> names;
  for (const CheckCase& c : checkCases()) {
    ilg::FreeSpaceEstimator fs(c.params);
    if (c.flat_ground_function) fs.setGroundHeightFunction([](double, double) { return 0.0; });
    std::int64_t stamp = 0;
    for (std::size_t j = 0; j < c.frames.size(); ++j) {
      const CheckFrame& f = c.frames[j];
      ilg::PointCloudView obstacles = ilg::PointCloudView::of(f.obstacles.data(), f.obstacles.size());
      ilg::PointCloudView ground = ilg::PointCloudView::of(f.ground.data(), f.ground.size());
      obstacles.time_offset = ground.time_offset = static_cast<int>(offsetof(ilg::LidarPoint, time));
      std::vector<float> obstacle_xyz, ground_xyz;
      if (c.xyz_only) {
        auto repack = [](const std::vector<ilg::LidarPoint>& points, std::vector<float>* xyz) {
          for (const ilg::LidarPoint& p : points) xyz->insert(xyz->end(), {p.x, p.y, p.z});
          ilg::PointCloudView v;
          v.data = reinterpret_cast<const std::uint8_t*>(xyz->data());
          v.count = points.size();
          v.stride = 3 * sizeof(float);
          return v;
        };
        obstacles = repack(f.obstacles, &obstacle_xyz);
        ground = repack(f.ground, &ground_xyz);
      }
      fs.update(obstacles, ground, f.pose, stamp, f.knots);
      stamp += 100000000;
      all.push_back(outputsOf(fs));
      names.push_back(c.name + "[" + std::to_string(j) + "]");
    }
  }
  if (write) {
    std::ofstream out(path, std::ios::binary);
    for (const Outputs& o : all) {
      const std::uint64_t ne = o.exact.size(), nr = o.rings.size();
      out.write(reinterpret_cast<const char*>(&ne), sizeof(ne));
      out.write(reinterpret_cast<const char*>(&nr), sizeof(nr));
      out.write(reinterpret_cast<const char*>(o.exact.data()), static_cast<std::streamsize>(ne));
      out.write(reinterpret_cast<const char*>(o.rings.data()), static_cast<std::streamsize>(nr * sizeof(double)));
    }
    if (!out) {
      std::cerr << "cannot write " << path << "\n";
      return 1;
    }
    std::cout << "wrote the outputs of " << all.size() << " frames to " << path << "\n";
    return 0;
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    std::cerr << "cannot read " << path << "\n";
    return 1;
  }
  int bad = 0;
  double worst = 0.0;
  std::size_t cells = 0, vertices = 0;
  for (std::size_t k = 0; k < all.size(); ++k) {
    std::uint64_t ne = 0, nr = 0;
    in.read(reinterpret_cast<char*>(&ne), sizeof(ne));
    in.read(reinterpret_cast<char*>(&nr), sizeof(nr));
    if (!in || ne > (1ull << 30) || nr > (1ull << 30)) {
      std::cerr << names[k] << ": missing from " << path << "\n";
      return 1;
    }
    Outputs ref;
    ref.exact.resize(ne);
    ref.rings.resize(nr);
    in.read(reinterpret_cast<char*>(ref.exact.data()), static_cast<std::streamsize>(ne));
    in.read(reinterpret_cast<char*>(ref.rings.data()), static_cast<std::streamsize>(nr * sizeof(double)));
    const Outputs& o = all[k];
    cells += o.exact.size();
    if (ref.exact != o.exact) {
      std::size_t i = 0;
      while (i < std::min(ref.exact.size(), o.exact.size()) && ref.exact[i] == o.exact[i]) ++i;
      std::cerr << names[k] << ": grid, per-bin values or counters differ (first at byte " << i << " of "
                << o.exact.size() << ")\n";
      ++bad;
      continue;
    }
    double d = 0.0;
    for (std::size_t i = 0; i < o.rings.size(); ++i) d = std::max(d, std::fabs(o.rings[i] - ref.rings[i]));
    vertices += o.rings.size() / 2;
    worst = std::max(worst, d);
    if (!(d <= 1e-9)) {
      std::cerr << names[k] << ": ring vertices differ by up to " << d << " m\n";
      ++bad;
    }
  }
  std::cout << all.size() - static_cast<std::size_t>(bad) << " of " << all.size()
            << " frames identical (grid and per-bin bytes: " << cells << " bytes; ring vertices: " << vertices
            << ", largest difference " << worst << " m)\n";
  return bad == 0 ? 0 : 1;
}

}  // namespace

BENCHMARK(BM_FreeSpaceDefault200m)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FreeSpaceOpenField200m)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FreeSpaceNoCleanUp200m)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FreeSpaceBlindRear200m)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FreeSpaceFusion200m)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FreeSpaceSweep200m)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FreeSpaceWindow)->ArgName("m")->Arg(100)->Arg(200)->Arg(400)->Unit(benchmark::kMillisecond);

int main(int argc, char** argv) {
  for (int i = 1; i + 1 < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--write-outputs" || a == "--check-outputs") return checkOutputs(argv[i + 1], a == "--write-outputs");
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
