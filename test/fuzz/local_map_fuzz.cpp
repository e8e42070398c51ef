// Fuzz target: the local map cut (issue 20: core::extractLocalMap, core::LocalMapWindow) of a map -- a built-in
// case-study map, or OSM XML bytes through the loader -- around a fuzzed ego position and radius, and the
// characterizer running on that cut as the grid characterizer does on lane_map_local. Checked against what the cut
// documents, computed here apart from local_map.cpp: the cut keeps the map's order and lanes unchanged; every lane
// whose box meets the disc is there, with two rings of the lanes they refer to and nothing else; the relations of
// the core and ring-1 lanes are the full map's and every relation left resolves; a bad centre or radius (and only
// that) is refused. And, the point of the cut: when every AOI lane is a core lane, the characterizer's grids on
// the cut are those on the whole map, frame after frame with the hidden space tracked, also across a re-cut around
// another centre of the same load (no mapChanged(), as the nodelet does for a LaneMap of the same load_id).
// Input: [map tag][ego, radius, goal, window, params, grid, objects, re-cut][OSM XML: the rest, when the tag says
// so; the parameters' length then comes after the tag].

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "interaction_lane_grid/core/aoi/area_of_interest.hpp"
#include "interaction_lane_grid/core/case_study/case_study_maps.hpp"
#include "interaction_lane_grid/core/common/errors.hpp"
#include "interaction_lane_grid/core/grid/lane_grid.hpp"
#include "interaction_lane_grid/core/map/lane_map.hpp"
#include "interaction_lane_grid/core/map/local_map.hpp"
#include "interaction_lane_grid/core/map/routing.hpp"
#include "map_checks.hpp"
#include "targets.hpp"

