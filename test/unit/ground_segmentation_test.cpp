// Ground segmentation: parameter validation, bad input, layouts (strided, organised, without ring), reuse across
// scans, precision / recall on labelled simulated scans (flat, 6 % grades, crest, sag, camber + kerbs, VLP-16,
// HDL-64E, tilted mount), the ground model, and checks on the real KITTI / nebula scans of the shared data folder.
// Also the PCD / KITTI readers.

#include "interaction_lane_grid/core/perception/ground_segmentation.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <limits>
#include <random>
#include <string>
#include <unordered_set>
#include <vector>

#include "interaction_lane_grid/core/common/errors.hpp"
#include "interaction_lane_grid/core/perception/cloud_io.hpp"
#include "interaction_lane_grid/core/sim/lidar_model.hpp"
#include "interaction_lane_grid/core/sim/lidar_world.hpp"

namespace ilg = interaction_lane_grid::core;
using ilg::BoxObstacle;
using ilg::GroundLabel;
using ilg::GroundModel;
using ilg::GroundSegmentationParams;
using ilg::GroundSegmenter;
using ilg::LidarMount;
using ilg::LidarPoint;
using ilg::LidarSpec;
using ilg::LidarWorld;
using ilg::PointCloudView;
using ilg::PointLabel;
using ilg::PrismObstacle;
using ilg::RoadProfile;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr std::uint8_t kGround = static_cast<std::uint8_t>(GroundLabel::kGround);
constexpr std::uint8_t kNonGround = static_cast<std::uint8_t>(GroundLabel::kNonGround);
constexpr std::uint8_t kInvalid = static_cast<std::uint8_t>(GroundLabel::kInvalid);

// ---------------------------------------------------------------- simulated scenes

/// A street canyon: 20 cars in two lanes (every fifth parked at the kerb), facades 10 m either side. Cars sit on
/// the ground: their bottom is at the lowest ground height under their footprint, so no gap shows road under them.
LidarWorld streetWorld(const GroundModel& ground, bool walls = true) {
  LidarWorld world(ground);
  std::mt19937_64 layout(2024);
  std::uniform_real_distribution<double> jitter(-1.5, 1.5);
  for (int i = 0; i < 20; ++i) {
    BoxObstacle car;
    const bool oncoming = i % 2 == 1;
    car.center_xy = {-60.0 + 6.0 * i + jitter(layout), oncoming ? 1.75 : -1.75};
    if (i % 5 == 0) car.center_xy.y() = oncoming ? 4.6 : -4.6;
    car.yaw_rad = oncoming ? kPi : 0.0;
    car.object_id = i + 1;
    if (std::abs(car.center_xy.x()) < 5.0 && std::abs(car.center_xy.y()) < 3.0) continue;  // the ego's lane
    double z_min = std::numeric_limits<double>::infinity();
    for (double sx : {-0.5, 0.5}) {
      for (double sy : {-0.5, 0.5}) {
        const double cx =
            car.center_xy.x() + sx * car.length_m * std::cos(car.yaw_rad) - sy * car.width_m * std::sin(car.yaw_rad);
        const double cy =
            car.center_xy.y() + sx * car.length_m * std::sin(car.yaw_rad) + sy * car.width_m * std::cos(car.yaw_rad);
        z_min = std::min(z_min, ground.height(cx, cy));
      }
    }
    car.z_bottom_m = z_min - 0.02;
    world.addBox(car);
  }
  if (walls) {  // deep foundations: the facades meet any sloped ground
    world.addPrism(PrismObstacle::wall({-100.0, 10.0}, {100.0, 10.0}, 0.5, 25.0, -10.0, 1001));
    world.addPrism(PrismObstacle::wall({-100.0, -10.0}, {100.0, -10.0}, 0.5, 25.0, -10.0, 1002));
  }
  return world;
}

RoadProfile cityRoad() {
  RoadProfile road;  // 7 m carriageway, 2.5 % camber, 15 cm kerbs, sidewalks up to the facades
  road.centre_line = {{-150.0, 0.0}, {0.0, 0.0}, {150.0, 10.0}};
  return road;
}

/// A ridge across the street at x = 15 m: +4 % up to it, -4 % beyond (sign -1: a sag instead).
GroundModel crestGround(double sign) {
  GroundModel g = GroundModel::flat(sign * 0.6);
  RoadProfile ridge;
  ridge.centre_line = {{15.0, -300.0}, {15.0, 300.0}};
  ridge.half_width_m = 300.0;
  ridge.cross_slope = sign * 0.04;
  ridge.kerb_height_m = 0.0;
  g.addRoad(ridge);
  return g;
}

struct Scene {
  std::string name;
  LidarSpec spec;
  LidarWorld world;
  LidarMount mount;
};

std::vector<Scene> simulatedScenes() {
  std::vector<Scene> scenes;
  const LidarMount zoe = LidarMount::renaultZoeRoof();
  scenes.push_back({"flat street", LidarSpec::vlp32c(), streetWorld(GroundModel::flat()), zoe});
  scenes.push_back({"6% uphill ahead", LidarSpec::vlp32c(), streetWorld(GroundModel::slope(0.06, 0.0)), zoe});
  scenes.push_back({"6% across", LidarSpec::vlp32c(), streetWorld(GroundModel::slope(0.06, 0.5 * kPi)), zoe});
  GroundModel camber;
  camber.addRoad(cityRoad());
  scenes.push_back({"camber + kerbs", LidarSpec::vlp32c(), streetWorld(camber), zoe});
  GroundModel sloped_camber = GroundModel::slope(0.06, 0.3);
  sloped_camber.addRoad(cityRoad());
  scenes.push_back({"6% + camber + kerbs", LidarSpec::vlp32c(), streetWorld(sloped_camber), zoe});
  scenes.push_back({"crest", LidarSpec::vlp32c(), streetWorld(crestGround(1.0)), zoe});
  scenes.push_back({"sag", LidarSpec::vlp32c(), streetWorld(crestGround(-1.0)), zoe});
  scenes.push_back({"VLP-16 camber + kerbs", LidarSpec::vlp16(), streetWorld(camber), zoe});
  scenes.push_back({"HDL-64E camber + kerbs", LidarSpec::hdl64e(), streetWorld(camber), zoe});
  LidarMount tilted = zoe;
  tilted.pitch_rad = 0.05;
  tilted.roll_rad = -0.03;
  scenes.push_back({"tilted mount, camber + kerbs", LidarSpec::vlp32c(), streetWorld(camber), tilted});
  return scenes;
}

