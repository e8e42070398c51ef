// Fuzz target: the grid characterizer's message inputs, decoded into the core types the nodelet hands over: the
// occupancy grid (origin, resolution, width, height, data: the nodelet casts the message's uint32 sizes to int), the
// field-of-view polygon, the tracked objects and the characterizer parameters (occupied_min_area and the blockers'
// and road-user classes' numbers at the input's end), in one unstamped frame or up to three stamped ones. The AOI comes
// from a built-in case-study map at its demo pose (the map and AOI are fixed per input: the lane-map side is the OSM
// target's).

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "interaction_lane_grid/core/aoi/area_of_interest.hpp"
#include "interaction_lane_grid/core/case_study/case_study_maps.hpp"
#include "interaction_lane_grid/core/common/errors.hpp"
#include "interaction_lane_grid/core/grid/lane_grid.hpp"
#include "interaction_lane_grid/core/map/routing.hpp"
#include "targets.hpp"

namespace ilg_fuzz {
namespace {

namespace core = interaction_lane_grid::core;

constexpr uint64_t kMaxGridCells = 1u << 22;  // 4 M cells: a 400 m square at 0.2 m
constexpr int kAoiVariants = 2;

struct Case {
  core::LaneMap map;
  core::AreaOfInterest aoi[kAoiVariants];
  core::Point2 ego{0.0, 0.0};
  double yaw = 0.0;
};

// The three case studies at their demo poses, with the default AOI and one with growing cells and a longer tail.
const std::vector<std::unique_ptr<Case>>& cases() {
  static const std::vector<std::unique_ptr<Case>> all = [] {
    std::vector<std::unique_ptr<Case>> out;
    for (core::CaseStudy which : core::allCaseStudies()) {
      auto c = std::make_unique<Case>();
      c->map = core::loadLaneMapFromString(core::caseStudyMapXml(which), {}, core::caseStudyName(which));
      const core::CaseStudyDemo demo = core::caseStudyDemo(which);
      c->ego = core::Point2(demo.x, demo.y);
      c->yaw = demo.yaw;
      const auto m = c->map.matchPose(c->ego, c->yaw);
      const auto route = core::planRoute(c->map, m->lane, demo.goal_lanelet_id, {}, m->s);
      core::AoiParams grown;
      grown.cell_growth = 0.5;
      grown.behind = 40.0;
      c->aoi[0] = core::computeAreaOfInterest(c->map, *route, c->ego, c->yaw, 5.0);
      c->aoi[1] = core::computeAreaOfInterest(c->map, *route, c->ego, c->yaw, 5.0, grown);
      out.push_back(std::move(c));
    }
    return out;
  }();
  return all;
}

// Sizes as the message gives them: small most of the time, any uint32 (cast to int, as the nodelet does) on request.
int gridSize(ByteReader& in) {
  const uint8_t tag = in.u8();
  return tag < 224 ? static_cast<int>(in.below(1025)) : static_cast<int>(in.u32());
}

core::CharacterizerParams decodeParams(ByteReader& in) {
  core::CharacterizerParams p;
  if (!in.boolean()) return p;
  p.occupied_threshold = static_cast<int8_t>(in.u8());
  p.free_threshold = static_cast<int8_t>(in.u8());
  p.occupied_min_grid_cells = in.real(0.0, 2.0);
  p.free_fraction = in.real(0.0, 1.0);
  p.deceleration = in.real(-12.0, 0.0);
  p.moving_speed = in.real(0.0, 5.0);
  p.lane_match_margin = in.real(0.0, 3.0);
  p.lane_match_heading = in.real(0.0, M_PI);
  p.protect_with_primary_stopped = in.boolean();
  p.occupied_from_objects = in.boolean();
  p.default_speed_limit = in.real(0.0, 40.0);
  return p;
}

// Parameters added after the encoding above was fixed, and the stamped (hidden-space) mode: read from what is left
// after the objects, so that the committed inputs still decode as they did; absent, the defaults and one unstamped
// frame. occupied_min_area (issue 15) over slightly more than its range [0, 2] m^2, the rest over theirs.
struct Extras {
  bool stamped = false;
  int frames = 1;
};

Extras decodeExtras(ByteReader& in, core::CharacterizerParams& p) {
  Extras e;
  if (in.remaining() == 0) return e;
  p.occupied_min_area = in.real(-0.1, 2.1);
  if (!in.boolean()) return e;
  p.moving_source = in.boolean() ? core::MovingSource::Speed : core::MovingSource::Flag;
  p.pedestrian.deceleration = in.real(-8.0, 0.0);
  p.pedestrian.moving_speed = in.real(0.0, 3.0);
  p.two_wheeler.deceleration = in.real(-8.0, 0.0);
  p.two_wheeler.moving_speed = in.real(0.0, 3.0);
  p.pedestrian_max_speed = in.real(0.0, 10.0);
  p.blocker_min_stationary_s = in.real(0.0, 3.0);
  p.min_passing_width = in.real(0.0, 4.0);
  p.blocker_min_overlap_area = in.real(0.0, 4.0);
  p.track_hidden_space = in.boolean();
  e.stamped = in.boolean();
  e.frames = 1 + static_cast<int>(in.below(3));
  return e;
}

std::vector<int8_t> decodeCells(ByteReader& in, std::size_t n) {
  std::vector<int8_t> cells(n, -1);
  switch (in.below(3)) {
    case 0: {  // one value
      const int8_t v = static_cast<int8_t>(in.u8());
      std::fill(cells.begin(), cells.end(), v);
      break;
    }
    case 1: {  // a pattern from the input, repeated
      const std::vector<uint8_t> pattern = in.bytes(1 + in.below(512));
      for (std::size_t i = 0; i < n && !pattern.empty(); ++i)
        cells[i] = static_cast<int8_t>(pattern[i % pattern.size()]);
      break;
    }
    default: {  // values of an occupancy grid (-1, 0, 50, 100) at random, from a seed
      static const int8_t kValues[] = {-1, 0, 0, 0, 50, 100};
      uint32_t x = in.u32() | 1u;
      for (std::size_t i = 0; i < n; ++i) {
        x ^= x << 13;
        x ^= x >> 17;
        x ^= x << 5;
        cells[i] = kValues[x % 6];
      }
    }
  }
  return cells;
}

void checkResult(const core::LaneGridResult& r, const core::AreaOfInterest& aoi) {
  ILG_FUZZ_CHECK(r.cellCount() == aoi.cellCount(), "not every AOI cell characterized");
  for (const core::GridLane& lane : r.lanes) {
    for (double len : lane.length_by_state) ILG_FUZZ_CHECK(std::isfinite(len) && len >= 0.0, "bad length_by_state");
    for (const core::GridCell& c : lane.cells) {
      ILG_FUZZ_CHECK(static_cast<int>(c.state) <= static_cast<int>(core::CellState::Unknown), "cell state");
      for (double f : {c.free, c.occupied, c.hidden, c.unknown}) {
        ILG_FUZZ_CHECK(std::isfinite(f) && f >= -1e-9 && f <= 1.0 + 1e-9,
                       "cell fraction outside [0, 1]: " + std::to_string(f) + " (lane " + std::to_string(lane.lane) +
                           ", cell " + std::to_string(c.index) + ")");
      }
    }
  }
}

}  // namespace

int characterizer(const uint8_t* data, std::size_t size) {
  ByteReader in(data, size);
  const Case& c = *cases()[in.below(3)];
  const core::AreaOfInterest& aoi = c.aoi[in.below(kAoiVariants)];
  const double ex = c.ego.x(), ey = c.ego.y();
  try {
    core::CharacterizerParams params = decodeParams(in);
    // The grid.
    core::GridView grid;
    grid.width = gridSize(in);
    grid.height = gridSize(in);
    grid.resolution = in.real(0.05, 2.0);
    const double ox = in.real(ex - 300.0, ex + 300.0), oy = in.real(ey - 300.0, ey + 300.0);
    grid.origin = core::Point2(ox, oy);
    std::vector<int8_t> cells;
    if (grid.width > 0 && grid.height > 0) {
      const uint64_t n = static_cast<uint64_t>(grid.width) * static_cast<uint64_t>(grid.height);
      if (n > kMaxGridCells) return 0;  // a real message that size holds the data; not worth the fuzzer's time
      cells = decodeCells(in, static_cast<std::size_t>(n));
      grid.data = cells.data();
    }
    // The field of view.
    core::Ring2 fov(in.below(65));
    for (core::Point2& p : fov) {
      const double x = in.real(ex - 200.0, ex + 200.0), y = in.real(ey - 200.0, ey + 200.0);
      p = core::Point2(x, y);
    }
    // The objects.
    std::vector<core::TrackedObject> objects(in.below(17));
    for (core::TrackedObject& o : objects) {
      o.id = in.i32();
      o.cls = static_cast<core::ObjectClass>(in.below(5));
      const double x = in.real(ex - 150.0, ex + 150.0), y = in.real(ey - 150.0, ey + 150.0);
      o.box.centre = core::Point2(x, y);
      o.box.yaw = in.real(-M_PI, M_PI);
      o.box.length = in.real(0.0, 20.0);
      o.box.width = in.real(0.0, 5.0);
      o.height = in.real(0.0, 5.0);
      const double vx = in.real(-40.0, 40.0), vy = in.real(-40.0, 40.0);
      o.velocity = Eigen::Vector2d(vx, vy);
      o.moving = in.boolean();
      o.quality = in.real(0.0, 1.0);
    }
    const Extras extras = decodeExtras(in, params);
    core::LaneGridCharacterizer characterizer(params);
    for (int k = 0; k < extras.frames; ++k) {
      // Frames 0.1 s apart, the road users moved along their velocity (the hidden space and the blockers' history
      // carry over).
      const core::LaneGridResult r =
          extras.stamped ? characterizer.characterize(c.map, aoi, grid, fov, objects, 1'000'000'000 + k * 100'000'000LL)
                         : characterizer.characterize(c.map, aoi, grid, fov, objects);
      checkResult(r, aoi);
      for (core::TrackedObject& o : objects) o.box.centre += 0.1 * core::Point2(o.velocity.x(), o.velocity.y());
    }
    ++reach().grids_characterized;  // per input
  } catch (const core::Error&) {
    // InvalidArgument naming the parameter (CharacterizerParams::validate).
  }
  return 0;
}

std::vector<Seed> characterizerSeeds() {
  std::vector<Seed> seeds;
  const char* const kNames[] = {"t_intersection", "overtaking", "roundabout"};
  for (uint32_t which = 0; which < 3; ++which) {
    // What the front end sends: a 100 m square at 0.2 m around the ego, free-space grid values, the FOV as a 60 m
    // circle, a car ahead on the ego lane and one crossing.
    const auto& c = *cases()[which];
    for (uint32_t variant = 0; variant < 3; ++variant) {
      ByteWriter w;
      w.below(which);
      w.below(variant % kAoiVariants);
      w.boolean(false);  // default parameters
      w.u8(0);
      w.below(500);
      w.u8(0);
      w.below(500);
      w.real(0.2);
      w.real(c.ego.x() - 50.0);
      w.real(c.ego.y() - 50.0);
      if (variant == 0) {
        w.below(0);  // all free
        w.u8(0);
      } else {
        w.below(2);  // random grid values
        w.u32(12345 + variant);
      }
      const uint32_t fov_n = variant == 2 ? 0 : 48;
      w.below(fov_n);
      for (uint32_t k = 0; k < fov_n; ++k) {
        const double a = 2.0 * M_PI * k / fov_n;
        w.real(c.ego.x() + 60.0 * std::cos(a));
        w.real(c.ego.y() + 60.0 * std::sin(a));
      }
      w.below(2);
      for (int k = 0; k < 2; ++k) {
        const double yaw = c.yaw + (k == 0 ? 0.0 : M_PI / 2);
        w.i32(k + 1);
        w.below(1);  // car
        w.real(c.ego.x() + 20.0 * std::cos(yaw));
        w.real(c.ego.y() + 20.0 * std::sin(yaw));
        w.real(yaw);
        w.real(4.5);
        w.real(1.8);
        w.real(1.5);
        w.real(8.0 * std::cos(yaw));
        w.real(8.0 * std::sin(yaw));
        w.boolean(true);
        w.real(1.0);
      }
      if (variant >= 1) {  // the extras: occupied_min_area, then (variant 2) stamped frames
        w.real(variant == 1 ? 0.04 : 0.12);
        w.boolean(variant == 2);
        if (variant == 2) {
          w.boolean(false);
          w.real(-1.5);
          w.real(0.3);
          w.real(-6.0);
          w.real(0.5);
          w.real(3.0);
          w.real(0.2);
          w.real(1.0);
          w.real(0.5);
          w.boolean(true);
          w.boolean(true);
          w.below(2);
        }
      }
      seeds.push_back({std::string(kNames[which]) + "_" + std::to_string(variant), w.data()});
    }
  }
  return seeds;
}

}  // namespace ilg_fuzz

ILG_FUZZ_ENTRY(ilg_fuzz::characterizer)