namespace ilg_fuzz {
namespace {

namespace core = interaction_lane_grid::core;

constexpr uint8_t kBuiltinTags = 96;  // map tag below this: a built-in map (cached), else the rest is OSM XML

const std::vector<std::unique_ptr<core::LaneMap>>& builtinMaps() {
  static const std::vector<std::unique_ptr<core::LaneMap>> all = [] {
    std::vector<std::unique_ptr<core::LaneMap>> out;
    for (core::CaseStudy which : core::allCaseStudies()) {
      out.push_back(std::make_unique<core::LaneMap>(
          core::loadLaneMapFromString(core::caseStudyMapXml(which), {}, core::caseStudyName(which))));
    }
    return out;
  }();
  return all;
}

// Distance from p to the box, written here apart from core::distanceToBox (0 inside) [m].
double boxDistance(const core::Box2& b, const core::Point2& p) {
  const double dx = p.x() < b.min.x() ? b.min.x() - p.x() : (p.x() > b.max.x() ? p.x() - b.max.x() : 0.0);
  const double dy = p.y() < b.min.y() ? b.min.y() - p.y() : (p.y() > b.max.y() ? p.y() - b.max.y() : 0.0);
  return std::sqrt(dx * dx + dy * dy);
}

// Every lane id a lane's relations name.
std::vector<core::LaneId> references(const core::LaneRelations& r) {
  std::vector<core::LaneId> ids(r.successors);
  ids.insert(ids.end(), r.predecessors.begin(), r.predecessors.end());
  for (const auto* n : {&r.left, &r.right, &r.oncoming_left}) {
    if (*n) ids.push_back((*n)->id);
  }
  if (r.reverse) ids.push_back(*r.reverse);
  for (const core::Conflict& c : r.conflicts) ids.push_back(c.other);
  return ids;
}

bool sameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0 || (std::isnan(a) && std::isnan(b)); }

bool sameNeighbour(const std::optional<core::Neighbour>& a, const std::optional<core::Neighbour>& b) {
  return a.has_value() == b.has_value() && (!a || (a->id == b->id && a->lane_change_allowed == b->lane_change_allowed));
}

bool sameRelations(const core::LaneRelations& a, const core::LaneRelations& b) {
  if (a.successors != b.successors || a.predecessors != b.predecessors || a.reverse != b.reverse) return false;
  if (!sameNeighbour(a.left, b.left) || !sameNeighbour(a.right, b.right)) return false;
  if (!sameNeighbour(a.oncoming_left, b.oncoming_left) || a.conflicts.size() != b.conflicts.size()) return false;
  for (std::size_t k = 0; k < a.conflicts.size(); ++k) {
    const core::Conflict &x = a.conflicts[k], &y = b.conflicts[k];
    if (x.other != y.other || x.type != y.type || !sameBits(x.area, y.area) || !sameBits(x.s_begin, y.s_begin) ||
        !sameBits(x.s_end, y.s_end) || !sameBits(x.other_s_begin, y.other_s_begin) ||
        !sameBits(x.other_s_end, y.other_s_end) || x.priority != y.priority || x.signalized != y.signalized ||
        x.priority_carried != y.priority_carried)
      return false;
  }
  return true;
}

bool sameLane(const core::Lane& a, const core::Lane& b) {
  if (a.id != b.id || a.lanelet_id != b.lanelet_id || a.vehicle != b.vehicle || a.participants != b.participants)
    return false;
  if (a.centerline.points() != b.centerline.points() || a.width != b.width || a.polygon != b.polygon) return false;
  return a.bbox.min == b.bbox.min && a.bbox.max == b.bbox.max && a.speed_limit_mps == b.speed_limit_mps;
}

// What extractLocalMap documents, from the full map: 1 core, 2 ring 1, 3 ring 2, 0 left out.
std::vector<int> expectedLevels(const core::LaneMap& map, const core::Point2& centre, double radius) {
  const std::vector<core::Lane>& lanes = map.lanes();
  std::vector<int> level(lanes.size(), 0);
  auto index = [&](core::LaneId id) -> long {
    for (std::size_t i = 0; i < lanes.size(); ++i) {
      if (lanes[i].id == id) return static_cast<long>(i);
    }
    return -1;
  };
  for (std::size_t i = 0; i < lanes.size(); ++i) level[i] = boxDistance(lanes[i].bbox, centre) <= radius ? 1 : 0;
  for (int ring = 2; ring <= 3; ++ring) {
    std::vector<int> next = level;
    for (std::size_t i = 0; i < lanes.size(); ++i) {
      if (level[i] != ring - 1) continue;
      for (core::LaneId id : references(map.relations(lanes[i].id))) {
        const long j = index(id);
        if (j >= 0 && next[j] == 0) next[j] = ring;
      }
    }
    level = std::move(next);
  }
  return level;
}

void checkCut(const core::LaneMap& map, const core::LaneMap& local, const core::Point2& centre, double radius,
              const core::LocalMapStats& stats) {
  const std::vector<int> level = expectedLevels(map, centre, radius);
  std::size_t expected = 0, core_lanes = 0, k = 0;
  for (std::size_t i = 0; i < map.size(); ++i) {
    if (level[i] == 0) continue;
    ++expected;
    core_lanes += level[i] == 1 ? 1 : 0;
    const core::Lane& full = map.lanes()[i];
    ILG_FUZZ_CHECK(k < local.size() && local.lanes()[k].id == full.id,
                   "local map: lane " + std::to_string(full.id) + " missing or out of the map's order");
    ILG_FUZZ_CHECK(sameLane(local.lanes()[k], full), "local map: lane " + std::to_string(full.id) + " changed");
    const core::LaneRelations& lr = local.relations(full.id);
    const core::LaneRelations& fr = map.relations(full.id);
    if (level[i] <= 2) {
      ILG_FUZZ_CHECK(sameRelations(lr, fr), "local map: relations of core / ring-1 lane " + std::to_string(full.id) +
                                                " are not the full map's");
    }
    for (core::LaneId id : references(lr)) {
      // Only a reference the full map itself leaves dangling may dangle in the cut.
      ILG_FUZZ_CHECK(local.find(id) != nullptr || map.find(id) == nullptr,
                     "local map: lane " + std::to_string(full.id) + " refers to " + std::to_string(id) +
                         ", which the cut left out");
    }
    ++k;
  }
  ILG_FUZZ_CHECK(local.size() == expected, "local map: lanes beyond the two rings");
  ILG_FUZZ_CHECK(stats.core_lanes == core_lanes && stats.core_lanes + stats.ring_lanes == local.size(),
                 "local map: stats do not count what was kept");
  ILG_FUZZ_CHECK(local.report().lanelets_loaded == map.report().lanelets_loaded &&
                     local.report().issues.size() == map.report().issues.size(),
                 "local map: not the full map's report");
}

// Same grids, field by field, bit for bit.
void checkSameResult(const core::LaneGridResult& a, const core::LaneGridResult& b, const std::string& when) {
  auto fail = [&](const std::string& what) { ILG_FUZZ_CHECK(false, "on the local map (" + when + "): " + what); };
  if (a.lanes.size() != b.lanes.size()) fail("another number of lanes");
  for (std::size_t i = 0; i < a.lanes.size(); ++i) {
    const core::GridLane &x = a.lanes[i], &y = b.lanes[i];
    const std::string lane = "lane " + std::to_string(x.lane) + ": ";
    if (x.lane != y.lane || x.order != y.order || x.type != y.type || x.cells.size() != y.cells.size())
      fail(lane + "another lane or cell count");
    const double xs[] = {x.interaction_distance,    x.speed_limit,        x.visible_distance, x.first_occupied_speed,
                         x.first_occupied_distance, x.worst_case_arrival, x.conflict_arrival, x.ego_clear_time,
                         x.decision_margin};
    const double ys[] = {y.interaction_distance,    y.speed_limit,        y.visible_distance, y.first_occupied_speed,
                         y.first_occupied_distance, y.worst_case_arrival, y.conflict_arrival, y.ego_clear_time,
                         y.decision_margin};
    for (std::size_t k = 0; k < sizeof xs / sizeof xs[0]; ++k) {
      if (!sameBits(xs[k], ys[k])) fail(lane + "summary field " + std::to_string(k) + " differs");
    }
    if (x.first_occupied_index != y.first_occupied_index || x.first_occupied_object != y.first_occupied_object ||
        x.conflict_evaluated != y.conflict_evaluated || x.go != y.go)
      fail(lane + "first occupied / go differ");
    for (int s = 0; s < 6; ++s) {
      if (!sameBits(x.length_by_state[s], y.length_by_state[s])) fail(lane + "length_by_state differs");
    }
    for (std::size_t c = 0; c < x.cells.size(); ++c) {
      const core::GridCell &p = x.cells[c], &q = y.cells[c];
      const std::string cell = lane + "cell " + std::to_string(c) + ": ";
      if (p.state != q.state || p.base_state != q.base_state || p.observed != q.observed)
        fail(cell + core::toString(p.state) + " on the local map, " + core::toString(q.state) + " on the whole");
      if (!sameBits(p.free, q.free) || !sameBits(p.occupied, q.occupied) || !sameBits(p.hidden, q.hidden) ||
          !sameBits(p.unknown, q.unknown))
        fail(cell + "fractions differ");
      if (p.occupying_object != q.occupying_object || p.cause_object != q.cause_object ||
          !sameBits(p.earliest_arrival, q.earliest_arrival) || p.provably_empty != q.provably_empty)
        fail(cell + "objects / earliest arrival / provably empty differ");
    }
  }
  if (a.objects.size() != b.objects.size()) fail("another number of objects used");
  for (std::size_t i = 0; i < a.objects.size(); ++i) {
    const core::ObjectUse &x = a.objects[i], &y = b.objects[i];
    if (x.id != y.id || x.lane != y.lane || !sameBits(x.s, y.s) || x.moving != y.moving ||
        !sameBits(x.safety_length, y.safety_length) || x.blocks != y.blocks)
      fail("object " + std::to_string(x.id) + " used differently");
  }
}

struct Ego {
  core::Point2 xy{0.0, 0.0};
  double yaw = 0.0;
};

// On a lane (most of the time: where an ego drives), near a lane's box, or anywhere (NaN and infinities too).
Ego decodeEgo(ByteReader& in, const core::LaneMap& map) {
  Ego e;
  const uint32_t mode = in.below(4);
  const core::Lane* lane = map.empty() ? nullptr : &map.lanes()[in.below(static_cast<uint32_t>(map.size()))];
  if (lane != nullptr && mode <= 1) {
    const double s = in.real(0.0, 1.0) * lane->length();
    const double lateral = in.real(-6.0, 6.0);
    const double h = lane->centerline.headingAt(s);
    e.xy = lane->centerline.pointAt(s) + lateral * core::Point2(-std::sin(h), std::cos(h));
    e.yaw = h + (in.boolean() ? 0.0 : in.real(-M_PI, M_PI));
  } else if (lane != nullptr && mode == 2) {
    const double dx = in.real(-3000.0, 3000.0), dy = in.real(-3000.0, 3000.0);
    e.xy = lane->bbox.min + core::Point2(dx, dy);
    e.yaw = in.real(-M_PI, M_PI);
  } else {
    const double x = in.real(-1e4, 1e4), y = in.real(-1e4, 1e4);
    e.xy = core::Point2(x, y);
    e.yaw = in.real(-M_PI, M_PI);
  }
  return e;
}

// A grid around the ego (free, occupied and unknown patches from a seed), a round field of view and a few road
// users on lanes near it: enough for every cell state.
struct Frame {
  std::vector<int8_t> cells;
  core::GridView grid;
  core::Ring2 fov;
  std::vector<core::TrackedObject> objects;
};

Frame decodeFrame(ByteReader& in, const core::LaneMap& map, const Ego& ego) {
  Frame f;
  f.grid.resolution = in.boolean() ? 0.4 : 0.2;
  const int n = in.boolean() ? 100 : 200;
  f.grid.width = f.grid.height = n;
  f.grid.origin = ego.xy - core::Point2(0.5 * n * f.grid.resolution, 0.5 * n * f.grid.resolution);
  static const int8_t kValues[] = {-1, 0, 0, 0, 0, 50, 100};
  uint32_t x = in.u32() | 1u;
  f.cells.resize(static_cast<std::size_t>(n) * n);
  for (int8_t& c : f.cells) {
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    c = kValues[x % 7];
  }
  f.grid.data = f.cells.data();
  const double r = in.real(5.0, 40.0);
  for (int k = 0; k < 32; ++k) {
    const double a = 2.0 * M_PI * k / 32;
    f.fov.push_back(ego.xy + r * core::Point2(std::cos(a), std::sin(a)));
  }
  const uint32_t count = in.below(5);
  for (uint32_t k = 0; k < count && !map.empty(); ++k) {
    const core::Lane& lane = map.lanes()[in.below(static_cast<uint32_t>(map.size()))];
    core::TrackedObject o;
    o.id = static_cast<int32_t>(k + 1);
    o.cls = static_cast<core::ObjectClass>(in.below(5));
    const double s = in.real(0.0, 1.0) * lane.length();
    const double h = lane.centerline.headingAt(s);
    o.box.centre = lane.centerline.pointAt(s);
    o.box.yaw = h;
    o.box.length = in.real(0.5, 12.0);
    o.box.width = in.real(0.5, 3.0);
    o.height = 1.5;
    const double v = in.real(0.0, 15.0);
    o.velocity = Eigen::Vector2d(v * std::cos(h), v * std::sin(h));
    o.moving = v > 0.5;
    o.quality = 1.0;
    f.objects.push_back(o);
  }
  return f;
}

// The frame 0.1 s later: road users moved along their velocity.
void advance(Frame& f) {
  for (core::TrackedObject& o : f.objects) o.box.centre += 0.1 * core::Point2(o.velocity.x(), o.velocity.y());
}

core::CharacterizerParams decodeParams(ByteReader& in) {
  core::CharacterizerParams p;
  if (!in.boolean()) return p;
  p.occupied_min_area = in.real(0.0, 2.0);  // this session's new parameter, over its whole range
  p.occupied_min_grid_cells = in.real(0.0, 2.0);
  p.protect_with_primary_stopped = in.boolean();
  p.occupied_from_objects = in.boolean();
  p.blocker_min_stationary_s = in.real(0.0, 0.3);
  p.moving_source = in.boolean() ? core::MovingSource::Speed : core::MovingSource::Flag;
  return p;
}

void checkWindow(ByteReader& in, const core::LaneMap& map, const core::AreaOfInterest& aoi, const Ego& ego) {
  core::LocalMapParams wp;
  wp.radius_m = in.real(0.0, 3000.0);
  wp.recentre_margin_m = in.real(0.0, 1500.0);
  const bool valid = wp.radius_m >= 50.0 && wp.radius_m <= 1e5 && wp.recentre_margin_m > 0.0 &&
                     wp.recentre_margin_m <= wp.radius_m / 2.0;
  std::unique_ptr<core::LocalMapWindow> window;
  try {
    window = std::make_unique<core::LocalMapWindow>(wp);
  } catch (const core::InvalidArgument&) {
    ILG_FUZZ_CHECK(!valid, "LocalMapWindow refused valid parameters");
    return;
  }
  ILG_FUZZ_CHECK(valid, "LocalMapWindow took parameters out of their documented ranges");
  ILG_FUZZ_CHECK(window->needsRecentre(map, aoi), "a window without a cut does not ask for one");
  if (!ego.xy.allFinite()) return;
  const auto local = window->recentre(map, ego.xy);
  ILG_FUZZ_CHECK(local != nullptr && window->centre() && *window->centre() == ego.xy && window->recentres() == 1,
                 "recentre did not make its cut current");
  checkCut(map, *local, ego.xy, wp.radius_m, window->lastStats());
  bool outside = false;
  for (const core::AoiLane& a : aoi.lanes) {
    const core::Lane* lane = map.find(a.lane);
    if (lane != nullptr && boxDistance(lane->bbox, ego.xy) > wp.radius_m - wp.recentre_margin_m) outside = true;
  }
  ILG_FUZZ_CHECK(window->needsRecentre(map, aoi) == outside, "needsRecentre disagrees with the AOI's lanes");
  window->reset();
  ILG_FUZZ_CHECK(!window->centre() && window->needsRecentre(map, aoi), "reset kept the cut");
}

}  // namespace