std::vector<LidarPoint> scanOf(const Scene& scene, bool organized = false, std::uint64_t seed = 7) {
  std::mt19937_64 rng(seed);
  std::vector<LidarPoint> points;
  ilg::ScanOptions options;
  options.organized = organized;
  ilg::scan(scene.spec, scene.mount.sensorInWorld(ilg::planarPose(0.0, 0.0, 0.0, 0.0)), scene.world, rng, points,
            options);
  return points;
}

PointCloudView viewOf(const std::vector<LidarPoint>& points, bool with_ring = true) {
  PointCloudView v = PointCloudView::of(points.data(), points.size());
  if (with_ring) v.ring_offset = static_cast<int>(offsetof(LidarPoint, ring));
  v.time_offset = static_cast<int>(offsetof(LidarPoint, time));
  return v;
}

GroundSegmentationParams paramsFor(const LidarMount& mount) {
  GroundSegmentationParams p;
  p.sensor_x_m = mount.x_m;
  p.sensor_y_m = mount.y_m;
  p.sensor_height_m = mount.z_m;
  p.sensor_roll_rad = mount.roll_rad;
  p.sensor_pitch_rad = mount.pitch_rad;
  p.sensor_yaw_rad = mount.yaw_rad;
  return p;
}

struct Score {
  double precision = 0.0;
  double recall = 0.0;
  std::size_t truth_ground = 0;
};

/// Precision and recall of the ground label over the points with a truth label (ground vs anything else).
Score score(const std::vector<LidarPoint>& points, const std::vector<std::uint8_t>& labels) {
  std::size_t tp = 0, fp = 0, fn = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (points[i].label == PointLabel::kNone) continue;
    const bool truth = points[i].label == PointLabel::kGround;
    const bool predicted = labels[i] == kGround;
    tp += truth && predicted;
    fp += !truth && predicted;
    fn += truth && !predicted;
  }
  Score s;
  s.precision = tp + fp == 0 ? 0.0 : static_cast<double>(tp) / static_cast<double>(tp + fp);
  s.recall = tp + fn == 0 ? 0.0 : static_cast<double>(tp) / static_cast<double>(tp + fn);
  s.truth_ground = tp + fn;
  return s;
}

std::vector<std::uint8_t> segment(GroundSegmenter& segmenter, const PointCloudView& view) {
  std::vector<std::uint8_t> labels;
  segmenter.segment(view, labels);
  return labels;
}

// ---------------------------------------------------------------- real data helpers

std::string dataDir() { return std::string(ILG_SHARED_DATA_DIR) + "/lidar"; }

bool haveData(const std::string& file) { return std::filesystem::exists(dataDir() + "/" + file); }

/// z = a x + b y + c, fitted by least squares on the points of the annulus within a shrinking band around the
/// previous fit, starting from z = 0 (the base plane). The road dominates the annulus around the car, so this is an
/// estimate of the road plane independent of the segmenter.
Eigen::Vector3d referencePlane(const std::vector<Eigen::Vector3f>& pts, double r_lo, double r_hi) {
  Eigen::Vector3d plane = Eigen::Vector3d::Zero();
  for (double band : {0.5, 0.3, 0.2, 0.15, 0.1}) {
    Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
    Eigen::Vector3d atb = Eigen::Vector3d::Zero();
    for (const auto& p : pts) {
      const double r = std::hypot(p.x(), p.y());
      if (r < r_lo || r > r_hi) continue;
      if (std::abs(p.z() - (plane[0] * p.x() + plane[1] * p.y() + plane[2])) > band) continue;
      const Eigen::Vector3d row(p.x(), p.y(), 1.0);
      ata += row * row.transpose();
      atb += row * p.z();
    }
    plane = ata.ldlt().solve(atb);
  }
  return plane;
}

struct RealChecks {
  std::size_t near = 0, near_ground = 0;      ///< Within 0.2 m of the reference plane.
  std::size_t open = 0, open_ground = 0;      ///< ... and nothing higher than 0.3 m above it within ~0.3-0.6 m.
  std::size_t high = 0, high_non_ground = 0;  ///< More than 0.5 m above the reference plane.
};

/// Checks on the annulus [r_lo, r_hi] around the sensor foot; @p base are base-frame points (the sensor foot at the
/// origin), labels per point.
RealChecks realChecks(const std::vector<Eigen::Vector3f>& base, const std::vector<std::uint8_t>& labels, double r_lo,
                      double r_hi, Eigen::Vector3d* plane_out = nullptr) {
  const Eigen::Vector3d plane = referencePlane(base, r_lo, r_hi);
  if (plane_out != nullptr) *plane_out = plane;
  const auto height = [&](const Eigen::Vector3f& p) {
    return p.z() - (plane[0] * p.x() + plane[1] * p.y() + plane[2]);
  };
  // 0.3 m grid of the cells holding a point higher than 0.3 m: a near-plane point next to one is the foot of
  // something (wall, car, hedge), not open ground.
  const auto key = [](double x, double y) {
    // Shifted as unsigned: a left shift of a negative signed value is undefined (UBSan).
    const auto ix = static_cast<std::uint64_t>(static_cast<std::int64_t>(std::floor(x / 0.3)));
    const auto iy = static_cast<std::uint64_t>(static_cast<std::int64_t>(std::floor(y / 0.3)));
    return static_cast<std::int64_t>((ix << 32) ^ (iy & 0xffffffffu));
  };
  std::unordered_set<std::int64_t> raised;
  for (const auto& p : base) {
    if (std::isfinite(p.x()) && height(p) > 0.3) raised.insert(key(p.x(), p.y()));
  }
  RealChecks c;
  for (std::size_t i = 0; i < base.size(); ++i) {
    const auto& p = base[i];
    if (labels[i] == kInvalid) continue;
    const double r = std::hypot(p.x(), p.y());
    if (r < r_lo || r > r_hi) continue;
    const double h = height(p);
    const bool ground = labels[i] == kGround;
    if (std::abs(h) < 0.2) {
      ++c.near;
      c.near_ground += ground;
      bool open = true;
      for (int dx = -1; dx <= 1 && open; ++dx) {
        for (int dy = -1; dy <= 1 && open; ++dy) open = raised.count(key(p.x() + 0.3 * dx, p.y() + 0.3 * dy)) == 0;
      }
      if (open) {
        ++c.open;
        c.open_ground += ground;
      }
    } else if (h > 0.5) {
      ++c.high;
      c.high_non_ground += !ground;
    }
  }
  return c;
}

