// Issue 16 "Proof": the hidden space tracked over frames is sound on the simulator's truth. Shipped scenarios are
// simulated and run through offline_lane_grid (the characterizer with its hidden-space tracker, default
// parameters); in every frame no cell the stack marks provably_empty may hold a road user:
//  - against the truth grid: the truth cell of the same lane and station range is not OCCUPIED (known road users);
//  - against every true road user, known to the truth or not (/ground_truth/objects): its footprint covers less
//    than 0.01 m^2 of the cell's polygon (the truth's Occupied threshold), computed with GEOS here, apart from the
//    characterizer's geometry.
// The share of Hidden cells proven empty is reported per scenario (usefulness, not bounded).
// The check bites: with hidden_speed_factor 1.2 (v_max 16.7 m/s in a 50 km/h street) beyond_horizon's car at 22 m/s
// stood in 2 provably empty cells (t = 8.6 s and 9.1 s, lane 1011): the default is 1.6 since.

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <unistd.h>

#include <geos_c.h>
#include <gtest/gtest.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <tf2/utils.h>

#include "interaction_lane_grid/LaneGrid.h"
#include "interaction_lane_grid/TrackedObjectArray.h"

namespace fs = std::filesystem;
namespace ilg = interaction_lane_grid;

namespace {

// GEOS (reentrant C API) with its own handle: polygons as rings of (x, y).
class Geos {
 public:
  Geos() : h_(GEOS_init_r()) {}
  ~Geos() { GEOS_finish_r(h_); }
  Geos(const Geos&) = delete;
  Geos& operator=(const Geos&) = delete;
  using Geom = std::unique_ptr<GEOSGeometry, std::function<void(GEOSGeometry*)>>;
  Geom polygon(const std::vector<std::pair<double, double>>& ring) const {
    GEOSCoordSequence* seq = GEOSCoordSeq_create_r(h_, static_cast<unsigned>(ring.size() + 1), 2);
    for (std::size_t i = 0; i <= ring.size(); ++i) {
      const auto& p = ring[i % ring.size()];
      GEOSCoordSeq_setX_r(h_, seq, static_cast<unsigned>(i), p.first);
      GEOSCoordSeq_setY_r(h_, seq, static_cast<unsigned>(i), p.second);
    }
    GEOSGeometry* shell = GEOSGeom_createLinearRing_r(h_, seq);
    GEOSContextHandle_t h = h_;
    return Geom(GEOSGeom_createPolygon_r(h_, shell, nullptr, 0), [h](GEOSGeometry* g) { GEOSGeom_destroy_r(h, g); });
  }
  double overlapArea(const GEOSGeometry* a, const GEOSGeometry* b) const {
    GEOSGeometry* i = GEOSIntersection_r(h_, a, b);
    if (i == nullptr) return std::nan("");  // GEOS failed: reported as a failure by the caller
    double area = 0.0;
    GEOSArea_r(h_, i, &area);
    GEOSGeom_destroy_r(h_, i);
    return area;
  }