int localMap(const uint8_t* data, std::size_t size) {
  ByteReader in(data, size);
  const uint8_t tag = in.u8();
  // The parameters come first; an OSM map is the rest of the input, decoded after the map is known.
  std::vector<uint8_t> params =
      in.bytes(tag < kBuiltinTags ? in.remaining() : std::min<std::size_t>(in.below(513), in.remaining()));
  core::LaneMap loaded;
  const core::LaneMap* map = nullptr;
  if (tag < kBuiltinTags) {
    map = builtinMaps()[tag % builtinMaps().size()].get();
  } else {
    const std::vector<uint8_t> xml = in.rest();
    try {
      loaded = core::loadLaneMapFromString(std::string(xml.begin(), xml.end()), {}, "<fuzz>");
    } catch (const core::Error&) {
      return 0;  // MapLoadError: the OSM target's concern
    }
    ++reach().maps_loaded;
    map = &loaded;
  }
  ByteReader p(params.data(), params.size());
  const Ego ego = decodeEgo(p, *map);
  const double radius = p.real(0.0, 400.0);
  const bool valid = ego.xy.allFinite() && std::isfinite(radius) && radius > 0.0;
  core::LaneMap local;
  core::LocalMapStats stats;
  try {
    local = core::extractLocalMap(*map, ego.xy, radius, &stats);
  } catch (const core::InvalidArgument&) {
    ILG_FUZZ_CHECK(!valid, "extractLocalMap refused a finite centre and a radius > 0");
    return 0;
  }
  ILG_FUZZ_CHECK(valid, "extractLocalMap took a centre that is not finite or a radius <= 0");
  ++reach().local_maps_cut;
  checkCut(*map, local, ego.xy, radius, stats);
  checkLaneMapInvariants(local);
  try {
    exerciseLaneGraph(local);  // the cut is a LaneMap like any other: its queries must hold
  } catch (const core::Error&) {
  }

  // The AOI as the lane-map server computes it, on the whole map, for a route from the ego's lane.
  const auto match = map->matchPose(ego.xy, ego.yaw);
  if (!match) return 0;
  core::LaneId goal = match->lane;
  if (p.boolean() && !map->empty()) goal = map->lanes()[p.below(static_cast<uint32_t>(map->size()))].id;
  std::optional<core::Route> route;
  try {
    route = core::planRoute(*map, match->lane, goal, {}, match->s);
    if (!route) route = core::planRoute(*map, match->lane, match->lane, {}, match->s);
  } catch (const core::Error&) {
    return 0;
  }
  if (!route) return 0;
  core::AreaOfInterest aoi;
  try {
    aoi = core::computeAreaOfInterest(*map, *route, ego.xy, ego.yaw, p.real(0.0, 15.0));
  } catch (const core::Error&) {
    return 0;
  }
  checkWindow(p, *map, aoi, ego);

  // The characterizer on the cut and on the whole map: the same grids while every AOI lane is a core lane.
  auto allCore = [&](const core::Point2& c, double r) {
    for (const core::AoiLane& a : aoi.lanes) {
      const core::Lane* lane = map->find(a.lane);
      if (lane == nullptr || boxDistance(lane->bbox, c) > r) return false;
    }
    return true;
  };
  if (aoi.lanes.empty() || !allCore(ego.xy, radius)) return 0;
  const core::CharacterizerParams cp = decodeParams(p);
  Frame frame = decodeFrame(p, *map, ego);
  // A second cut of the same load, around a point up to half the radius away, that still holds every AOI lane.
  const double shift_a = p.real(-M_PI, M_PI), shift_r = p.real(0.0, 0.5 * radius);
  const core::Point2 centre2 = ego.xy + shift_r * core::Point2(std::cos(shift_a), std::sin(shift_a));
  std::optional<core::LaneMap> local2;
  if (allCore(centre2, radius)) {
    core::LocalMapStats stats2;
    local2 = core::extractLocalMap(*map, centre2, radius, &stats2);
    checkCut(*map, *local2, centre2, radius, stats2);
  }
  try {
    core::LaneGridCharacterizer on_local(cp), on_full(cp);
    for (int k = 0; k < 3; ++k) {
      const int64_t stamp = 1'000'000'000 + k * 100'000'000LL;
      const core::LaneMap& cut = (k == 2 && local2) ? *local2 : local;
      const core::LaneGridResult a = on_local.characterize(cut, aoi, frame.grid, frame.fov, frame.objects, stamp);
      const core::LaneGridResult b = on_full.characterize(*map, aoi, frame.grid, frame.fov, frame.objects, stamp);
      ++reach().local_grids_compared;
      checkSameResult(a, b, "frame " + std::to_string(k) + (k == 2 && local2 ? ", re-cut" : ""));
      advance(frame);
    }
  } catch (const core::Error&) {
    // InvalidArgument from the parameters' validate(): both characterizers refuse the same.
  }
  return 0;
}