double ratio(std::size_t a, std::size_t b) { return b == 0 ? 0.0 : static_cast<double>(a) / static_cast<double>(b); }

/// Base-frame copy of a loaded cloud for a sensor at @p height_m above the base origin, untilted.
std::vector<Eigen::Vector3f> toBase(const ilg::LoadedCloud& cloud, float height_m) {
  std::vector<Eigen::Vector3f> out;
  out.reserve(cloud.points.size());
  for (const auto& p : cloud.points) out.emplace_back(p.x, p.y, p.z + height_m);
  return out;
}

std::string writeFile(const std::string& name, const std::string& bytes) {
  const std::string path = ::testing::TempDir() + "/ilg_gs_" + name;
  std::ofstream(path, std::ios::binary) << bytes;
  return path;
}

template <typename T>
void append(std::string* bytes, T v) {
  bytes->append(reinterpret_cast<const char*>(&v), sizeof(v));
}

}  // namespace

// ---------------------------------------------------------------- parameters

TEST(GroundSegmentationParams, DefaultsAreValidAndMatchTheZoeMount) {
  const GroundSegmentationParams p;
  EXPECT_NO_THROW(p.validate());
  const Eigen::Isometry3d t = p.sensorToBase();
  EXPECT_TRUE(t.isApprox(LidarMount::renaultZoeRoof().baseToSensor(), 1e-12));
  EXPECT_DOUBLE_EQ(t.translation().z(), 1.85);
}

TEST(GroundSegmentationParams, TiltedMountMatchesLidarMount) {
  GroundSegmentationParams p;
  p.sensor_roll_rad = 0.02;
  p.sensor_pitch_rad = -0.04;
  p.sensor_yaw_rad = 0.1;
  LidarMount m;
  m.roll_rad = 0.02;
  m.pitch_rad = -0.04;
  m.yaw_rad = 0.1;
  EXPECT_TRUE(p.sensorToBase().isApprox(m.baseToSensor(), 1e-12));
}

TEST(GroundSegmentationParams, ValidateNamesTheBadField) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  struct Case {
    const char* field;
    std::function<void(GroundSegmentationParams&)> spoil;
  };
  const std::vector<Case> cases = {
      {"sensor_x_m", [&](auto& p) { p.sensor_x_m = nan; }},
      {"sensor_y_m", [&](auto& p) { p.sensor_y_m = INFINITY; }},
      {"sensor_height_m", [](auto& p) { p.sensor_height_m = 0.0; }},
      {"sensor_roll_rad", [](auto& p) { p.sensor_roll_rad = 1.0; }},
      {"sensor_pitch_rad", [](auto& p) { p.sensor_pitch_rad = -1.0; }},
      {"sensor_yaw_rad", [&](auto& p) { p.sensor_yaw_rad = nan; }},
      {"min_range_m", [](auto& p) { p.min_range_m = -1.0; }},
      {"max_range_m", [](auto& p) { p.max_range_m = 0.5; }},
      {"sectors", [](auto& p) { p.sectors = 4; }},
      {"min_bin_length_m", [](auto& p) { p.min_bin_length_m = 0.0; }},
      {"bin_growth", [](auto& p) { p.bin_growth = 2.0; }},
      {"band_above_m", [](auto& p) { p.band_above_m = 0.0; }},
      {"band_below_m", [](auto& p) { p.band_below_m = -0.1; }},
      {"band_growth", [](auto& p) { p.band_growth = -0.01; }},
      {"lowest_points", [](auto& p) { p.lowest_points = 0; }},
      {"seed_band_m", [&](auto& p) { p.seed_band_m = nan; }},
      {"inlier_band_m", [](auto& p) { p.inlier_band_m = 0.0; }},
      {"regularization_m", [](auto& p) { p.regularization_m = -1.0; }},
      {"max_slope", [](auto& p) { p.max_slope = 0.0; }},
      {"max_slope_change", [](auto& p) { p.max_slope_change = 0.0; }},
      {"min_ground_points", [](auto& p) { p.min_ground_points = 0; }},
      {"neighbour_step_m", [](auto& p) { p.neighbour_step_m = 0.0; }},
      {"pillar_subsectors", [](auto& p) { p.pillar_subsectors = 0; }},
      {"pillar_length_m", [](auto& p) { p.pillar_length_m = 0.01; }},
      {"pillar_step_m", [](auto& p) { p.pillar_step_m = 0.0; }},
      {"pillar_cap_m", [](auto& p) { p.pillar_cap_m = -2.0; }},
      {"ground_threshold_m", [](auto& p) { p.ground_threshold_m = 0.0; }},
  };
  for (const auto& c : cases) {
    GroundSegmentationParams p;
    c.spoil(p);
    try {
      p.validate();
      ADD_FAILURE() << c.field << ": no throw";
    } catch (const ilg::InvalidArgument& e) {
      EXPECT_NE(std::string(e.what()).find(c.field), std::string::npos) << e.what();
    }
    EXPECT_THROW(GroundSegmenter{p}, ilg::InvalidArgument) << c.field;
  }
}