 private:
  GEOSContextHandle_t h_;
};

struct Case {
  std::string scenario;
  std::string map;
  std::string route;  // the scenario's own, so that the stack's AOI is the truth's; "goal:ID" plans to that goal
};

struct Figures {
  std::size_t frames = 0, hidden = 0, hidden_proven = 0, unknown = 0, unknown_proven = 0;
  std::size_t matched = 0;            // provably empty cells with a truth cell of the same lane and stations
  std::size_t truth_violations = 0;   // ... that the truth calls OCCUPIED
  std::size_t object_violations = 0;  // provably empty cells under a true road user's footprint
  std::vector<std::string> examples;
};

using Grids = std::map<uint64_t, ilg::LaneGrid::ConstPtr>;

Figures runCase(const Case& c, const Geos& geos) {
  Figures f;
  const fs::path dir = fs::temp_directory_path() / ("ilg_hidden_" + std::to_string(::getpid()) + "_" + c.scenario);
  fs::create_directories(dir);
  const std::string yaml = std::string(ILG_SOURCE_DIR) + "/scenarios/" + c.scenario + ".yaml";
  const std::string sim =
      std::string(ILG_TOOL_DIR) + "/simulate_scenario - " + yaml + " " + (dir / "in.bag").string() + " > /dev/null";
  EXPECT_EQ(std::system(sim.c_str()), 0) << sim;
  const std::string off = std::string(ILG_TOOL_DIR) + "/offline_lane_grid " + (dir / "in.bag").string() + " " +
                          (dir / "out.bag").string() + " --map " + c.map +
                          (c.route.rfind("goal:", 0) == 0 ? " --goal " + c.route.substr(5) : " --route " + c.route) +
                          " > /dev/null";
  EXPECT_EQ(std::system(off.c_str()), 0) << off;
  Grids truth, out;
  std::map<uint64_t, ilg::TrackedObjectArray::ConstPtr> objects;
  {
    rosbag::Bag in((dir / "in.bag").string());
    for (const auto& m : rosbag::View(
             in, rosbag::TopicQuery(std::vector<std::string>{"/ground_truth/lane_grid", "/ground_truth/objects"}))) {
      if (auto g = m.instantiate<ilg::LaneGrid>()) truth[g->header.stamp.toNSec()] = g;
      if (auto o = m.instantiate<ilg::TrackedObjectArray>()) objects[o->header.stamp.toNSec()] = o;
    }
    rosbag::Bag o((dir / "out.bag").string());
    for (const auto& m : rosbag::View(o, rosbag::TopicQuery("/lane_grid"))) {
      if (auto g = m.instantiate<ilg::LaneGrid>()) out[g->header.stamp.toNSec()] = g;
    }
  }
  fs::remove_all(dir);
  EXPECT_GT(out.size(), 10u) << c.scenario;
  for (const auto& [stamp, grid] : out) {
    ++f.frames;
    // The truth's cells by (lane, index) with their stations, and the true footprints of this stamp.
    std::map<int64_t, const ilg::LaneGridLane*> truth_lanes;
    if (auto t = truth.find(stamp); t != truth.end()) {
      for (const auto& l : t->second->lanes) truth_lanes[l.lane] = &l;
    }
    std::vector<Geos::Geom> boxes;
    std::vector<int32_t> ids;
    if (auto o = objects.find(stamp); o != objects.end()) {
      for (const auto& ob : o->second->objects) {
        const double yaw = tf2::getYaw(ob.pose.orientation);
        const double cx = ob.pose.position.x, cy = ob.pose.position.y;
        const double hl = 0.5 * ob.dimensions.x, hw = 0.5 * ob.dimensions.y;
        const double c0 = std::cos(yaw), s0 = std::sin(yaw);
        std::vector<std::pair<double, double>> ring;
        for (const auto& [u, v] : std::vector<std::pair<double, double>>{{hl, hw}, {-hl, hw}, {-hl, -hw}, {hl, -hw}}) {
          ring.emplace_back(cx + c0 * u - s0 * v, cy + s0 * u + c0 * v);
        }
        boxes.push_back(geos.polygon(ring));
        ids.push_back(ob.id);
      }
    } else {
      ADD_FAILURE() << c.scenario << ": no true objects at stamp " << stamp;
    }
    for (const auto& lane : grid->lanes) {
      for (const auto& cell : lane.cells) {
        const bool hidden = cell.state == ilg::LaneGridCell::HIDDEN, unknown = cell.state == ilg::LaneGridCell::UNKNOWN;
        f.hidden += hidden ? 1 : 0;
        f.unknown += unknown ? 1 : 0;
        if (!cell.provably_empty) continue;
        EXPECT_TRUE(hidden || unknown) << c.scenario << ": provably empty is for Hidden or Unknown cells only";
        f.hidden_proven += hidden ? 1 : 0;
        f.unknown_proven += unknown ? 1 : 0;
        char where[160];
        std::snprintf(where, sizeof(where), "t=%.1f s lane %lld cell %u [%.1f, %.1f]",
                      1e-9 * static_cast<double>(stamp - out.begin()->first), static_cast<long long>(lane.lane),
                      cell.index, cell.s_begin, cell.s_end);
        if (auto tl = truth_lanes.find(lane.lane); tl != truth_lanes.end()) {
          for (const auto& tc : tl->second->cells) {
            if (std::abs(tc.s_begin - cell.s_begin) > 1e-6 || std::abs(tc.s_end - cell.s_end) > 1e-6) continue;
            ++f.matched;
            if (tc.state == ilg::LaneGridCell::OCCUPIED) {
              ++f.truth_violations;
              if (f.examples.size() < 10) f.examples.push_back(std::string(where) + ": truth OCCUPIED");
            }
          }
        }
        if (cell.polygon.size() < 3) continue;
        std::vector<std::pair<double, double>> ring;
        for (const auto& p : cell.polygon) ring.emplace_back(p.x, p.y);
        const Geos::Geom poly = geos.polygon(ring);
        for (std::size_t k = 0; k < boxes.size(); ++k) {
          const double a = geos.overlapArea(poly.get(), boxes[k].get());
          EXPECT_FALSE(std::isnan(a)) << c.scenario << ": GEOS failed on " << where;
          if (a >= 0.01) {
            ++f.object_violations;
            if (f.examples.size() < 10) {
              f.examples.push_back(std::string(where) + ": true road user " + std::to_string(ids[k]) + " covers " +
                                   std::to_string(a) + " m^2");
            }
          }
        }
      }
    }
  }
  return f;
}

}  // namespace

