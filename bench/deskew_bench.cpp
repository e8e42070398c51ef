// Deskewing one simulated VLP-32C sweep at 20 m/s (issue 15 target: <= 0.3 ms), single thread, the Deskewer reused
// across sweeps as in the ground-segmentation nodelet: the time span pass, the pose table from 11 knots (tf every
// 10 ms) and the per-point correction written into a copy of the cloud (the nodelet's deskewed message):
//  - organised (57,600 entries: every beam of the sweep, misses as NaN) and dense (returns only);
//  - Velodyne float32 times (the simulator's layout) and Ouster-like uint32 nanoseconds.
#include <benchmark/benchmark.h>

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <random>
#include <vector>

#include "interaction_lane_grid/core/perception/deskew.hpp"
#include "interaction_lane_grid/core/perception/road_user_motion.hpp"
#include "interaction_lane_grid/core/sim/lidar_model.hpp"
#include "interaction_lane_grid/core/sim/lidar_world.hpp"

namespace ilg = interaction_lane_grid::core;

namespace {

struct Sweep {
  std::vector<ilg::LidarPoint> points;
  Eigen::Isometry3d start, end;
};

Sweep simulatedSweep(bool organized) {
  ilg::LidarWorld world;
  for (int i = 0; i < 16; ++i) {
    ilg::BoxObstacle car;
    car.center_xy = {-40.0 + 5.5 * i, i % 2 == 0 ? 3.5 : -3.5};
    car.object_id = i + 1;
    world.addBox(car);
  }
  world.addPrism(ilg::PrismObstacle::wall({-100.0, 9.0}, {100.0, 9.0}, 0.5, 12.0, -1.0, 101));
  world.addPrism(ilg::PrismObstacle::wall({-100.0, -9.0}, {100.0, -9.0}, 0.5, 12.0, -1.0, 102));
  const ilg::LidarSpec spec = ilg::LidarSpec::vlp32c();
  const ilg::LidarMount mount = ilg::LidarMount::renaultZoeRoof();
  Sweep s;
  s.start = mount.sensorInWorld(ilg::planarPose(0.0, 0.0, 0.0, 0.0));
  s.end = mount.sensorInWorld(ilg::planarPose(2.0, 0.05, 0.0, 0.05));  // 20 m/s, turning at 0.5 rad/s
  std::mt19937_64 rng(11);
  ilg::ScanOptions options;
  options.organized = organized;
  ilg::scan(spec, ilg::linearSweep(s.start, s.end, spec.sweepPeriod()), world, rng, s.points, options);
  return s;
}

std::vector<ilg::PoseKnot> knotsFor(const Sweep& s, const ilg::PointTimeSpan& span) {
  std::vector<ilg::PoseKnot> knots;
  const auto motion = ilg::linearSweep(s.start, s.end, 0.1);
  for (double t : ilg::poseKnotTimes(span, 0.01)) knots.push_back({t, motion(t)});
  return knots;
}

/// @p copy: also the copy of the cloud the nodelet deskews into (its new message), else only the span pass and the
/// correction (written into a second buffer, so every iteration reads the same raw input).
template <typename Record>
void runDeskew(benchmark::State& state, const std::vector<Record>& records, const ilg::PointCloudView& view,
               const Sweep& sweep, bool copy) {
  ilg::Deskewer deskewer;
  const std::vector<ilg::PoseKnot> knots = knotsFor(sweep, ilg::measurePointTimes(view));
  std::vector<Record> out = records;
  for (auto _ : state) {
    if (copy) std::memcpy(out.data(), records.data(), records.size() * sizeof(Record));
    const ilg::PointTimeSpan span = ilg::measurePointTimes(view);
    deskewer.deskew(view, span, knots, reinterpret_cast<uint8_t*>(out.data()));
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  state.counters["points"] = static_cast<double>(records.size());
}

const Sweep& organisedSweep() {
  static const Sweep sweep = simulatedSweep(true);
  return sweep;
}

ilg::PointCloudView floatTimeView(const Sweep& sweep) {
  ilg::PointCloudView v = ilg::PointCloudView::of(sweep.points.data(), sweep.points.size());
  v.time_offset = static_cast<int>(offsetof(ilg::LidarPoint, time));
  return v;
}

struct OusterLike {
  float x, y, z, intensity;
  uint32_t t;  // [ns after the stamp]
  uint16_t reflectivity, ring;
};

}  // namespace

static void BM_DeskewVlp32cOrganised(benchmark::State& state) {
  runDeskew(state, organisedSweep().points, floatTimeView(organisedSweep()), organisedSweep(), false);
}
static void BM_DeskewVlp32cOrganisedWithCopy(benchmark::State& state) {
  runDeskew(state, organisedSweep().points, floatTimeView(organisedSweep()), organisedSweep(), true);
}
static void BM_DeskewVlp32cDense(benchmark::State& state) {
  static const Sweep sweep = simulatedSweep(false);
  runDeskew(state, sweep.points, floatTimeView(sweep), sweep, false);
}
static void BM_DeskewVlp32cNanosecondTime(benchmark::State& state) {
  static const std::vector<OusterLike> records = [] {
    std::vector<OusterLike> r;
    for (const ilg::LidarPoint& p : organisedSweep().points) {
      r.push_back({p.x, p.y, p.z, p.intensity, static_cast<uint32_t>(p.time * 1e9), 0, p.ring});
    }
    return r;
  }();
  ilg::PointCloudView v = ilg::PointCloudView::of(records.data(), records.size());
  v.time_offset = static_cast<int>(offsetof(OusterLike, t));
  v.time_type = ilg::PointTimeType::kUint32;
  v.time_scale = 1e-9;
  runDeskew(state, records, v, organisedSweep(), false);
}
// The road users' own motion (road_user_motion.hpp) on the whole dense sweep (the objects stage sees only its
// non-ground part): the 16 cars of the world all tracked as moving at 10 m/s, the worst case of one test per car.
static void BM_RoadUserMotionVlp32cDense16Tracks(benchmark::State& state) {
  static const Sweep sweep = simulatedSweep(false);
  const ilg::PointCloudView view = floatTimeView(sweep);
  std::vector<ilg::TrackedObject> tracks;
  for (int i = 0; i < 16; ++i) {
    ilg::TrackedObject o;
    o.box.centre = {-40.0 + 5.5 * i, i % 2 == 0 ? 3.5 : -3.5};
    o.box.length = 4.5;
    o.box.width = 1.8;
    o.velocity = {10.0, 0.0};
    o.moving = true;
    tracks.push_back(o);
  }
  std::vector<uint8_t> bytes;
  ilg::RoadUserMotionStats stats;
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        ilg::compensateRoadUserMotion(view, tracks, sweep.start, ilg::RoadUserMotionParams(), bytes, &stats).data);
  }
  state.counters["points"] = static_cast<double>(view.count);
  state.counters["moved"] = static_cast<double>(stats.points);
}

BENCHMARK(BM_DeskewVlp32cOrganised)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_RoadUserMotionVlp32cDense16Tracks)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_DeskewVlp32cOrganisedWithCopy)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_DeskewVlp32cDense)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_DeskewVlp32cNanosecondTime)->Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();