TEST(GroundSegmenter, SetParamsRejectsAndKeepsTheOldOnes) {
  GroundSegmenter segmenter;
  GroundSegmentationParams bad;
  bad.sectors = 1;
  EXPECT_THROW(segmenter.setParams(bad), ilg::InvalidArgument);
  EXPECT_EQ(segmenter.sectors(), 180u);
  GroundSegmentationParams fine;
  fine.sectors = 90;
  segmenter.setParams(fine);
  EXPECT_EQ(segmenter.sectors(), 90u);
  EXPECT_EQ(segmenter.cells().size(), segmenter.rangeBins() * 90u);
}

// ---------------------------------------------------------------- bad input

TEST(GroundSegmenter, EmptyCloudGivesEmptyResult) {
  GroundSegmenter segmenter;
  std::vector<std::uint8_t> labels(5, 7);
  PointCloudView empty;  // null data, count 0: fine
  const auto& stats = segmenter.segment(empty, labels);
  EXPECT_TRUE(labels.empty());
  EXPECT_EQ(stats.points, 0u);
  EXPECT_EQ(stats.ground + stats.non_ground + stats.invalid(), 0u);
  EXPECT_DOUBLE_EQ(segmenter.heightAboveGround(5.0, 0.0, 1.0), 1.0);  // the flat base plane
}

TEST(GroundSegmenter, RejectsNullDataSmallStrideAndBadOffsets) {
  GroundSegmenter segmenter;
  std::vector<std::uint8_t> labels(3, 9);
  PointCloudView v;
  v.count = 3;
  v.stride = 16;
  EXPECT_THROW(segmenter.segment(v, labels), ilg::InvalidArgument);  // null data with count > 0
  const std::vector<float> buf(64, 1.0f);
  v.data = reinterpret_cast<const std::uint8_t*>(buf.data());
  v.stride = 8;
  EXPECT_THROW(segmenter.segment(v, labels), ilg::InvalidArgument);  // stride < 12
  v.stride = 12;
  v.z_offset = 12;
  EXPECT_THROW(segmenter.segment(v, labels), ilg::InvalidArgument);  // z outside the record
  v.z_offset = 8;
  v.ring_offset = 11;
  EXPECT_THROW(segmenter.segment(v, labels), ilg::InvalidArgument);  // ring outside the record
  v.ring_offset = -1;
  Eigen::Isometry3d bad = Eigen::Isometry3d::Identity();
  bad.translation().x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(segmenter.segment(v, bad, labels), ilg::InvalidArgument);
  EXPECT_EQ(labels, std::vector<std::uint8_t>(3, 9));  // untouched on throw
  EXPECT_NO_THROW(segmenter.segment(v, labels));
  EXPECT_EQ(labels.size(), 3u);
}

TEST(GroundSegmenter, NonFinitePointsAreInvalidAndDoNotDisturbTheRest) {
  const Scene scene = simulatedScenes()[3];  // camber + kerbs
  const std::vector<LidarPoint> clean = scanOf(scene);
  GroundSegmenter segmenter(paramsFor(scene.mount));
  const std::vector<std::uint8_t> expected = segment(segmenter, viewOf(clean));

  // Every 7th point is followed by a NaN / +inf / -inf point.
  std::vector<LidarPoint> dirty;
  std::vector<std::size_t> original_index;
  const float bad[] = {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity(),
                       -std::numeric_limits<float>::infinity()};
  std::size_t inserted = 0;
  for (std::size_t i = 0; i < clean.size(); ++i) {
    dirty.push_back(clean[i]);
    original_index.push_back(i);
    if (i % 7 == 0) {
      LidarPoint p = clean[i];
      (inserted % 3 == 0 ? p.x : inserted % 3 == 1 ? p.y : p.z) = bad[inserted % 3];
      dirty.push_back(p);
      original_index.push_back(std::numeric_limits<std::size_t>::max());
      ++inserted;
    }
  }
  std::vector<std::uint8_t> labels;
  const auto& stats = segmenter.segment(viewOf(dirty), labels);
  EXPECT_EQ(stats.non_finite, inserted);
  ASSERT_EQ(labels.size(), dirty.size());
  std::size_t mismatches = 0;
  for (std::size_t k = 0; k < dirty.size(); ++k) {
    if (original_index[k] == std::numeric_limits<std::size_t>::max()) {
      EXPECT_EQ(labels[k], kInvalid);
    } else {
      mismatches += labels[k] != expected[original_index[k]];
    }
  }
  EXPECT_EQ(mismatches, 0u);
}

TEST(GroundSegmenter, OutOfRangePointsAreInvalid) {
  GroundSegmentationParams p;
  p.min_range_m = 2.0;
  p.max_range_m = 50.0;
  GroundSegmenter segmenter(p);
  const std::vector<LidarPoint> pts = {
      {1.0f, 0.5f, -1.0f}, {10.0f, 0.0f, -1.85f}, {60.0f, 0.0f, -1.85f}, {0.0f, 0.0f, 0.0f}, {30.0f, 5.0f, -1.8f}};
  std::vector<std::uint8_t> labels;
  const auto& stats = segmenter.segment(viewOf(pts, false), labels);
  EXPECT_EQ(labels, (std::vector<std::uint8_t>{kInvalid, kGround, kInvalid, kInvalid, kGround}));
  EXPECT_EQ(stats.out_of_range, 3u);
  EXPECT_EQ(stats.non_finite, 0u);
  EXPECT_EQ(stats.ground, 2u);
}

// ---------------------------------------------------------------- layouts and reuse

TEST(GroundSegmenter, OrganisedScanMatchesDenseScan) {
  const Scene scene = simulatedScenes()[0];
  const std::vector<LidarPoint> dense = scanOf(scene, false);
  const std::vector<LidarPoint> organised = scanOf(scene, true);  // same draws: same returns, plus NaN misses
  ASSERT_EQ(organised.size(), scene.spec.raysPerScan());
  GroundSegmenter segmenter(paramsFor(scene.mount));
  const auto dense_labels = segment(segmenter, viewOf(dense));
  std::vector<std::uint8_t> labels;
  const auto& stats = segmenter.segment(viewOf(organised), labels);
  EXPECT_EQ(stats.non_finite, organised.size() - dense.size());
  std::vector<std::uint8_t> valid;
  for (std::size_t i = 0; i < organised.size(); ++i) {
    if (std::isnan(organised[i].x)) {
      EXPECT_EQ(labels[i], kInvalid);
    } else {
      valid.push_back(labels[i]);
    }
  }
  EXPECT_EQ(valid, dense_labels);
}