TEST(HiddenSpaceProof, NoProvablyEmptyCellHoldsARoadUser) {
  std::vector<Case> cases = {
      {"t_intersection", "builtin:t_intersection", "1004,1031,1013"},
      {"t_intersection_building", "builtin:t_intersection", "1004,1031,1013"},
      {"beyond_horizon", "builtin:t_intersection", "1004,1031,1013"},
      {"left_turn_bus", "builtin:t_intersection", "1021,1034,1006"},
      {"overtaking_moving", "builtin:overtaking", "2012,2013,2014,2015"},
      {"overtaking_stopped", "builtin:overtaking", "2012,2013,2014,2015"},
      {"roundabout", "builtin:roundabout", "3024,3044,3008,3001,3002,3052,3032"},
      {"bus_overtaking", "builtin:overtaking", "2012,2013,2014,2015"},
      {"truck_parked", "builtin:overtaking", "2012,2013,2014,2015"},
      {"parked_half_off", "builtin:overtaking", "2021,2022,2023"},
      {"highway_lane_change", "builtin:overtaking", "2011,2012,2022,2023,2024"},
      {"ground_slope", "builtin:overtaking", "2012,2013"},
      {"ground_camber_kerbs", "builtin:overtaking", "2011,2012"},
  };
  // The real map (its AOI may differ from the truth's in some frames: the footprint check does not need it).
  const std::string karlsruhe = std::string(ILG_SHARED_DATA_DIR) + "/maps/lanelet2_mapping_example_karlsruhe.osm";
  if (fs::exists(karlsruhe)) {
    cases.push_back({"karlsruhe", karlsruhe, "goal:45320"});
  } else {
    std::printf("[ report ] hidden space karlsruhe: skipped, shared data not present: %s\n", karlsruhe.c_str());
  }
  Geos geos;
  std::size_t proven = 0;
  for (const Case& c : cases) {
    const Figures f = runCase(c, geos);
    std::printf(
        "[ report ] hidden space %s: %zu frames; Hidden cells %zu, proven empty %zu (%.1f %%); Unknown cells %zu, "
        "proven empty %zu (%.1f %%); %zu proven cells matched to truth cells; violations: truth %zu, true road "
        "users %zu\n",
        c.scenario.c_str(), f.frames, f.hidden, f.hidden_proven, f.hidden ? 100.0 * f.hidden_proven / f.hidden : 0.0,
        f.unknown, f.unknown_proven, f.unknown ? 100.0 * f.unknown_proven / f.unknown : 0.0, f.matched,
        f.truth_violations, f.object_violations);
    EXPECT_EQ(f.truth_violations, 0u) << c.scenario;
    EXPECT_EQ(f.object_violations, 0u) << c.scenario;
    for (const auto& e : f.examples) ADD_FAILURE() << c.scenario << ": " << e;
    proven += f.hidden_proven + f.unknown_proven;
  }
  // Not vacuous: the scenarios do prove cells empty.
  EXPECT_GT(proven, 0u);
}
