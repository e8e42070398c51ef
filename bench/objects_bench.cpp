// Clustering + tracking of one VLP-32C scan of a street: 20 cars (most of them driving), two building facades; and
// the same street with 20 pedestrians (issue 17).
// The scans are simulated once; the timed loop runs Clusterer::cluster() and Tracker::update() on them in turn.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <random>
#include <vector>

#include "interaction_lane_grid/core/perception/clustering.hpp"
#include "interaction_lane_grid/core/perception/deskew.hpp"
#include "interaction_lane_grid/core/perception/tracking.hpp"
#include "interaction_lane_grid/core/sim/lidar_model.hpp"
#include "interaction_lane_grid/core/sim/lidar_world.hpp"

namespace ilg = interaction_lane_grid::core;

namespace {

constexpr int kScans = 20;
constexpr int64_t kScanNs = 100000000;

struct Scan {
  std::vector<ilg::LidarPoint> points;
  ilg::SweepPose pose;
};

/// kScans consecutive scans at 10 Hz; the ego drives at @p ego_speed [m/s]. @p non_ground_only keeps the points the
/// tracker would get from a ground segmentation (truth labels); otherwise the ground stays in (the height band drops
/// it), the worst case for the per-point loop.
/// Issue 17: @p pedestrians people (the simulator's person shape) walk on the sidewalks (y = +-6.5 m, both ways at
/// 1.2-1.6 m/s) and every fifth crosses the road; a street light (0.2 m, 6 m tall) stands 0.4 m beside every
/// fourth one's start.
std::vector<Scan> streetScans(double ego_speed, bool non_ground_only, int pedestrians = 0) {
  const ilg::LidarSpec spec = ilg::LidarSpec::vlp32c();
  const ilg::LidarMount mount;
  std::mt19937_64 layout(2024);
  std::uniform_real_distribution<double> jitter(-1.5, 1.5);
  std::vector<ilg::BoxObstacle> cars;
  for (int i = 0; i < 20; ++i) {
    ilg::BoxObstacle car;
    const bool oncoming = i % 2 == 1;
    car.center_xy = {-60.0 + 6.0 * i + jitter(layout), oncoming ? 1.75 : -1.75};
    if (i % 5 == 0) car.center_xy.y() = oncoming ? 4.6 : -4.6;  // parked
    car.yaw_rad = oncoming ? 3.14159265358979 : 0.0;
    car.velocity_xy = {i % 5 == 0 ? 0.0 : (oncoming ? -12.0 : 12.0), 0.0};
    car.object_id = i + 1;
    if (std::abs(car.center_xy.x()) < 6.0 && std::abs(car.center_xy.y()) < 3.0) continue;  // the ego's own lane
    cars.push_back(car);
  }
  struct Walker {
    Eigen::Vector2d start, velocity;
  };
  std::vector<Walker> walkers;
  std::vector<ilg::BoxObstacle> poles;
  for (int i = 0; i < pedestrians; ++i) {
    const double speed = 1.2 + 0.02 * (i % 21);
    const double x = -45.0 + 90.0 * i / std::max(1, pedestrians - 1) + jitter(layout);
    if (i % 5 == 4) {  // crossing the road
      walkers.push_back({{x, i % 2 == 0 ? -6.0 : 6.0}, {0.0, i % 2 == 0 ? speed : -speed}});
    } else {
      const double side = i % 2 == 0 ? 6.5 : -6.5;
      walkers.push_back({{x, side}, {i % 3 == 0 ? -speed : speed, 0.0}});
    }
    if (i % 4 == 0) {
      ilg::BoxObstacle pole;
      pole.center_xy = walkers.back().start + Eigen::Vector2d(0.0, walkers.back().start.y() > 0.0 ? 0.7 : -0.7);
      pole.length_m = pole.width_m = 0.2;
      pole.height_m = 6.0;
      pole.label = ilg::PointLabel::kStatic;
      pole.object_id = 2000 + i;
      poles.push_back(pole);
    }
  }
  std::vector<Scan> scans(kScans);
  std::mt19937_64 rng(7);
  std::vector<ilg::LidarPoint> all;
  for (int k = 0; k < kScans; ++k) {
    const double t = 0.1 * k;
    ilg::LidarWorld world;
    for (ilg::BoxObstacle car : cars) {
      car.center_xy += t * car.velocity_xy;
      world.addBox(car);
    }
    for (std::size_t i = 0; i < walkers.size(); ++i) {
      ilg::BoxObstacle e;
      e.center_xy = walkers[i].start + t * walkers[i].velocity;
      e.yaw_rad = std::atan2(walkers[i].velocity.y(), walkers[i].velocity.x());
      const Eigen::Vector3d size = ilg::defaultSize(ilg::ObjectClass::Pedestrian);
      e.length_m = size.x();
      e.width_m = size.y();
      e.height_m = size.z();
      e.velocity_xy = walkers[i].velocity;
      e.object_id = 100 + static_cast<int32_t>(i);
      const double phase = 2.0 * 3.14159265358979 * walkers[i].velocity.norm() * t / 1.4;
      for (const ilg::BoxObstacle& part : ilg::roadUserParts(ilg::RoadUserShape::kPedestrian, e, phase)) {
        world.addBox(part);
      }
    }
    for (const ilg::BoxObstacle& pole : poles) world.addBox(pole);
    world.addPrism(ilg::PrismObstacle::wall({-100.0, 10.0}, {100.0, 10.0}, 0.5, 15.0, -1.0, 1001));
    world.addPrism(ilg::PrismObstacle::wall({-100.0, -10.0}, {100.0, -10.0}, 0.5, 15.0, -1.0, 1002));
    const Eigen::Isometry3d start = mount.sensorInWorld(ilg::planarPose(ego_speed * t, 0.0, 0.0, 0.0));
    const Eigen::Isometry3d end = mount.sensorInWorld(ilg::planarPose(ego_speed * (t + 0.1), 0.0, 0.0, 0.0));
    ilg::scan(spec, ilg::linearSweep(start, end, spec.sweepPeriod()), world, rng, all);
    for (const ilg::LidarPoint& p : all) {
      if (!non_ground_only || p.label != ilg::PointLabel::kGround) scans[k].points.push_back(p);
    }
    // Deskewed upstream in the stack (ground segmentation; its cost is in deskew_bench), not timed here.
    std::vector<ilg::LidarPoint>& pts = scans[k].points;
    ilg::PointCloudView raw = ilg::PointCloudView::of(pts.data(), pts.size());
    raw.time_offset = static_cast<int>(offsetof(ilg::LidarPoint, time));
    const std::vector<ilg::LidarPoint> fired = pts;
    raw.data = reinterpret_cast<const uint8_t*>(fired.data());
    ilg::Deskewer().deskew(raw, ilg::measurePointTimes(raw), {{0.0, start}, {spec.sweepPeriod(), end}},
                           reinterpret_cast<uint8_t*>(pts.data()));
    scans[k].pose.sensor_in_base = mount.baseToSensor();
    scans[k].pose.sensor_in_fixed = start;
  }
  return scans;
}

ilg::PointCloudView viewOf(const std::vector<ilg::LidarPoint>& points) {
  ilg::PointCloudView view = ilg::PointCloudView::of(points.data(), points.size());
  view.time_offset = static_cast<int>(offsetof(ilg::LidarPoint, time));
  return view;
}

enum Stage { kClusterOnly = 0, kClusterAndTrack = 1 };

void runObjects(benchmark::State& state, const std::vector<Scan>& scans, Stage stage) {
  ilg::Clusterer clusterer;
  ilg::Tracker tracker;
  std::size_t points = 0, objects = 0, statics = 0, tracks = 0, runs = 0;
  int k = 0;
  int64_t stamp = 0;
  for (auto _ : state) {
    if (k == kScans) {
      k = 0;  // the scene jumps back: start over as a fresh sequence would
      tracker.reset();
    }
    const Scan& scan = scans[static_cast<std::size_t>(k++)];
    const ilg::ClusteringResult& res = clusterer.cluster(viewOf(scan.points), scan.pose);
    if (stage == kClusterAndTrack) tracker.update(stamp, res.objects);
    stamp += kScanNs;
    benchmark::DoNotOptimize(tracker.objects().data());
    points += scan.points.size();
    objects += res.objects.size();
    statics += res.statics.size();
    tracks += tracker.objects().size();
    ++runs;
  }
  const double n = runs > 0 ? static_cast<double>(runs) : 1.0;
  state.counters["points"] = static_cast<double>(points) / n;
  state.counters["objects"] = static_cast<double>(objects) / n;
  state.counters["statics"] = static_cast<double>(statics) / n;
  state.counters["tracks"] = static_cast<double>(tracks) / n;
}

void BM_Objects(benchmark::State& state) {
  const bool non_ground_only = state.range(0) != 0;
  const double ego_speed = static_cast<double>(state.range(1));
  runObjects(state, streetScans(ego_speed, non_ground_only), static_cast<Stage>(state.range(2)));
}

/// Issue 17: the same street (non-ground points, ego at 15 m/s, clustering + tracking) with pedestrians walking and
/// crossing, some beside street lights (the clusterer's finer split of compact clusters runs on them).
void BM_ObjectsWithPedestrians(benchmark::State& state) {
  const int pedestrians = static_cast<int>(state.range(0));
  runObjects(state, streetScans(15.0, true, pedestrians), kClusterAndTrack);
}

}  // namespace

// Args: non-ground only (1) or the full scan with ground (0); ego speed [m/s]; cluster only (0) or + tracking (1).
BENCHMARK(BM_Objects)
    ->ArgNames({"non_ground", "ego_speed", "track"})
    ->Args({1, 0, 1})
    ->Args({1, 15, 1})
    ->Args({0, 15, 1})
    ->Args({0, 15, 0})
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ObjectsWithPedestrians)->ArgNames({"pedestrians"})->Arg(0)->Arg(20)->Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();