TEST(GroundSegmenter, RingIsOnlyForStatisticsAndAStridedBufferReadsTheSame) {
  const Scene scene = simulatedScenes()[3];
  const std::vector<LidarPoint> pts = scanOf(scene);
  GroundSegmenter segmenter(paramsFor(scene.mount));
  std::vector<std::uint8_t> with_ring;
  const auto stats = segmenter.segment(viewOf(pts, true), with_ring);
  ASSERT_EQ(stats.ground_per_ring.size(), scene.spec.rings());
  std::size_t per_ring_total = 0;
  for (auto c : stats.ground_per_ring) per_ring_total += c;
  EXPECT_EQ(per_ring_total, stats.ground);
  EXPECT_EQ(stats.ground_per_ring.back(), 0u);  // +15 deg never sees the road

  const auto without_ring = segment(segmenter, viewOf(pts, false));
  EXPECT_EQ(without_ring, with_ring);
  EXPECT_TRUE(segmenter.stats().ground_per_ring.empty());

  // A PointCloud2-like buffer: point_step 32, x y z at 0 4 8, intensity at 16, ring at 20, time at 24.
  std::vector<std::uint8_t> buffer(pts.size() * 32, 0);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    std::memcpy(&buffer[32 * i + 0], &pts[i].x, 4);
    std::memcpy(&buffer[32 * i + 4], &pts[i].y, 4);
    std::memcpy(&buffer[32 * i + 8], &pts[i].z, 4);
    std::memcpy(&buffer[32 * i + 16], &pts[i].intensity, 4);
    std::memcpy(&buffer[32 * i + 20], &pts[i].ring, 2);
    std::memcpy(&buffer[32 * i + 24], &pts[i].time, 4);
  }
  PointCloudView v;
  v.data = buffer.data();
  v.count = pts.size();
  v.stride = 32;
  v.ring_offset = 20;
  v.time_offset = 24;
  v.intensity_offset = 16;
  EXPECT_EQ(segment(segmenter, v), with_ring);
}

TEST(GroundSegmenter, ReuseAcrossScansKeepsNoStateAndNoReallocation) {
  const std::vector<Scene> scenes = simulatedScenes();
  const std::vector<LidarPoint> a = scanOf(scenes[0]);
  const std::vector<LidarPoint> b = scanOf(scenes[4]);
  GroundSegmenter fresh(paramsFor(scenes[0].mount));
  const auto a_labels = segment(fresh, viewOf(a));

  GroundSegmenter reused(paramsFor(scenes[0].mount));
  std::vector<std::uint8_t> labels;
  reused.segment(viewOf(b), labels);
  reused.segment(viewOf(a), labels);
  const std::uint8_t* data = labels.data();
  EXPECT_EQ(labels, a_labels);
  reused.segment(viewOf(a), labels);
  EXPECT_EQ(labels.data(), data);  // resized to the same size: no reallocation
  EXPECT_EQ(labels, a_labels);
}

TEST(GroundSegmenter, Avx2AndSse2BinningGiveTheSameLabelsAndModel) {
  // The binning pass and the per-cell passes (z range, fit candidates, classification) have AVX2 paths (taken when
  // the CPU has AVX2) and SSE2 ones; both must give the same cells, pillars, feet and so the same labels and ground
  // model, bit for bit. ILG_GROUND_SEGMENTATION_NO_AVX2 forces SSE2 (on a CPU without AVX2 this compares SSE2 with
  // itself). Cells of every size occur, so the eight-point groups' partial tails are covered.
  const auto bitsOf = [](const GroundSegmenter& g) {
    std::vector<std::uint8_t> bytes;
    for (const ilg::GroundCell& c : g.cells()) {
      const auto* p = reinterpret_cast<const std::uint8_t*>(&c);
      bytes.insert(bytes.end(), p, p + 3 * sizeof(float));
      bytes.push_back(static_cast<std::uint8_t>(c.state));
    }
    return bytes;
  };
  const std::vector<Scene> scenes = simulatedScenes();
  for (std::size_t k = 0; k < scenes.size(); ++k) {
    std::vector<LidarPoint> pts = scanOf(scenes[k], k % 2 == 1);  // every other scene organised (NaN misses)
    pts.resize(pts.size() - 5);  // not a multiple of 8: the tail goes through the SSE2 / scalar code
    pts[3].z = std::numeric_limits<float>::infinity();
    pts[9].x = 0.1f;  // too near
    pts[9].y = 0.0f;
    pts[9].z = 0.0f;
    for (bool ring : {false, true}) {
      GroundSegmenter avx2(paramsFor(scenes[k].mount)), sse2(paramsFor(scenes[k].mount));
      std::vector<std::uint8_t> a, b;
      const ilg::GroundSegmentationStats sa = avx2.segment(viewOf(pts, ring), a);
      ::setenv("ILG_GROUND_SEGMENTATION_NO_AVX2", "1", 1);
      const ilg::GroundSegmentationStats sb = sse2.segment(viewOf(pts, ring), b);
      ::unsetenv("ILG_GROUND_SEGMENTATION_NO_AVX2");
      EXPECT_EQ(a, b) << scenes[k].name;
      EXPECT_EQ(bitsOf(avx2), bitsOf(sse2)) << scenes[k].name;
      EXPECT_EQ(sa.non_finite, sb.non_finite) << scenes[k].name;
      EXPECT_EQ(sa.out_of_range, sb.out_of_range) << scenes[k].name;
      EXPECT_GE(sa.non_finite, 1u) << scenes[k].name;
      EXPECT_GE(sa.out_of_range, 1u) << scenes[k].name;
      EXPECT_EQ(sa.ground_per_ring, sb.ground_per_ring) << scenes[k].name;
      EXPECT_GT(sa.ground, 1000u) << scenes[k].name;
    }
  }
}

// ---------------------------------------------------------------- accuracy on simulated scans