namespace {

// The parameters of a seed: the ego in the middle of lane `lane` heading along it, a radius from 30 m to 150 m,
// the ego's own lane as the goal, three road users, default or fuzzed characterizer parameters.
std::vector<uint8_t> seedParams(uint32_t lane, uint32_t variant) {
  ByteWriter w;
  w.below(0);
  w.below(lane);
  w.real(0.5);
  w.real(0.0);
  w.boolean(true);
  w.real(30.0 + 40.0 * variant);
  w.boolean(false);             // the ego's own lane as the goal
  w.real(8.0);                  // ego speed
  w.real(1000.0);               // window radius
  w.real(200.0);                // window margin
  w.boolean(variant % 2 == 1);  // characterizer parameters
  if (variant % 2 == 1) {
    w.real(0.04 * variant);
    w.real(0.25);
    w.boolean(false);
    w.boolean(true);
    w.real(0.1);
    w.boolean(false);
  }
  w.boolean(variant >= 2);  // grid resolution 0.4 m
  w.boolean(true);          // 100 cells
  w.u32(777 + variant);
  w.real(30.0);
  w.below(3);
  for (uint32_t k = 0; k < 3; ++k) {
    w.below(lane + k);
    w.below(1);
    w.real(0.2 + 0.3 * k);
    w.real(4.5);
    w.real(1.8);
    w.real(k == 0 ? 0.0 : 8.0);
  }
  w.real(variant * 0.7);
  w.real(5.0 * variant);
  return w.data();
}

}  // namespace