TEST(GroundSegmenter, PrecisionAndRecallOnSimulatedScenes) {
  for (const Scene& scene : simulatedScenes()) {
    const std::vector<LidarPoint> pts = scanOf(scene);
    GroundSegmenter segmenter(paramsFor(scene.mount));
    const auto labels = segment(segmenter, viewOf(pts));
    const Score s = score(pts, labels);
    std::cout << "[ scene    ] " << scene.name << ": " << pts.size() << " points, " << s.truth_ground
              << " ground, precision " << s.precision << ", recall " << s.recall << ", " << segmenter.stats().time_ms
              << " ms\n";
    EXPECT_GT(s.truth_ground, 2000u) << scene.name;
    EXPECT_GE(s.precision, 0.97) << scene.name;
    EXPECT_GE(s.recall, 0.97) << scene.name;
    EXPECT_EQ(segmenter.stats().ground + segmenter.stats().non_ground + segmenter.stats().invalid(), pts.size());
  }
}

TEST(GroundSegmenter, TheScenesDefeatAFlatThreshold) {
  // The bar above is not met by "z < 0.2 m in the base frame": the scenes need the fitted model.
  const std::vector<Scene> scenes = simulatedScenes();
  for (std::size_t k : {1u, 4u, 5u}) {  // 6 % ahead, 6 % + camber, crest
    const std::vector<LidarPoint> pts = scanOf(scenes[k]);
    const Eigen::Isometry3d t = scenes[k].mount.baseToSensor();
    std::vector<std::uint8_t> naive(pts.size());
    for (std::size_t i = 0; i < pts.size(); ++i) {
      naive[i] = (t * Eigen::Vector3d(pts[i].x, pts[i].y, pts[i].z)).z() <= 0.2 ? kGround : kNonGround;
    }
    const Score s = score(pts, naive);
    EXPECT_TRUE(s.precision < 0.97 || s.recall < 0.97) << scenes[k].name;
  }
}

TEST(GroundSegmenter, KerbsAndSidewalksStayGround) {
  const Scene scene = simulatedScenes()[3];
  const std::vector<LidarPoint> pts = scanOf(scene);
  GroundSegmenter segmenter(paramsFor(scene.mount));
  const auto labels = segment(segmenter, viewOf(pts));
  const RoadProfile road = cityRoad();
  const Eigen::Isometry3d t = scene.mount.baseToSensor();  // base = world here
  std::size_t sidewalk = 0, sidewalk_ground = 0, kerb = 0, kerb_ground = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    if (pts[i].label != PointLabel::kGround) continue;
    const Eigen::Vector3d w = t * Eigen::Vector3d(pts[i].x, pts[i].y, pts[i].z);
    const double d = ilg::distanceToPolyline(road.centre_line, w.head<2>());
    if (std::abs(d - road.half_width_m) < 0.03) {
      ++kerb;
      kerb_ground += labels[i] == kGround;
    } else if (d > road.half_width_m + 0.3 && d < 9.0) {
      ++sidewalk;
      sidewalk_ground += labels[i] == kGround;
    }
  }
  std::cout << "[ kerb     ] sidewalk " << sidewalk << " points, " << ratio(sidewalk_ground, sidewalk)
            << " ground; kerb faces " << kerb << ", " << ratio(kerb_ground, kerb) << " ground\n";
  EXPECT_GT(sidewalk, 500u);
  EXPECT_GE(ratio(sidewalk_ground, sidewalk), 0.97);
  EXPECT_GE(ratio(kerb_ground, kerb), 0.9);
}

TEST(GroundSegmenter, GroundModelFollowsTheTrueSurface) {
  const Scene scene = simulatedScenes()[4];  // 6 % + camber + kerbs
  const std::vector<LidarPoint> pts = scanOf(scene);
  GroundSegmenter segmenter(paramsFor(scene.mount));
  segment(segmenter, viewOf(pts));
  const Eigen::Isometry3d t = scene.mount.baseToSensor();
  std::size_t checked = 0, close = 0, roofs = 0, roofs_high = 0;
  for (const LidarPoint& p : pts) {
    const Eigen::Vector3d w = t * Eigen::Vector3d(p.x, p.y, p.z);
    if (p.label == PointLabel::kGround && std::hypot(w.x(), w.y()) < 40.0) {
      ++checked;  // height of the true surface point under the model
      close += std::abs(segmenter.heightAboveGround(w.x(), w.y(), scene.world.groundHeight(w.x(), w.y()))) < 0.1;
    }
    if (p.label == PointLabel::kRoadUser && w.z() - scene.world.groundHeight(w.x(), w.y()) > 1.3) {
      ++roofs;
      roofs_high += segmenter.heightAboveGround(w.x(), w.y(), w.z()) > 1.0;
    }
  }
  EXPECT_GT(checked, 3000u);
  EXPECT_GE(ratio(close, checked), 0.97);
  EXPECT_GT(roofs, 100u);
  EXPECT_GE(ratio(roofs_high, roofs), 0.97);
  // A fitted cell and the accessors agree.
  const std::size_t cell = segmenter.cellIndex(10.0, 0.0);
  EXPECT_NEAR(segmenter.groundHeight(10.0, 0.0), segmenter.cells()[cell].height(10.0, 0.0), 1e-9);
  EXPECT_NEAR(segmenter.groundHeight(10.0, 0.0), scene.world.groundHeight(10.0, 0.0), 0.1);
}

// ---------------------------------------------------------------- real scans