std::vector<uint8_t> localMapSeedFromXml(const std::string& xml, uint32_t variant) {
  const std::vector<uint8_t> params = seedParams(0, variant);
  ByteWriter w;
  w.u8(kBuiltinTags + 100);
  w.below(static_cast<uint32_t>(params.size()));
  w.bytes(params.data(), params.size());
  w.bytes(xml.data(), xml.size());
  return w.data();
}

std::vector<Seed> localMapSeeds() {
  std::vector<Seed> seeds;
  for (uint8_t which = 0; which < 3; ++which) {
    const core::LaneMap& map = *builtinMaps()[which];
    uint32_t lane = 0;
    while (lane + 1 < map.size() && !map.lanes()[lane].vehicle) ++lane;
    for (uint32_t variant = 0; variant < 4; ++variant) {
      ByteWriter w;
      w.u8(which);
      const std::vector<uint8_t> params = seedParams(lane + variant, variant);
      w.bytes(params.data(), params.size());
      seeds.push_back({"builtin_" + std::to_string(which) + "_" + std::to_string(variant), w.data()});
    }
    // The same map through the loader.
    seeds.push_back(
        {"xml_" + std::to_string(which), localMapSeedFromXml(core::caseStudyMapXml(core::allCaseStudies()[which]), 1)});
  }
  return seeds;
}

#ifndef ILG_FUZZ_REPLAY
namespace {
// ILG_FUZZ_PRINT_REACH=1: how far the inputs got, at exit (`fuzz_local_map -runs=0 CORPUS` tells how much of a
// corpus reaches the comparison of the cut's grids with the whole map's).
struct PrintReach {
  ~PrintReach() {
    if (std::getenv("ILG_FUZZ_PRINT_REACH") == nullptr) return;
    std::fprintf(stderr, "local_map reach: %zu maps loaded, %zu cuts, %zu frames compared\n", reach().maps_loaded,
                 reach().local_maps_cut, reach().local_grids_compared);
  }
} print_reach;
}  // namespace
#endif

}  // namespace ilg_fuzz

ILG_FUZZ_ENTRY(ilg_fuzz::localMap)