TEST(GroundSegmenterReal, KittiHdl64e) {
  if (!haveData("kitti_patchworkpp_000000.bin")) GTEST_SKIP() << "no KITTI scans in " << dataDir();
  GroundSegmentationParams p;  // KITTI velodyne frame (x forward, z up), sensor ~1.73 m above the road
  p.sensor_x_m = 0.0;
  p.sensor_height_m = 1.73;
  GroundSegmenter segmenter(p);
  for (int k = 0; k <= 5; ++k) {
    const std::string file = "kitti_patchworkpp_00000" + std::to_string(k) + ".bin";
    if (!haveData(file)) continue;
    const ilg::LoadedCloud cloud = ilg::readKittiBin(dataDir() + "/" + file);
    ASSERT_GT(cloud.points.size(), 100000u);
    std::vector<std::uint8_t> labels;
    const auto& stats = segmenter.segment(cloud.view(), labels);
    const std::vector<Eigen::Vector3f> base = toBase(cloud, 1.73f);
    Eigen::Vector3d plane;
    const RealChecks near_car = realChecks(base, labels, 5.0, 20.0, &plane);
    const RealChecks far = realChecks(base, labels, 20.0, 40.0);
    std::cout << "[ kitti    ] " << file << ": ground fraction " << stats.groundFraction() << ", near-plane "
              << ratio(near_car.near_ground, near_car.near) << " ground, open ground "
              << ratio(near_car.open_ground, near_car.open) << " (" << near_car.open << " pts), >0.5 m "
              << ratio(near_car.high_non_ground, near_car.high) << " non-ground (" << near_car.high
              << " pts); 20-40 m >0.5 m " << ratio(far.high_non_ground, far.high) << "; plane z = " << plane[0]
              << " x + " << plane[1] << " y + " << plane[2] << "; " << stats.time_ms << " ms\n";
    EXPECT_LT(std::abs(plane[2]), 0.15) << file;  // the mounting height is right: road at z ~ 0
    EXPECT_GT(near_car.open, 20000u) << file;
    EXPECT_GE(ratio(near_car.open_ground, near_car.open), 0.99) << file;  // open road and sidewalk near the car
    EXPECT_GE(ratio(near_car.near_ground, near_car.near), 0.9) << file;   // incl. the feet of walls and cars
    EXPECT_GT(near_car.high, 10000u) << file;
    EXPECT_GE(ratio(near_car.high_non_ground, near_car.high), 0.98) << file;  // cars, walls, poles
    EXPECT_GE(ratio(far.high_non_ground, far.high), 0.97) << file;
    EXPECT_GT(stats.groundFraction(), 0.35) << file;
    EXPECT_LT(stats.groundFraction(), 0.75) << file;
  }
}

TEST(GroundSegmenterReal, NebulaVlp32) {
  const std::string file = "nebula_vlp32_1713492677464078412.pcd";
  if (!haveData(file)) GTEST_SKIP() << "no " << file << " in " << dataDir();
  const ilg::LoadedCloud cloud = ilg::readPcd(dataDir() + "/" + file);
  ASSERT_EQ(cloud.points.size(), 26216u);  // header: x y z only, front 180 degrees
  EXPECT_FALSE(cloud.has_ring);
  // The floor lies ~0.3 m below this sensor (a low mount, read off the data: the ground rings are 0.43 m apart
  // near the sensor and the densest z level is -0.3 m).
  GroundSegmentationParams p;
  p.sensor_x_m = 0.0;
  p.sensor_height_m = 0.3;
  p.min_range_m = 0.3;
  GroundSegmenter segmenter(p);
  std::vector<std::uint8_t> labels;
  const auto& stats = segmenter.segment(cloud.view(), labels);
  const RealChecks c = realChecks(toBase(cloud, 0.3f), labels, 1.0, 10.0);
  std::cout << "[ vlp32    ] ground fraction " << stats.groundFraction() << ", open floor "
            << ratio(c.open_ground, c.open) << " (" << c.open << " pts), near-plane " << ratio(c.near_ground, c.near)
            << ", >0.5 m " << ratio(c.high_non_ground, c.high) << " non-ground (" << c.high << " pts)\n";
  EXPECT_GT(c.open, 3000u);
  EXPECT_GE(ratio(c.open_ground, c.open), 0.99);
  EXPECT_GT(c.high, 1000u);
  EXPECT_GE(ratio(c.high_non_ground, c.high), 0.98);
}

TEST(GroundSegmenterReal, NebulaVlp16IndoorWithoutFloor) {
  const std::string file = "nebula_vlp16_1673400472138016708.pcd";
  if (!haveData(file)) GTEST_SKIP() << "no " << file << " in " << dataDir();
  const ilg::LoadedCloud cloud = ilg::readPcd(dataDir() + "/" + file);
  ASSERT_EQ(cloud.points.size(), 14831u);
  ASSERT_TRUE(cloud.has_ring);       // the "channel" field (uint16)
  ASSERT_TRUE(cloud.has_intensity);  // uint8 in the file
  // A room seen from a desk: walls and furniture, no floor return at all (the lowest point is 0.71 m below the
  // sensor, on a wall). With the car's mount, nothing may become ground.
  GroundSegmenter segmenter;
  std::vector<std::uint8_t> labels;
  const auto& stats = segmenter.segment(cloud.view(), labels);
  std::cout << "[ vlp16    ] ground fraction " << stats.groundFraction() << ", " << stats.invalid() << " invalid\n";
  EXPECT_LE(stats.groundFraction(), 0.01);
  EXPECT_EQ(stats.ground_per_ring.size(), 16u);  // channels 1..15
}

// ---------------------------------------------------------------- cloud files

TEST(CloudIo, ReadsAsciiPcdWithIntensityRingTimeAndNan) {
  const std::string path = writeFile("ascii.pcd",
                                     "# .PCD v0.7 - Point Cloud Data file format\n"
                                     "VERSION 0.7\n"
                                     "FIELDS x y z intensity ring time\n"
                                     "SIZE 4 4 4 4 2 4\n"
                                     "TYPE F F F F U F\n"
                                     "COUNT 1 1 1 1 1 1\n"
                                     "WIDTH 3\n"
                                     "HEIGHT 1\n"
                                     "VIEWPOINT 0 0 0 1 0 0 0\n"
                                     "POINTS 3\n"
                                     "DATA ascii\n"
                                     "1.5 -2 0.25 17 3 0.01\n"
                                     "nan nan nan 0 4 0.02\n"
                                     "4 5 6 255 31 0.099\n");
  const ilg::LoadedCloud c = ilg::readPcd(path);
  ASSERT_EQ(c.points.size(), 3u);
  EXPECT_TRUE(c.has_intensity && c.has_ring && c.has_time);
  EXPECT_FLOAT_EQ(c.points[0].x, 1.5f);
  EXPECT_FLOAT_EQ(c.points[0].y, -2.0f);
  EXPECT_FLOAT_EQ(c.points[0].intensity, 17.0f);
  EXPECT_EQ(c.points[0].ring, 3);
  EXPECT_FLOAT_EQ(c.points[0].time, 0.01f);
  EXPECT_TRUE(std::isnan(c.points[1].x));
  EXPECT_EQ(c.points[2].ring, 31);
  const PointCloudView v = c.view();
  EXPECT_EQ(v.count, 3u);
  EXPECT_TRUE(v.hasRing() && v.hasTime());
  EXPECT_EQ(v.ring(2), 31);
  EXPECT_FLOAT_EQ(v.z(2), 6.0f);
  EXPECT_FLOAT_EQ(v.time(2), 0.099f);
}

TEST(CloudIo, ReadsBinaryPcdWithMixedTypesAndPadding) {
  // x as F8, an ignored 4-byte padding array, uint8 intensity, uint16 channel, int16 extra, y z as F4.
  std::string bytes =
      "VERSION 0.7\nFIELDS x _ intensity channel extra y z\nSIZE 8 1 1 2 2 4 4\nTYPE F U U U I F F\n"
      "COUNT 1 4 1 1 1 1 1\nWIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA binary\n";
  for (int i = 0; i < 2; ++i) {
    append(&bytes, 10.0 + i);
    append(&bytes, std::uint32_t{0xdeadbeef});
    append(&bytes, static_cast<std::uint8_t>(200 + i));
    append(&bytes, static_cast<std::uint16_t>(7 + i));
    append(&bytes, static_cast<std::int16_t>(-5));
    append(&bytes, -1.0f - static_cast<float>(i));
    append(&bytes, 0.5f);
  }
  const ilg::LoadedCloud c = ilg::readPcd(writeFile("binary.pcd", bytes));
  ASSERT_EQ(c.points.size(), 2u);
  EXPECT_TRUE(c.has_intensity && c.has_ring);
  EXPECT_FALSE(c.has_time);
  EXPECT_FLOAT_EQ(c.points[1].x, 11.0f);
  EXPECT_FLOAT_EQ(c.points[1].y, -2.0f);
  EXPECT_FLOAT_EQ(c.points[1].z, 0.5f);
  EXPECT_FLOAT_EQ(c.points[1].intensity, 201.0f);
  EXPECT_EQ(c.points[1].ring, 8);
  EXPECT_EQ(c.view().ring_offset, static_cast<int>(offsetof(ilg::CloudPoint, ring)));
}

TEST(CloudIo, BadFilesThrowNamingThePath) {
  const auto expectError = [](const std::string& path, const std::string& what) {
    try {
      ilg::readCloud(path);
      ADD_FAILURE() << path << ": no throw";
    } catch (const ilg::Error& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(path), std::string::npos) << msg;
      EXPECT_NE(msg.find(what), std::string::npos) << msg;
    }
  };
  const std::string header = "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nHEIGHT 1\nPOINTS 2\n";
  expectError(::testing::TempDir() + "/ilg_gs_missing.pcd", "cannot open");
  expectError(writeFile("truncated.pcd", header + "DATA binary\n" + std::string(20, '\0')), "truncated");
  expectError(writeFile("noz.pcd", "FIELDS x y\nSIZE 4 4\nTYPE F F\nWIDTH 1\nPOINTS 1\nDATA ascii\n1 2\n"), "lacks x");
  expectError(writeFile("compressed.pcd", header + "DATA binary_compressed\n"), "binary_compressed");
  expectError(writeFile("sizes.pcd", "FIELDS x y z\nSIZE 4 4\nTYPE F F F\nWIDTH 1\nDATA ascii\n1 2 3\n"), "SIZE");
  expectError(writeFile("points.pcd", "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nPOINTS 3\nDATA ascii\n"),
              "POINTS");
  expectError(writeFile("short.pcd", header + "DATA ascii\n1 2 3\n4 5\n"), "file ends early");
  expectError(writeFile("junk.pcd", header + "DATA ascii\n1 2 3\n4 x 6\n"), "not a number");
  expectError(writeFile("nodata.pcd", header), "DATA");
  expectError(writeFile("odd.bin", std::string(20, '\0')), "multiple of 16");
  expectError(writeFile("cloud.xyz", "1 2 3\n"), "unknown extension");
}

TEST(CloudIo, ReadsKittiBin) {
  std::string bytes;
  for (float v : {1.0f, 2.0f, 3.0f, 0.5f, -4.0f, 5.0f, -1.5f, 0.25f}) append(&bytes, v);
  const ilg::LoadedCloud c = ilg::readCloud(writeFile("scan.bin", bytes));
  ASSERT_EQ(c.points.size(), 2u);
  EXPECT_TRUE(c.has_intensity);
  EXPECT_FALSE(c.has_ring);
  EXPECT_FLOAT_EQ(c.points[1].x, -4.0f);
  EXPECT_FLOAT_EQ(c.points[1].z, -1.5f);
  EXPECT_FLOAT_EQ(c.points[1].intensity, 0.25f);
  EXPECT_EQ(c.view().ring_offset, -1);
}

TEST(CloudIo, RealFileHeaders) {
  if (!haveData("nebula_vlp16_1673400472138016708.pcd")) GTEST_SKIP() << "no nebula scans in " << dataDir();
  const ilg::LoadedCloud vlp16 = ilg::readPcd(dataDir() + "/nebula_vlp16_1673400472138016708.pcd");
  EXPECT_EQ(vlp16.width, 14831u);
  EXPECT_EQ(vlp16.height, 1u);
  std::uint16_t lo = 65535, hi = 0;
  for (const auto& p : vlp16.points) {
    lo = std::min(lo, p.ring);
    hi = std::max(hi, p.ring);
  }
  EXPECT_GE(lo, 0);
  EXPECT_LE(hi, 15);
  // The decoder's own fields agree with x, y, z: distance = |p| for the first point.
  const auto& p0 = vlp16.points[0];
  EXPECT_NEAR(std::sqrt(p0.x * p0.x + p0.y * p0.y + p0.z * p0.z), 0.966, 1e-3);
}
