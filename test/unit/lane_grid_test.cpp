// Grid characterizer: exact coverage against GEOS, and the paper's case studies on constructed inputs.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <functional>
#include <iostream>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "interaction_lane_grid/core/aoi/area_of_interest.hpp"
#include "interaction_lane_grid/core/case_study/case_study_maps.hpp"
#include "interaction_lane_grid/core/case_study/map_source.hpp"
#include "interaction_lane_grid/core/common/errors.hpp"
#include "interaction_lane_grid/core/common/geos.hpp"
#include "interaction_lane_grid/core/grid/grid_coverage.hpp"
#include "interaction_lane_grid/core/grid/lane_grid.hpp"
#include "interaction_lane_grid/core/grid/lane_grid_steps.hpp"
#include "interaction_lane_grid/core/map/routing.hpp"
#include "interaction_lane_grid/core/perception/free_space.hpp"
#include "interaction_lane_grid/core/sim/lidar_model.hpp"
#include "support/lane_fixtures.hpp"
#include "support/visibility_grid.hpp"

namespace core = interaction_lane_grid::core;
namespace test_support = interaction_lane_grid::test_support;
using core::CellState;
using core::Point2;

namespace {

using test_support::visibilityGrid;

core::TrackedObject car(int id, const Point2& c, double yaw, double speed) {
  core::TrackedObject o;
  o.id = id;
  o.cls = core::ObjectClass::Car;
  o.box = core::OrientedBox2{c, yaw, 4.5, 1.8};
  o.height = 1.5;
  o.velocity = speed * Eigen::Vector2d(std::cos(yaw), std::sin(yaw));
  o.moving = speed > 0.1;
  return o;
}

struct Case {
  core::LaneMap map;
  core::Route route;
  core::AreaOfInterest aoi;
};

Case makeCase(core::CaseStudy which, double x, double y, double yaw, core::LaneId goal) {
  Case c{core::loadLaneMapFromString(core::caseStudyMapXml(which)), {}, {}};
  const auto m = c.map.matchPose({x, y}, yaw);
  EXPECT_TRUE(m.has_value());
  c.route = *core::planRoute(c.map, m->lane, goal, {}, m->s);
  c.aoi = core::computeAreaOfInterest(c.map, c.route, {x, y}, yaw, 0.0);
  return c;
}

// Position on a lane's centerline at station s, and the heading there.
std::pair<Point2, double> onLane(const core::LaneMap& m, core::LaneId id, double s) {
  const core::Lane& l = m.lane(id);
  return {l.centerline.pointAt(s), l.centerline.headingAt(s)};
}

int countState(const core::GridLane& l, CellState s) {
  int n = 0;
  for (const auto& c : l.cells) n += c.state == s ? 1 : 0;
  return n;
}
// The characterizer after the objects have stood (or moved) like this for 1.5 s: four frames 0.5 s apart.
core::LaneGridResult settled(core::LaneGridCharacterizer& ch, const Case& c, const test_support::VisibilityGrid& g,
                             const std::vector<core::TrackedObject>& objects) {
  core::LaneGridResult r;
  for (int k = 0; k <= 3; ++k) r = ch.characterize(c.map, c.aoi, g.view, g.fov, objects, k * 500'000'000LL);
  return r;
}

int protectedCells(const core::LaneGridResult& r) {
  int n = 0;
  for (const auto& l : r.lanes) n += countState(l, CellState::Protected);
  return n;
}

}  // namespace

// ------------------------------------------------------------------ coverage against GEOS

TEST(GridCoverage, MatchesGeosOnRandomCellsAndGrids) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  core::geos::Context ctx;
  std::vector<core::CellCoverage> cov;
  for (int trial = 0; trial < 200; ++trial) {
    core::GridView g;
    const double res = 0.1 + 0.3 * (0.5 + 0.5 * u(rng));
    g.resolution = res;
    g.width = static_cast<int>(std::ceil(10.0 / res));  // 10 m x 9 m: the polygon always lies inside
    g.height = static_cast<int>(std::ceil(9.0 / res));
    g.origin = Point2(u(rng), u(rng));
    std::vector<int8_t> dummy(static_cast<std::size_t>(g.width * g.height), 0);
    g.data = dummy.data();
    // A lane-cell-like quad (possibly slightly non-convex), rotated and placed anywhere on the grid.
    const Point2 c = g.origin + Point2(2 + 4 * (0.5 + 0.5 * u(rng)), 2 + 3 * (0.5 + 0.5 * u(rng)));
    const double a = M_PI * u(rng), len = 0.5 + 0.5 * (1 + u(rng)), wid = 2.5 + u(rng);
    const Point2 f(std::cos(a), std::sin(a)), l(-f.y(), f.x());
    core::Ring2 poly{c - 0.5 * len * f - 0.5 * wid * l, c + 0.5 * len * f - 0.5 * wid * l,
                     c + 0.5 * len * f + 0.05 * u(rng) * f, c + 0.5 * len * f + 0.5 * wid * l,
                     c - 0.5 * len * f + 0.5 * wid * l};
    const double total = core::gridCoverage(g, poly, cov);
    core::geos::Geometry gp = core::geos::makePolygon(ctx, poly);
    EXPECT_NEAR(total, core::geos::area(ctx, gp), 1e-9);
    double sum = 0.0;
    for (const auto& cc : cov) {
      const Point2 o = g.origin + Point2(cc.col * res, cc.row * res);
      core::geos::Geometry sq =
          core::geos::makePolygon(ctx, {o, o + Point2(res, 0), o + Point2(res, res), o + Point2(0, res)});
      ASSERT_NEAR(cc.area, core::geos::intersectionArea(ctx, gp, sq), 1e-9) << "trial " << trial;
      sum += cc.area;
    }
    EXPECT_NEAR(sum, total, 1e-9) << "the polygon lies inside the grid";
  }
}

TEST(GridCoverage, StateFractionsWithinTwoPercentOfGeos) {
  // Random grid values under the T-intersection's AOI; the characterizer's fractions against GEOS overlays.
  Case c = makeCase(core::CaseStudy::TIntersection, 3.5, -22.0, M_PI / 2, 1013);
  std::mt19937_64 rng(11);
  std::uniform_int_distribution<int> pick(0, 9);
  core::GridView g;
  g.resolution = 0.2;
  g.width = g.height = 1000;
  g.origin = Point2(-96.5, -122.0);
  std::vector<int8_t> data(1000000);
  for (auto& v : data) {
    const int k = pick(rng);
    v = k < 5 ? 0 : k < 7 ? 100 : k < 8 ? 50 : -1;  // 50 counts as unknown with the default thresholds
  }
  g.data = data.data();
  // A field of view that leaves the far west of the main road out of view.
  core::Ring2 fov;
  for (int k = 0; k < 360; ++k)
    fov.emplace_back(3.5 + 60 * std::cos(k * M_PI / 180), -22 + 60 * std::sin(k * M_PI / 180));
  core::LaneGridCharacterizer ch;
  const core::LaneGridResult r = ch.characterize(c.map, c.aoi, g, fov, {});
  core::geos::Context ctx;
  core::geos::Geometry gfov = core::geos::makePolygon(ctx, fov);
  int checked = 0, split_checked = 0;
  for (std::size_t li = 0; li < c.aoi.lanes.size(); ++li) {
    for (std::size_t ci = 0; ci < c.aoi.lanes[li].cells.size(); ci += 3) {
      const core::AoiCell& ac = c.aoi.lanes[li].cells[ci];
      const core::GridCell& gc = r.lanes[li].cells[ci];
      core::geos::Geometry cell = core::geos::makePolygon(ctx, ac.polygon);
      const double area = core::geos::area(ctx, cell);
      core::Box2 bb;
      for (const auto& p : ac.polygon) bb.extend(p);
      double fr = 0, oc = 0, un = 0;
      for (int row = static_cast<int>((bb.min.y() - g.origin.y()) / 0.2); row <= (bb.max.y() - g.origin.y()) / 0.2;
           ++row) {
        for (int col = static_cast<int>((bb.min.x() - g.origin.x()) / 0.2); col <= (bb.max.x() - g.origin.x()) / 0.2;
             ++col) {
          const Point2 o = g.origin + Point2(col * 0.2, row * 0.2);
          core::geos::Geometry sq =
              core::geos::makePolygon(ctx, {o, o + Point2(0.2, 0), o + Point2(0.2, 0.2), o + Point2(0, 0.2)});
          const double a = core::geos::intersectionArea(ctx, cell, sq);
          const int8_t v = g.at(col, row);
          (v == 0 ? fr : v == 100 ? oc : un) += a;
        }
      }
      EXPECT_NEAR(gc.free, fr / area, 0.02) << "lane " << ac.lane << " cell " << ci;
      EXPECT_NEAR(gc.occupied, oc / area, 0.02) << "lane " << ac.lane << " cell " << ci;
      EXPECT_NEAR(gc.hidden + gc.unknown, un / area, 0.02) << "lane " << ac.lane << " cell " << ci;
      // Hidden vs out of view: exact where the cell is wholly inside or outside the field of view.
      const double in_fov = core::geos::intersectionArea(ctx, cell, gfov) / area;
      if (in_fov > 0.999) {
        EXPECT_NEAR(gc.unknown, 0.0, 1e-9);
        ++split_checked;
      } else if (in_fov < 0.001) {
        EXPECT_NEAR(gc.hidden, 0.0, 1e-9);
        ++split_checked;
      }
      ++checked;
    }
  }
  EXPECT_GT(checked, 80);
  EXPECT_GT(split_checked, 60);
}

namespace {
// A strip of `n` slices like a lane's cells (they share their cuts) around (20, 15) m from the grid's origin, at any
// angle; trial % 4 == 0: cuts within 1e-9 rad of the grid's y axis; trial % 3 == 1: a kinked bound; with
// `clockwise_some`, trial % 5 == 2: clockwise rings. At most 15 m long: inside a 40 x 30 m grid.
std::vector<core::Ring2> stripOfSlices(const core::GridView& g, int trial, int n, std::mt19937_64& rng,
                                       bool clockwise_some) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double angle = trial % 4 == 0 ? 1e-9 * u(rng) : M_PI * u(rng);
  const Point2 f(std::cos(angle), std::sin(angle)), l(-f.y(), f.x());
  const double w = 2.5 + u(rng), len = 0.2 + 0.15 * (1 + u(rng));
  const Point2 p0 = g.origin + Point2(20 + 3 * u(rng), 15 + 3 * u(rng)) - 0.5 * n * len * f;
  std::vector<core::Ring2> polys;
  for (int i = 0; i < n; ++i) {
    const Point2 a = p0 + i * len * f, b = p0 + (i + 1) * len * f;
    core::Ring2 poly{a - 0.5 * w * l, b - 0.5 * w * l, b + 0.5 * w * l};
    if (trial % 3 == 1) poly.push_back(0.5 * (a + b) + (0.5 * w + 0.1 * u(rng)) * l);  // a kinked bound
    poly.push_back(a + 0.5 * w * l);
    if (clockwise_some && trial % 5 == 2) std::reverse(poly.begin(), poly.end());
    polys.push_back(poly);
  }
  return polys;
}

// Class areas the slow way: every grid cell's covered area times its class.
core::ClassAreaIntegrator::Areas classAreasByCell(const core::GridView& g, const core::Ring2& poly,
                                                  const std::vector<uint8_t>& cls, double* total) {
  core::ClassAreaIntegrator::Areas a{0.0, 0.0, 0.0};
  std::vector<core::CellCoverage> cov;
  *total = core::gridCoverage(g, poly, cov);
  for (const auto& c : cov) {
    const uint8_t k = cls[static_cast<std::size_t>(c.row) * static_cast<std::size_t>(g.width) + c.col];
    if (k < 3) a[k] += c.area;
  }
  return a;
}
}  // namespace

TEST(GridCoverage, ClassAreasFromEdgesMatchPerCellCoverage) {
  // Random classes (0..3, 3 not counted) on a random grid; batches of strip slices like a lane's cells (they share
  // their cuts), at any angle, some with a kinked bound, and near-vertical cuts; against the per-cell coverage.
  std::mt19937_64 rng(23);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_int_distribution<int> pick(0, 3);
  core::ClassAreaIntegrator integrator;
  int compared = 0;
  for (int trial = 0; trial < 60; ++trial) {
    core::GridView g;
    g.resolution = 0.1 + 0.15 * (1.0 + u(rng));
    g.width = static_cast<int>(std::ceil(40.0 / g.resolution));
    g.height = static_cast<int>(std::ceil(30.0 / g.resolution));
    g.origin = Point2(10 * u(rng), 10 * u(rng));
    std::vector<int8_t> dummy(static_cast<std::size_t>(g.width) * g.height, 0);
    g.data = dummy.data();
    std::vector<uint8_t> cls(dummy.size());
    for (auto& k : cls) k = static_cast<uint8_t>(pick(rng));
    const int n = 30;
    const std::vector<core::Ring2> polys = stripOfSlices(g, trial, n, rng, false);
    integrator.begin(g);
    std::vector<int> ids;
    for (const auto& p : polys) ids.push_back(integrator.add(p));
    integrator.build([&](int row, int lo, int hi, uint8_t* out) {
      for (int c = lo; c <= hi; ++c) out[c - lo] = cls[static_cast<std::size_t>(row) * g.width + c];
    });
    for (int i = 0; i < n; ++i) {
      ASSERT_GE(ids[static_cast<std::size_t>(i)], 0) << "the strip lies inside the grid";
      core::ClassAreaIntegrator::Areas fast;
      const double total = integrator.areas(ids[static_cast<std::size_t>(i)], fast);
      double slow_total = 0.0;
      const auto slow = classAreasByCell(g, polys[static_cast<std::size_t>(i)], cls, &slow_total);
      ASSERT_NEAR(total, slow_total, 1e-9) << "trial " << trial << " slice " << i;
      for (int k = 0; k < 3; ++k) ASSERT_NEAR(fast[k], slow[k], 1e-9) << "trial " << trial << " slice " << i;
      ++compared;
    }
  }
  EXPECT_EQ(compared, 60 * 30);
}

TEST(GridCoverage, ClassCountsFromGridValuesInRunsMatchPerCellClasses) {
  // buildFromGrid (class tables on the grid's own values, a table per run of columns) against build() given every
  // cell's class: the same counts, so the same areas to the last bit; a row's span cut into random runs.
  std::mt19937_64 rng(47);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_int_distribution<int> value(-128, 127), cls(0, 4), table(0, 1), cut(0, 6);
  core::ClassAreaIntegrator fast, slow;
  int compared = 0;
  for (int trial = 0; trial < 20; ++trial) {
    core::GridView g;
    g.resolution = 0.2;
    g.width = 150;
    g.height = 120;
    g.origin = Point2(5 * u(rng), 5 * u(rng));
    std::vector<int8_t> values(static_cast<std::size_t>(g.width) * g.height);
    for (auto& v : values) v = static_cast<int8_t>(value(rng));
    g.data = values.data();
    std::array<std::array<uint8_t, 256>, 2> tables;
    for (auto& t : tables)
      for (auto& k : t) k = static_cast<uint8_t>(cls(rng));  // 3 and 4: not counted
    fast.setClassTable(0, tables[0]);
    fast.setClassTable(1, tables[1]);
    // Each cell's table, fixed per trial: runs of random length along each row.
    std::vector<uint8_t> which(values.size());
    for (auto& w : which) w = static_cast<uint8_t>(cut(rng) == 0 ? 2 : 0);  // 2: a run starts here
    const double angle = M_PI * u(rng);
    const Point2 f(std::cos(angle), std::sin(angle)), l(-f.y(), f.x());
    const Point2 p0 = g.origin + Point2(15 + 2 * u(rng), 12 + 2 * u(rng)) - 5.0 * f;
    fast.begin(g);
    slow.begin(g);
    std::vector<int> ids;
    for (int i = 0; i < 20; ++i) {
      const Point2 a = p0 + 0.5 * i * f, b = p0 + 0.5 * (i + 1) * f;
      const core::Ring2 poly{a - 1.75 * l, b - 1.75 * l, b + 1.75 * l, a + 1.75 * l};
      ids.push_back(fast.add(poly));
      ASSERT_EQ(slow.add(poly), ids.back());
      ASSERT_GE(ids.back(), 0);
    }
    // The table of a run: fixed per run start, so both builds see the same split.
    auto runTable = [&](int row, int c) {
      return static_cast<int>((static_cast<std::size_t>(row) * 7919 + static_cast<std::size_t>(c)) % 2);
    };
    int runs = 0;
    fast.buildFromGrid([&](int row, int lo, int hi, auto&& count) {
      int c0 = lo;
      for (int c = lo + 1; c <= hi + 1; ++c) {
        if (c == hi + 1 || which[static_cast<std::size_t>(row) * g.width + c] == 2) {
          count(c0, c - 1, runTable(row, c0));
          if (c % 5 == 0) count(c, c - 1, 1);  // an empty run is allowed
          c0 = c;
          ++runs;
        }
      }
    });
    slow.build([&](int row, int lo, int hi, uint8_t* out) {
      int t = runTable(row, lo);
      for (int c = lo; c <= hi; ++c) {
        if (c > lo && which[static_cast<std::size_t>(row) * g.width + c] == 2) t = runTable(row, c);
        const std::size_t i = static_cast<std::size_t>(row) * g.width + c;
        out[c - lo] = tables[static_cast<std::size_t>(t)][static_cast<uint8_t>(values[i])];
      }
    });
    EXPECT_GT(runs, 100);
    for (int id : ids) {
      core::ClassAreaIntegrator::Areas a, b;
      EXPECT_EQ(fast.areas(id, a), slow.areas(id, b));
      for (int k = 0; k < 3; ++k) EXPECT_EQ(a[k], b[k]) << "trial " << trial << " polygon " << id << " class " << k;
      ++compared;
    }
  }
  EXPECT_EQ(compared, 20 * 20);
  // Runs that skip, overlap or fall short of a span, and tables out of range, are refused.
  core::GridView g;
  g.resolution = 0.5;
  g.width = g.height = 20;
  std::vector<int8_t> zero(400, 0);
  g.data = zero.data();
  const core::Ring2 square{Point2(1, 1), Point2(3, 1), Point2(3, 2), Point2(1, 2)};
  EXPECT_THROW(fast.setClassTable(2, {}), core::InvalidArgument);
  EXPECT_THROW(fast.setClassTable(-1, {}), core::InvalidArgument);
  auto refused = [&](auto&& runs) {
    fast.begin(g);
    fast.add(square);
    EXPECT_THROW(fast.buildFromGrid(runs), core::InvalidArgument);
    core::ClassAreaIntegrator::Areas a;
    EXPECT_THROW(fast.areas(0, a), core::InvalidArgument) << "no counts after a build that failed";
  };
  refused([](int, int lo, int hi, auto&& count) { count(lo + 1, hi, 0); });
  refused([](int, int lo, int hi, auto&& count) { count(lo, hi - 1, 0); });
  refused([](int, int lo, int hi, auto&& count) {
    count(lo, lo, 0);
    count(lo, hi, 0);
  });
  refused([](int, int lo, int hi, auto&& count) { count(lo, hi + 1, 0); });
  refused([](int, int lo, int hi, auto&& count) { count(lo, hi, 2); });
}

TEST(GridCoverage, ClassAreaIntegratorRefusesWhatItCannotAnswer) {
  core::GridView g;
  g.resolution = 0.5;
  g.width = g.height = 20;
  std::vector<int8_t> dummy(400, 0);
  g.data = dummy.data();
  core::ClassAreaIntegrator integrator;
  integrator.begin(g);
  EXPECT_EQ(integrator.add({Point2(9, 1), Point2(11, 1), Point2(11, 2)}), -1) << "leaves the grid";
  EXPECT_EQ(integrator.add({Point2(1, 1), Point2(NAN, 1), Point2(2, 2)}), -1) << "NaN";
  EXPECT_EQ(integrator.add({Point2(1, 1), Point2(2, 1)}), -1) << "degenerate";
  const int id = integrator.add({Point2(1, 1), Point2(3, 1), Point2(3, 2), Point2(1, 2)});
  ASSERT_EQ(id, 0);
  core::ClassAreaIntegrator::Areas a;
  EXPECT_THROW(integrator.areas(id, a), core::InvalidArgument) << "before build()";
  integrator.build([](int, int lo, int hi, uint8_t* out) {
    for (int c = lo; c <= hi; ++c) out[c - lo] = 1;
  });
  EXPECT_THROW(integrator.areas(1, a), core::InvalidArgument);
  EXPECT_THROW(integrator.areas(-1, a), core::InvalidArgument);
  EXPECT_NEAR(integrator.areas(id, a), 2.0, 1e-12);
  EXPECT_NEAR(a[1], 2.0, 1e-12);
  EXPECT_NEAR(a[0] + a[2], 0.0, 1e-12);
}

TEST(GridCoverage, PlannedClassAreasMatchPerCellCoverageOnMovedWindows) {
  // ClassAreaPlan (issue 20): a batch of strip slices planned once on a grid's lattice, then evaluated on windows of
  // other positions (origins whole grid cells apart, other values each time), with runs of columns in one class
  // table or the other; against the per-cell coverage of that window.
  std::mt19937_64 rng(31);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_int_distribution<int> pick(0, 3), shift(-60, 60);
  core::ClassAreaPlan plan;
  core::ClassCountTables tables;
  core::ClassCountScratch scratch;
  std::array<uint8_t, 256> identity{}, none{};
  for (int v = 0; v < 256; ++v) {
    identity[static_cast<std::size_t>(v)] = static_cast<uint8_t>(v < 3 ? v : 3);
    none[static_cast<std::size_t>(v)] = 3;
  }
  tables.set(0, identity);
  tables.set(1, none);  // out of "view": nothing counted
  int compared = 0, moved = 0;
  for (int trial = 0; trial < 40; ++trial) {
    core::GridView g;
    g.resolution = 0.1 + 0.15 * (1.0 + u(rng));
    g.width = static_cast<int>(std::ceil(40.0 / g.resolution));
    g.height = static_cast<int>(std::ceil(30.0 / g.resolution));
    g.origin = Point2(10 * u(rng), 10 * u(rng));
    const int n = 30;
    const std::vector<core::Ring2> polys = stripOfSlices(g, trial, n, rng, true);
    std::vector<const core::Ring2*> ptrs;
    for (const auto& p : polys) ptrs.push_back(&p);
    ASSERT_TRUE(plan.plan(g, ptrs.data(), ptrs.size()));
    ASSERT_EQ(plan.size(), polys.size());
    for (int frame = 0; frame < 3; ++frame) {
      core::GridView h = g;
      const int dc = frame == 0 ? 0 : shift(rng), dr = frame == 0 ? 0 : shift(rng);
      h.origin = g.origin + Point2(dc * g.resolution, dr * g.resolution);
      std::vector<int8_t> values(static_cast<std::size_t>(h.width) * h.height);
      for (auto& v : values) v = static_cast<int8_t>(pick(rng));
      h.data = values.data();
      // A column split per row: left of it table 0, right of it table 1 (nothing counted).
      const int split = h.width / 2 + shift(rng);
      std::vector<uint8_t> cls(values.size());
      for (int r = 0; r < h.height; ++r) {
        for (int c = 0; c < h.width; ++c) {
          const std::size_t k = static_cast<std::size_t>(r) * h.width + c;
          cls[k] = c < split ? static_cast<uint8_t>(values[k]) : 3;
        }
      }
      if (!plan.fits(h)) {
        // The window must then miss some grid cell of the batch: the per-cell coverage says so.
        double total = 0.0;
        std::vector<core::CellCoverage> cov;
        bool outside = false;
        for (const auto& p : polys) {
          total = core::gridCoverage(h, p, cov);
          double in = 0.0;
          for (const auto& c : cov) in += c.area;
          outside = outside || in < total - 1e-9;
        }
        EXPECT_TRUE(outside) << "trial " << trial << " frame " << frame;
        continue;
      }
      moved += frame > 0;
      plan.build(h, tables, scratch, [&](int, int lo, int hi, auto&& count) {
        count(lo, std::min(hi, split - 1), 0);
        count(std::max(lo, split), hi, 1);
      });
      for (int i = 0; i < n; ++i) {
        core::ClassAreaPlan::Areas fast;
        const double total = plan.areas(static_cast<std::size_t>(i), fast);
        double slow_total = 0.0;
        const auto slow = classAreasByCell(h, polys[static_cast<std::size_t>(i)], cls, &slow_total);
        ASSERT_NEAR(total, slow_total, 1e-9) << "trial " << trial << " slice " << i;
        for (int k = 0; k < 3; ++k) ASSERT_NEAR(fast[k], slow[k], 1e-9) << "trial " << trial << " slice " << i;
        ++compared;
      }
    }
    // Off the lattice (a fraction of a grid cell away) or at another resolution: not usable, so planned again.
    core::GridView off = g;
    off.origin.x() += 0.5 * g.resolution;
    EXPECT_FALSE(plan.onLattice(off));
    EXPECT_FALSE(plan.fits(off));
    off = g;
    off.resolution *= 1.5;
    EXPECT_FALSE(plan.onLattice(off));
  }
  EXPECT_GT(compared, 40 * 30);
  EXPECT_GT(moved, 20);
}

TEST(GridCoverage, PlannedClassAreasMatchGeos) {
  // ClassAreaPlan (the characterizer's coverage once its cells are planned, issue 20) against GEOS alone: each
  // slice's area in each class is the sum of its GEOS intersections with the grid squares of that class. Strips of
  // slices like a lane's cells (shared cuts, read once per pair), at any angle, kinked bounds, both orientations.
  std::mt19937_64 rng(61);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_int_distribution<int> pick(0, 3);
  core::geos::Context ctx;
  core::ClassAreaPlan plan;
  core::ClassCountTables tables;
  core::ClassCountScratch scratch;
  std::array<uint8_t, 256> identity{};
  for (int v = 0; v < 256; ++v) identity[static_cast<std::size_t>(v)] = static_cast<uint8_t>(v < 3 ? v : 3);
  tables.set(0, identity);
  double worst = 0.0;
  int compared = 0;
  for (int trial = 0; trial < 8; ++trial) {
    core::GridView g;
    g.resolution = 0.2;
    g.width = 200;
    g.height = 150;
    g.origin = Point2(10 * u(rng), 10 * u(rng));
    std::vector<int8_t> values(static_cast<std::size_t>(g.width) * g.height);
    for (auto& v : values) v = static_cast<int8_t>(pick(rng));  // class 3 is not counted
    g.data = values.data();
    const int n = 20;
    const std::vector<core::Ring2> polys = stripOfSlices(g, trial, n, rng, true);
    std::vector<const core::Ring2*> ptrs;
    for (const auto& p : polys) ptrs.push_back(&p);
    ASSERT_TRUE(plan.plan(g, ptrs.data(), ptrs.size()));
    ASSERT_TRUE(plan.fits(g));
    plan.build(g, tables, scratch, [](int, int lo, int hi, auto&& count) { count(lo, hi, 0); });
    for (int i = 0; i < n; ++i) {
      const core::Ring2& poly = polys[static_cast<std::size_t>(i)];
      core::geos::Geometry gp = core::geos::makePolygon(ctx, poly);
      core::Box2 bb;
      for (const auto& p : poly) bb.extend(p);
      std::array<double, 3> truth{0.0, 0.0, 0.0};
      const int c0 = static_cast<int>(std::floor((bb.min.x() - g.origin.x()) / g.resolution));
      const int c1 = static_cast<int>(std::floor((bb.max.x() - g.origin.x()) / g.resolution));
      const int r0 = static_cast<int>(std::floor((bb.min.y() - g.origin.y()) / g.resolution));
      const int r1 = static_cast<int>(std::floor((bb.max.y() - g.origin.y()) / g.resolution));
      for (int r = r0; r <= r1; ++r) {
        for (int c = c0; c <= c1; ++c) {
          const int k = g.at(c, r);
          if (k > 2) continue;
          const Point2 o = g.origin + Point2(c * g.resolution, r * g.resolution);
          const double res = g.resolution;
          core::geos::Geometry sq =
              core::geos::makePolygon(ctx, {o, o + Point2(res, 0), o + Point2(res, res), o + Point2(0, res)});
          truth[static_cast<std::size_t>(k)] += core::geos::intersectionArea(ctx, gp, sq);
        }
      }
      core::ClassAreaPlan::Areas fast;
      const double total = plan.areas(static_cast<std::size_t>(i), fast);
      ASSERT_NEAR(total, core::geos::area(ctx, gp), 1e-9) << "trial " << trial << " slice " << i;
      for (int k = 0; k < 3; ++k) {
        ASSERT_NEAR(fast[static_cast<std::size_t>(k)], truth[static_cast<std::size_t>(k)], 1e-9)
            << "trial " << trial << " slice " << i << " class " << k;
        worst = std::max(worst, std::abs(fast[static_cast<std::size_t>(k)] - truth[static_cast<std::size_t>(k)]));
      }
      ++compared;
    }
  }
  EXPECT_EQ(compared, 8 * 20);
  std::cout << "planned class areas against GEOS: largest difference " << worst << " m^2 over " << compared
            << " slices\n";
}

TEST(GridCoverage, ClassAreaPlanRefusesWhatItCannotAnswer) {
  core::GridView g;
  g.width = g.height = 100;
  g.resolution = 0.2;
  std::vector<int8_t> data(10000, 0);
  g.data = data.data();
  core::ClassAreaPlan plan;
  const core::Ring2 ok{Point2(1, 1), Point2(3, 1), Point2(3, 3)}, nan{Point2(1, 1), Point2(NAN, 1), Point2(3, 3)};
  const core::Ring2 two{Point2(1, 1), Point2(3, 1)}, huge{Point2(1, 1), Point2(1e6, 1), Point2(1e6, 3)};
  for (const core::Ring2* bad : {&nan, &two, &huge}) {
    const core::Ring2* polys[2] = {&ok, bad};
    EXPECT_FALSE(plan.plan(g, polys, 2));
    EXPECT_EQ(plan.size(), 0u);
    EXPECT_FALSE(plan.fits(g));
  }
  const core::Ring2* polys[1] = {&ok};
  ASSERT_TRUE(plan.plan(g, polys, 1));
  core::ClassAreaPlan::Areas a;
  EXPECT_THROW(plan.areas(0, a), core::InvalidArgument) << "not built";
  ASSERT_TRUE(plan.fits(g));
  core::ClassCountTables tables;
  core::ClassCountScratch scratch;
  EXPECT_THROW(tables.set(2, {}), core::InvalidArgument);
  EXPECT_THROW(plan.build(g, tables, scratch, [](int, int lo, int hi, auto&& count) { count(lo + 1, hi, 0); }),
               core::InvalidArgument);
  EXPECT_THROW(plan.build(g, tables, scratch, [](int, int lo, int hi, auto&& count) { count(lo, hi, 2); }),
               core::InvalidArgument);
  EXPECT_THROW(plan.build(g, tables, scratch, [](int, int lo, int hi, auto&& count) { count(lo, hi - 1, 0); }),
               core::InvalidArgument);
  plan.build(g, tables, scratch, [](int, int lo, int hi, auto&& count) { count(lo, hi, 0); });
  EXPECT_NEAR(plan.areas(0, a), 2.0, 1e-12);
  core::ClassAreaPlan other;
  ASSERT_TRUE(other.plan(g, polys, 1));
  ASSERT_TRUE(other.fits(g));
  other.build(g, tables, scratch, [](int, int lo, int hi, auto&& count) { count(lo, hi, 0); });
  EXPECT_THROW(plan.areas(0, a), core::InvalidArgument) << "its counts were overwritten by another plan";
  EXPECT_NEAR(other.areas(0, a), 2.0, 1e-12);
  EXPECT_THROW(plan.areas(1, a), core::InvalidArgument);
}

TEST(GridCoverage, ConvexClipAreaMatchesGeos) {
  // Lane-cell-like rings (some with a dent, so non-convex) against rotated boxes, both orientations.
  std::mt19937_64 rng(31);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  core::geos::Context ctx;
  int overlapping = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const double a = M_PI * u(rng), len = 1.0 + 0.5 * u(rng), wid = 3.5 + u(rng);
    const Point2 f(std::cos(a), std::sin(a)), l(-f.y(), f.x());
    const Point2 c(u(rng), u(rng));
    core::Ring2 cell{c - 0.5 * len * f - 0.5 * wid * l, c + 0.5 * len * f - 0.5 * wid * l,
                     c + 0.5 * len * f + 0.5 * wid * l, c + 0.3 * l * u(rng), c - 0.5 * len * f + 0.5 * wid * l};
    if (trial % 2) std::reverse(cell.begin(), cell.end());
    const core::OrientedBox2 box{Point2(3 * u(rng), 3 * u(rng)), M_PI * u(rng), 4.5, 1.8};
    core::Ring2 corners = box.corners();
    if (trial % 3 == 0) std::reverse(corners.begin(), corners.end());
    const double expected =
        core::geos::intersectionArea(ctx, core::geos::makePolygon(ctx, cell), core::geos::makePolygon(ctx, corners));
    ASSERT_NEAR(core::convexClipArea(cell, corners), expected, 1e-9) << "trial " << trial;
    overlapping += expected > 0.0 ? 1 : 0;
  }
  EXPECT_GT(overlapping, 100);
  EXPECT_EQ(core::convexClipArea({}, {Point2(0, 0), Point2(1, 0), Point2(0, 1)}), 0.0);
}

// ------------------------------------------------------------------ the paper's case studies

namespace {

// Figure 4: two stopped cars on the T-intersection's left-turn connector, standing across the eastbound lane; a
// 70 m field of view, so that much of the lane from the left lies out of range, and a building on the south-west
// corner that hides the rest of it from the ego, as at a real T-junction.
struct TBlockers {
  Case c;
  std::vector<core::TrackedObject> objects;
  test_support::VisibilityGrid g;
};

TBlockers tIntersectionBlockers() {
  namespace t = core::case_study::t_intersection;
  TBlockers b{makeCase(core::CaseStudy::TIntersection, 3.5, -22.0, M_PI / 2, t::kEastboundEast), {}, {}};
  const core::Conflict* across = nullptr;
  for (const auto& k : b.c.map.relations(t::kLeftTurnConnector).conflicts)
    if (k.other == t::kEastboundJunction) across = &k;
  EXPECT_NE(across, nullptr);
  if (across == nullptr) return b;
  const double s_mid = 0.5 * (across->s_begin + across->s_end);
  const auto p1 = onLane(b.c.map, t::kLeftTurnConnector, s_mid);
  const auto p2 = onLane(b.c.map, t::kLeftTurnConnector, std::max(0.5, s_mid - 5.5));
  b.objects = {car(1, p1.first, p1.second, 0.0), car(2, p2.first, p2.second, 0.0)};
  const core::OrientedBox2 building{Point2(-27.0, -24.0), 0.0, 26.0, 32.0};
  b.g = visibilityGrid(Point2(3.5, -21.0), 70.0, {b.objects[0].box, b.objects[1].box, building});
  return b;
}

}  // namespace

TEST(LaneGrid, TIntersectionBlockersProtectTheMergingLane) {
  namespace t = core::case_study::t_intersection;
  const TBlockers b = tIntersectionBlockers();
  ASSERT_EQ(b.objects.size(), 2u);
  const Case& c = b.c;
  const auto& objects = b.objects;
  const auto& g = b.g;
  core::LaneGridCharacterizer ch;
  // The blockers have just stopped: they do not block yet (blocker_min_stationary_s); after 1.5 s they do.
  EXPECT_EQ(protectedCells(ch.characterize(c.map, c.aoi, g.view, g.fov, objects, 0)), 0);
  const core::LaneGridResult r = settled(ch, c, g, objects);

  ASSERT_EQ(r.objects.size(), 2u);
  double overlap_start = 1e9;  // first station of 1012 under a blocker
  for (const auto& u : r.objects) {
    EXPECT_EQ(u.lane, t::kLeftTurnConnector);
    EXPECT_FALSE(u.moving);
  }
  bool blocks = false;
  for (const auto& u : r.objects) {
    blocks |= std::find(u.blocks.begin(), u.blocks.end(), t::kEastboundJunction) != u.blocks.end();
  }
  EXPECT_TRUE(blocks) << "the front blocker stands across the eastbound lane";
  const core::GridLane* junction = r.find(t::kEastboundJunction);
  const core::GridLane* west = r.find(t::kEastboundWest);
  ASSERT_NE(junction, nullptr);
  ASSERT_NE(west, nullptr);
  for (const auto& cell : junction->cells) {
    if (cell.occupying_object > 0) overlap_start = std::min(overlap_start, cell.s_begin);
  }
  ASSERT_LT(overlap_start, 1e8) << "a blocker occupies cells of the eastbound lane";
  // Upstream of the blocker nothing is Hidden or Unknown any more: it is Protected, also out of the field of view.
  EXPECT_EQ(countState(*west, CellState::Hidden) + countState(*west, CellState::Unknown), 0);
  int protected_out_of_view = 0, protected_in_view = 0;
  for (const auto& cell : west->cells) {
    if (cell.state == CellState::Protected) {
      (cell.base_state == CellState::Unknown ? protected_out_of_view : protected_in_view)++;
      EXPECT_TRUE(cell.cause_object == 1 || cell.cause_object == 2);
    }
  }
  EXPECT_GT(protected_out_of_view, 10) << "protection reaches beyond the field of view";
  EXPECT_GT(protected_in_view, 10) << "hidden by the building, in view but protected";
  for (const auto& cell : junction->cells) {
    if (cell.s_end <= overlap_start - 1e-6) {
      EXPECT_TRUE(cell.state == CellState::Free || cell.state == CellState::Protected) << "s " << cell.s_begin;
    }
  }
  // The left-turn connector beyond the blockers is in their shadow: Hidden (it is AOI(2), nothing protects it).
  const core::GridLane* connector = r.find(t::kLeftTurnConnector);
  ASSERT_NE(connector, nullptr);
  EXPECT_GT(countState(*connector, CellState::Hidden), 0);
  EXPECT_EQ(countState(*connector, CellState::Protected), 0);
  // The planner's figures on the merging lane: whatever is unseen lies between the blocker and the merge point.
  if (junction->worst_case_arrival >= 0.0) {
    EXPECT_LE(junction->visible_distance, 16.3 - overlap_start + 1e-6);
  }
  EXPECT_GT(countState(*junction, CellState::Occupied), 0);
}

TEST(LaneGrid, PlansKeptAcrossFramesGiveTheResultsOfFreshOnes) {
  // The coverage plans are kept while the AOI's cells and the grid's lattice stay (issue 20): a characterizer that
  // has seen other frames (another window position, another AOI) must give what a fresh one gives, on a window
  // moved by whole grid cells, one moved by a fraction of a cell (planned again), and a changed AOI.
  const TBlockers b = tIntersectionBlockers();
  const Case& c = b.c;
  core::LaneGridCharacterizer kept;
  auto same = [&](const core::AreaOfInterest& aoi, const core::GridView& g, const std::string& what) {
    core::LaneGridCharacterizer fresh;
    // Planned from the third frame with the same cells (CoverageBuffers::kPlanAfterFrames): seen that often here.
    for (int k = 0; k < core::detail::CoverageBuffers::kPlanAfterFrames; ++k) {
      kept.characterize(c.map, aoi, g, b.g.fov, b.objects);
    }
    const core::LaneGridResult x = kept.characterize(c.map, aoi, g, b.g.fov, b.objects);
    const core::LaneGridResult y = fresh.characterize(c.map, aoi, g, b.g.fov, b.objects);
    ASSERT_EQ(x.lanes.size(), y.lanes.size()) << what;
    std::size_t cells = 0;
    for (std::size_t li = 0; li < x.lanes.size(); ++li) {
      ASSERT_EQ(x.lanes[li].cells.size(), y.lanes[li].cells.size()) << what;
      for (std::size_t ci = 0; ci < x.lanes[li].cells.size(); ++ci, ++cells) {
        const core::GridCell& p = x.lanes[li].cells[ci];
        const core::GridCell& q = y.lanes[li].cells[ci];
        EXPECT_EQ(p.state, q.state) << what << " lane " << x.lanes[li].lane << " cell " << ci;
        EXPECT_NEAR(p.free, q.free, 1e-12) << what;
        EXPECT_NEAR(p.occupied, q.occupied, 1e-12) << what;
        EXPECT_NEAR(p.hidden, q.hidden, 1e-12) << what;
        EXPECT_NEAR(p.unknown, q.unknown, 1e-12) << what;
      }
    }
    EXPECT_GT(cells, 100u) << what;
  };
  same(c.aoi, b.g.view, "first frame");
  same(c.aoi, b.g.view, "the same frame again");
  core::GridView moved = b.g.view;
  moved.origin += Point2(7 * moved.resolution, -3 * moved.resolution);  // the same values 1.4 m east, 0.6 m south
  same(c.aoi, moved, "window moved by whole grid cells");
  core::GridView off = b.g.view;
  off.origin += Point2(0.37 * off.resolution, 0.0);
  same(c.aoi, off, "window moved by a fraction of a grid cell");
  core::AreaOfInterest other = core::computeAreaOfInterest(c.map, c.route, Point2(3.5, -20.0), M_PI / 2, 0.0);
  same(other, b.g.view, "the ego 2 m further: other cells");
  same(c.aoi, b.g.view, "back to the first AOI");
}

TEST(LaneGrid, TIntersectionWithoutBlockersIsFreeThenUnknownOutOfRange) {
  namespace t = core::case_study::t_intersection;
  Case c = makeCase(core::CaseStudy::TIntersection, 3.5, -22.0, M_PI / 2, t::kEastboundEast);
  const Point2 sensor(3.5, -21.0);
  const auto g = visibilityGrid(sensor, 100.0, {});
  core::LaneGridCharacterizer ch;
  const core::LaneGridResult r = ch.characterize(c.map, c.aoi, g.view, g.fov, {});
  const core::GridLane* west = r.find(t::kEastboundWest);
  ASSERT_NE(west, nullptr);
  EXPECT_EQ(countState(*west, CellState::Protected), 0);
  // The eastbound lane from the left: free while in range, unknown beyond 100 m from the sensor.
  const core::Lane& lane = c.map.lane(t::kEastboundWest);
  for (const auto& cell : west->cells) {
    const Point2 p = lane.centerline.pointAt(0.5 * (cell.s_begin + cell.s_end));
    const double d = (p - sensor).norm();
    if (d < 97.0) {
      EXPECT_EQ(cell.state, CellState::Free) << "s " << cell.s_begin;
    } else if (d > 103.0) {
      EXPECT_EQ(cell.state, CellState::Unknown) << "s " << cell.s_begin;
    }
  }
  // The planner's figures: visible up to the edge of the range, a hidden car could arrive in distance / limit.
  const core::GridLane* junction = r.find(t::kEastboundJunction);
  ASSERT_NE(junction, nullptr);
  EXPECT_GT(west->visible_distance, 60.0);
  EXPECT_LT(west->visible_distance, 110.0);
  EXPECT_NEAR(west->worst_case_arrival, west->visible_distance / west->speed_limit, 1e-9);
  EXPECT_EQ(junction->first_occupied_index, -1);
}

TEST(LaneGrid, EmptyRoadIsFreeToTheSensorsFarLimitThenUnknownNeverHidden) {
  // The free-space stage on a simulated VLP-32C scan of an empty flat world: nothing occludes anything, so no cell
  // may be Hidden. Beyond r_far (79.5 m: the lowest beam reaching the ground within 100 m) the road is not observed
  // and out of the field of view: Unknown. (With the old 100 m disc field of view these far ends were Hidden.)
  namespace t = core::case_study::t_intersection;
  Case c = makeCase(core::CaseStudy::TIntersection, 3.5, -22.0, M_PI / 2, t::kEastboundEast);
  const Eigen::Isometry3d sensor_in_map = core::LidarMount().sensorInWorld(core::planarPose(3.5, -22.0, 0.0, M_PI / 2));
  const Point2 sensor = sensor_in_map.translation().head<2>();
  core::LidarWorld world;
  std::mt19937_64 rng(3);
  std::vector<core::LidarPoint> ground;
  core::scan(core::LidarSpec::vlp32c(), sensor_in_map, world, rng, ground);
  core::FreeSpaceEstimator fs;
  fs.update(core::PointCloudView(), core::PointCloudView::of(ground.data(), ground.size()), sensor_in_map);
  const core::LocalOccupancyGrid& lg = fs.grid();
  core::GridView g;
  g.data = lg.cells.data();
  g.width = static_cast<int>(lg.width);
  g.height = static_cast<int>(lg.height);
  g.resolution = lg.resolution_m;
  g.origin = Point2(lg.origin_x_m, lg.origin_y_m);
  core::LaneGridCharacterizer ch;
  const core::LaneGridResult r = ch.characterize(c.map, c.aoi, g, fs.fieldOfView(), {});
  const double far = fs.stats().fov.far_m, near = fs.nearLimit();
  ASSERT_NEAR(far, 79.5, 0.3);
  int free_cells = 0, unknown_far = 0, unknown_near = 0;
  for (const auto& lane : r.lanes) {
    EXPECT_EQ(countState(lane, CellState::Hidden), 0) << "lane " << lane.lane << ": nothing occludes it";
    const core::Lane& l = c.map.lane(lane.lane);
    for (const auto& cell : lane.cells) {
      const double d = (l.centerline.pointAt(0.5 * (cell.s_begin + cell.s_end)) - sensor).norm();
      if (d > near + 2.5 && d < far - 2.5) {
        EXPECT_EQ(cell.state, CellState::Free) << "lane " << lane.lane << " s " << cell.s_begin << " d " << d;
        ++free_cells;
      } else if (d > far + 2.5) {
        EXPECT_EQ(cell.state, CellState::Unknown) << "lane " << lane.lane << " s " << cell.s_begin << " d " << d;
        ++unknown_far;
      } else if (d < near - 1.0) {
        EXPECT_EQ(cell.state, CellState::Unknown) << "under the ego: lane " << lane.lane << " d " << d;
        ++unknown_near;
      }
    }
  }
  EXPECT_GT(free_cells, 100);
  EXPECT_GT(unknown_far, 10) << "the lane from the left reaches beyond r_far";
  const core::GridLane* west = r.find(t::kEastboundWest);
  ASSERT_NE(west, nullptr);
  EXPECT_EQ(west->first_occupied_index, -1);
}

namespace {
struct Overtaking {
  Case c;
  core::LaneGridResult r;
  std::vector<core::TrackedObject> objects;
};

Overtaking overtaking(double right_car_speed) {
  namespace o = core::case_study::overtaking;
  Overtaking out{makeCase(core::CaseStudy::Overtaking, 0.0, 0.0, 0.0, o::kMiddleLane[4]), {}, {}};
  // A car on the right lane 20 m ahead; one on the left lane, its front beside the ego, moving at 8 m/s (fig. 5).
  const auto right = onLane(out.c.map, o::kRightLane[1], 20.0);
  const auto left = onLane(out.c.map, o::kLeftLane[0], 97.0);
  out.objects = {car(7, right.first, right.second, right_car_speed), car(8, left.first, left.second, 8.0)};
  const auto g = visibilityGrid(Point2(1.0, 0.0), 100.0, {out.objects[0].box, out.objects[1].box});
  core::LaneGridCharacterizer ch;
  out.r = ch.characterize(out.c.map, out.c.aoi, g.view, g.fov, out.objects);
  return out;
}

// Final states of the right lane's cells between stations [a, b] of the lanelet `id`.
std::vector<CellState> statesBetween(const core::LaneGridResult& r, core::LaneId id, double a, double b) {
  std::vector<CellState> v;
  if (const auto* l = r.find(id)) {
    for (const auto& c : l->cells)
      if (c.s_begin >= a && c.s_end <= b) v.push_back(c.state);
  }
  return v;
}
}  // namespace

TEST(LaneGrid, TrackedFootprintMakesUnseenCellsOccupiedButNotFreeOnes) {
  // A stopped car 20 m ahead on the right lane, on a grid that sees nothing (all unknown, in view) or only free
  // space (a stale track): footprint cells are Occupied in the first case, Free stays Free in the second, and the
  // parameter turns the rule off.
  namespace o = core::case_study::overtaking;
  const Case c = makeCase(core::CaseStudy::Overtaking, 0.0, 0.0, 0.0, o::kMiddleLane[4]);
  const auto right = onLane(c.map, o::kRightLane[1], 20.0);
  const std::vector<core::TrackedObject> objects{car(7, right.first, right.second, 0.0)};
  core::GridView g;
  g.resolution = 0.2;
  g.width = g.height = 1000;
  g.origin = Point2(-100.0, -100.0);
  std::vector<int8_t> data(1000000, -1);
  g.data = data.data();
  core::Ring2 fov;
  for (int k = 0; k < 360; ++k) fov.emplace_back(100 * std::cos(k * M_PI / 180), 100 * std::sin(k * M_PI / 180));
  // The car (4.5 m) spans stations 17.75 .. 22.25: every cell it touches is covered by far more than the threshold
  // (a quarter of a 0.2 m grid cell).
  int under_count = 0;
  for (const auto& cell : c.aoi.find(o::kRightLane[1])->cells)
    under_count += cell.s_end > 17.75 && cell.s_begin < 22.25;
  EXPECT_GE(under_count, 5);
  auto occupiedUnderCar = [&](const core::LaneGridResult& r, int* hidden_elsewhere) {
    int n = 0;
    *hidden_elsewhere = 0;
    for (const auto& cell : r.find(o::kRightLane[1])->cells) {
      const bool under = cell.s_end > 17.75 && cell.s_begin < 22.25;
      if (cell.state == CellState::Occupied) {
        EXPECT_TRUE(under) << "cell " << cell.index;
        EXPECT_EQ(cell.occupying_object, 7);
        ++n;
      } else if (!under && cell.state == CellState::Hidden) {
        ++*hidden_elsewhere;
      }
    }
    return n;
  };
  int hidden = 0;
  core::LaneGridCharacterizer ch;
  EXPECT_EQ(occupiedUnderCar(ch.characterize(c.map, c.aoi, g, fov, objects), &hidden), under_count);
  EXPECT_GT(hidden, 50);
  core::CharacterizerParams off;
  off.occupied_from_objects = false;
  core::LaneGridCharacterizer ch_off(off);
  EXPECT_EQ(occupiedUnderCar(ch_off.characterize(c.map, c.aoi, g, fov, objects), &hidden), 0);
  std::fill(data.begin(), data.end(), 0);
  const core::LaneGridResult free = ch.characterize(c.map, c.aoi, g, fov, objects);
  for (const auto& l : free.lanes) EXPECT_EQ(countState(l, CellState::Occupied), 0) << l.lane;
}

TEST(TrackedObject, SeenBoxLiesInsideTheBoxAtItsSeenEnd) {
  core::TrackedObject o;
  o.box = core::OrientedBox2{Point2(10.0, 5.0), M_PI / 2, 10.0, 2.5};  // heading north
  auto expectBox = [](const core::OrientedBox2& b, const Point2& c, double l, double w, const char* what) {
    EXPECT_NEAR((b.centre - c).norm(), 0.0, 1e-12) << what;
    EXPECT_NEAR(b.length, l, 1e-12) << what;
    EXPECT_NEAR(b.width, w, 1e-12) << what;
    EXPECT_EQ(b.yaw, M_PI / 2) << what;
  };
  expectBox(o.seenBox(), Point2(10.0, 5.0), 10.0, 2.5, "unknown (0): the whole box");
  expectBox(o.seenBox(0.5), Point2(10.0, 5.0), 10.0, 2.5, "whole, grown: never beyond the box");
  o.seen_length = 1.0;
  o.seen_offset = Eigen::Vector2d(-4.5, 0.0);  // the rear metre
  expectBox(o.seenBox(), Point2(10.0, 0.5), 1.0, 2.5, "the rear metre");
  expectBox(o.seenBox(0.5), Point2(10.0, 0.75), 1.5, 2.5, "grown towards the front only (the rear is the box's)");
  o.seen_offset = Eigen::Vector2d(-40.0, 3.0);  // beyond the box: clamped into it
  expectBox(o.seenBox(), Point2(10.0, 0.5), 1.0, 2.5, "clamped");
  o.seen_length = 12.0;  // longer than the box: the whole length
  o.seen_width = 1.0;
  o.seen_offset = Eigen::Vector2d(0.0, 0.75);  // the left metre (west, heading north)
  expectBox(o.seenBox(), Point2(9.25, 5.0), 10.0, 1.0, "the left metre of the width");
  o.seen_width = std::numeric_limits<double>::quiet_NaN();
  expectBox(o.seenBox(), Point2(10.0, 5.0), 10.0, 2.5, "NaN: unknown");
}

namespace {
// Cells of every lane Occupied by object @p id, and whether any cell is Safety.
int occupiedBy(const core::LaneGridResult& r, int32_t id, bool* any_safety = nullptr) {
  int n = 0;
  for (const auto& l : r.lanes) {
    for (const auto& cell : l.cells) {
      n += cell.state == CellState::Occupied && cell.occupying_object == id;
      if (any_safety != nullptr) *any_safety = *any_safety || cell.state == CellState::Safety;
    }
  }
  return n;
}
}  // namespace

TEST(LaneGrid, ATruckSeenOnlyFromBehindKeepsItsPriorPartHidden) {
  // Issue 15: a truck seen only from behind (or a van taken for one) has a 10 m box of which the tracker saw the
  // rear face (TrackedObject::seen_length 0.3 m at the rear end); the rest is the class prior's guess, and the road
  // beyond a van's real front may hold a pedestrian (session 9: a parked van's 10 m prior made the crosswalk ramp
  // behind it Occupied, 318 truth-Hidden cells). Unseen cells are Occupied only under the seen part and
  // seen_margin; the prior part stays Hidden. Before: every cell under the 10 m box was Occupied.
  namespace o = core::case_study::overtaking;
  const Case c = makeCase(core::CaseStudy::Overtaking, 0.0, 0.0, 0.0, o::kMiddleLane[4]);
  const auto right = onLane(c.map, o::kRightLane[1], 30.0);
  core::TrackedObject truck = car(7, right.first, right.second, 0.0);
  truck.cls = core::ObjectClass::Truck;
  truck.box.length = 10.0;
  truck.box.width = 2.5;
  truck.height = 3.5;
  truck.seen_length = 0.3;
  truck.seen_offset = Eigen::Vector2d(-0.5 * (10.0 - 0.3), 0.0);  // the rear, facing the ego
  const auto g = visibilityGrid(Point2(1.0, 0.0), 100.0, {});
  std::vector<int8_t> unseen(g.data.size(), -1);  // nothing seen: every cell in view is Hidden
  core::GridView view = g.view;
  view.data = unseen.data();
  core::LaneGridCharacterizer ch;
  const core::LaneGridResult r = ch.characterize(c.map, c.aoi, view, g.fov, {truck});
  // The box spans stations 25..35 of the right lane; the seen part 25..25.3, with the 0.5 m margin 25..25.8.
  const core::GridLane* lane = r.find(o::kRightLane[1]);
  ASSERT_NE(lane, nullptr);
  int seen = 0, prior_hidden = 0;
  for (const auto& cell : lane->cells) {
    if (cell.s_end <= 25.0 || cell.s_begin >= 35.0) continue;
    if (cell.s_begin < 25.8) {
      EXPECT_EQ(cell.state, CellState::Occupied) << "seen part, cell " << cell.index;
      seen += cell.state == CellState::Occupied;
    } else {
      EXPECT_EQ(cell.state, CellState::Hidden) << "prior part, cell " << cell.index;
      prior_hidden += cell.state == CellState::Hidden;
    }
  }
  EXPECT_GE(seen, 1);
  EXPECT_GE(prior_hidden, 8);
  // The same box seen whole (ground truth, or a length seen end to end): all of it Occupied.
  truck.seen_length = 0.0;
  const core::LaneGridResult whole = ch.characterize(c.map, c.aoi, view, g.fov, {truck});
  int whole_cells = 0;
  for (const auto& cell : whole.find(o::kRightLane[1])->cells)
    whole_cells += cell.state == CellState::Occupied && cell.occupying_object == 7;
  EXPECT_GE(whole_cells, 10);
  EXPECT_GT(whole_cells, seen + 8);
  // A margin of 0 keeps only what was seen.
  core::CharacterizerParams exact;
  exact.seen_margin = 0.0;
  truck.seen_length = 0.3;
  EXPECT_LE(occupiedBy(core::LaneGridCharacterizer(exact).characterize(c.map, c.aoi, view, g.fov, {truck}), 7), 1);
  exact.seen_margin = -0.1;
  EXPECT_THROW(core::LaneGridCharacterizer{exact}, core::InvalidArgument);
}

TEST(LaneGrid, AVehicleOnNoLaneStillOccupiesTheUnseenCellsUnderIt) {
  // Issue 15 (occ15's 59363bf, landed with the seen part): a car that matches no AOI lane (parked across the lane,
  // or a track whose velocity points across its lane: a far parked car's new track drifting sideways at 1.3 m/s)
  // lost every cell it stands on; the truth knows it is there. Its footprint occupies the unseen cells it covers (no
  // Safety, no Protected: it is on no lane), and it is not reported as a lane user.
  namespace o = core::case_study::overtaking;
  const Case c = makeCase(core::CaseStudy::Overtaking, 0.0, 0.0, 0.0, o::kMiddleLane[4]);
  const auto right = onLane(c.map, o::kRightLane[1], 20.0);
  core::TrackedObject across = car(7, right.first, right.second + M_PI / 2, 0.0);  // turned 90 deg, stopped
  core::TrackedObject sideways = car(8, onLane(c.map, o::kRightLane[1], 40.0).first, right.second, 0.0);
  sideways.velocity = 1.3 * Eigen::Vector2d(-std::sin(right.second), std::cos(right.second));  // across its lane
  sideways.moving = true;
  const auto g = visibilityGrid(Point2(1.0, 0.0), 100.0, {});
  std::vector<int8_t> unseen(g.data.size(), -1);  // nothing seen: every cell in view is Hidden
  core::GridView view = g.view;
  view.data = unseen.data();
  core::LaneGridCharacterizer ch;
  const core::LaneGridResult r = ch.characterize(c.map, c.aoi, view, g.fov, {across, sideways});
  bool safety = false;
  // Across: 1.8 m of the right lane's cells (2) and its 4.5 m length over the lane and the middle one.
  EXPECT_GE(occupiedBy(r, 7, &safety), 2);
  // Sideways: its 4.5 m along the right lane (5 cells at least).
  EXPECT_GE(occupiedBy(r, 8, &safety), 5);
  EXPECT_FALSE(safety) << "on no lane: no Safety area";
  EXPECT_TRUE(r.objects.empty()) << "on no lane: not a lane user";
}

TEST(LaneGrid, ABusOnAConnectorOccupiesItsSeenCells) {
  // Issue 15, left_turn_bus: the ego waits to turn left from the westbound lane into the stem (1021 -> 1034); a 12 m
  // bus waits on the stem's left-turn connector 1032, which is no AOI lane, and stands over the AOI lanes 1034 and
  // 1012. It was dropped (only pedestrians and cyclists on no AOI lane were kept): 560 of its 720 cells Hidden. Its
  // seen part occupies the unseen AOI cells under it: no Safety, no lane use. Seen only from behind (its rear 3 m),
  // fewer cells.
  namespace t = core::case_study::t_intersection;
  const core::LaneMap m = core::loadLaneMapFromString(core::caseStudyMapXml(core::CaseStudy::TIntersection));
  const auto ego = onLane(m, t::kWestboundEast, 100.0);  // x = 50 m, as in the scenario
  const Case c = makeCase(core::CaseStudy::TIntersection, ego.first.x(), ego.first.y(), ego.second, t::kStemExit);
  ASSERT_NE(c.aoi.find(t::kWestboundToStem), nullptr);
  const auto at = onLane(c.map, t::kLeftTurnConnector, 6.5);  // as in the scenario
  core::TrackedObject bus = car(3, at.first, at.second, 0.0);
  bus.cls = core::ObjectClass::Truck;
  bus.box.length = 12.0;
  bus.box.width = 2.55;
  bus.height = 3.2;
  bus.seen_length = 12.0;  // seen end to end
  if (const core::AoiLane* al = c.aoi.find(t::kLeftTurnConnector)) {
    std::printf("  [bus on the connector] AOI keeps 1032 at s %.1f..%.1f (%zu cells)\n", al->s_begin, al->s_end,
                al->cells.size());
  }
  const auto match = core::detail::matchObject(c.map, c.aoi, bus, core::CharacterizerParams());
  ASSERT_FALSE(match.has_value()) << "the bus stands on no AOI lane (outside the connector's pruned stretch), not on "
                                  << c.aoi.lanes[match->lane_index].lane << " at s " << match->s;
  const auto g = visibilityGrid(ego.first, 100.0, {});
  std::vector<int8_t> unseen(g.data.size(), -1);
  core::GridView view = g.view;
  view.data = unseen.data();
  core::LaneGridCharacterizer ch;
  const core::LaneGridResult r = ch.characterize(c.map, c.aoi, view, g.fov, {bus});
  bool safety = false;
  const int whole = occupiedBy(r, 3, &safety);
  EXPECT_GE(whole, 8) << "the bus's cells on the AOI lanes it stands over";
  EXPECT_FALSE(safety);
  EXPECT_TRUE(r.objects.empty()) << "on no AOI lane: not a lane user";
  bus.seen_length = 3.0;
  bus.seen_offset = Eigen::Vector2d(-4.5, 0.0);
  const int rear = occupiedBy(ch.characterize(c.map, c.aoi, view, g.fov, {bus}), 3);
  EXPECT_LT(rear, whole) << "its prior part is not filled";
  std::printf("  [bus on the connector] %d cells Occupied seen whole, %d seen from behind (rear 3 m)\n", whole, rear);
}

TEST(LaneGrid, OvertakingStoppedCarLeavesItsShadowHidden) {
  namespace o = core::case_study::overtaking;
  const Overtaking ov = overtaking(0.0);
  // In front of the stopped car (its shadow from the ego) the right lane is Hidden, and no Safety anywhere.
  const auto ahead = statesBetween(ov.r, o::kRightLane[1], 22.5, 30.0);
  ASSERT_FALSE(ahead.empty());
  int hidden = 0;
  for (auto s : ahead) hidden += s == CellState::Hidden ? 1 : 0;
  EXPECT_GE(hidden, static_cast<int>(ahead.size()) - 1);
  // Only the moving car on the left has a safety area, and its cells are visible: no Safety anywhere.
  for (const auto& l : ov.r.lanes) EXPECT_EQ(countState(l, CellState::Safety), 0) << l.lane;
}

TEST(LaneGrid, OvertakingMovingCarGivesSafetyThenHidden) {
  namespace o = core::case_study::overtaking;
  const Overtaking ov = overtaking(10.0);
  const double d = 10.0 * 10.0 / 12.0;  // V^2 / (2 |a|), a = -6 m/s^2
  const double front = 20.0 + 2.25;
  int safety = 0, hidden_after = 0, safety_after = 0;
  const core::GridLane* l = ov.r.find(o::kRightLane[1]);
  ASSERT_NE(l, nullptr);
  for (const auto& c : l->cells) {
    if (c.s_begin >= front + 0.5 && c.s_end <= front + d - 0.5 && c.base_state == CellState::Hidden) {
      EXPECT_EQ(c.state, CellState::Safety) << "s " << c.s_begin;
      EXPECT_EQ(c.cause_object, 7);
      ++safety;
    }
    if (c.s_begin >= front + d + 0.5 && c.s_end <= front + d + 8.0) {
      hidden_after += c.state == CellState::Hidden ? 1 : 0;
      safety_after += c.state == CellState::Safety ? 1 : 0;
    }
  }
  EXPECT_GE(safety, 5);
  EXPECT_GT(hidden_after, 3) << "beyond the safety distance the shadow is Hidden again";
  EXPECT_EQ(safety_after, 0);
  // The car on the left: the cells in front of it are visible, so they stay Free (more informative than Safety).
  const core::GridLane* left = ov.r.find(o::kLeftLane[1]);
  ASSERT_NE(left, nullptr);
  int free_front = 0;
  for (const auto& c : left->cells) {
    if (c.s_end <= 99.25 + 64.0 / 12.0 - 100.0) {
      EXPECT_EQ(c.state, CellState::Free) << "s " << c.s_begin;
      free_front += c.state == CellState::Free ? 1 : 0;
    }
  }
  EXPECT_GE(free_front, 3);
  bool left_has_safety_length = false;
  for (const auto& u : ov.r.objects)
    left_has_safety_length |= u.id == 8 && std::abs(u.safety_length - 64.0 / 12.0) < 1e-9;
  EXPECT_TRUE(left_has_safety_length);
}

// ------------------------------------------------------------------ moving or not: the tracker's flag

namespace {

// The overtaking scene of fig. 5 with the given objects (ego at the origin, 100 m field of view).
core::LaneGridResult overtakingWith(const std::vector<core::TrackedObject>& objects,
                                    const core::CharacterizerParams& p = {}) {
  namespace o = core::case_study::overtaking;
  const Case c = makeCase(core::CaseStudy::Overtaking, 0.0, 0.0, 0.0, o::kMiddleLane[4]);
  std::vector<core::OrientedBox2> boxes;
  for (const auto& ob : objects) boxes.push_back(ob.box);
  const auto g = visibilityGrid(Point2(1.0, 0.0), 100.0, boxes);
  core::LaneGridCharacterizer ch(p);
  return ch.characterize(c.map, c.aoi, g.view, g.fov, objects);
}

// A car on the overtaking scene's right lane 20 m ahead, along it, with a velocity and a moving flag of its own.
core::TrackedObject rightCar(const Eigen::Vector2d& velocity_along_and_across, bool moving) {
  namespace o = core::case_study::overtaking;
  const Case c = makeCase(core::CaseStudy::Overtaking, 0.0, 0.0, 0.0, o::kMiddleLane[4]);
  const auto right = onLane(c.map, o::kRightLane[1], 20.0);
  core::TrackedObject ob = car(7, right.first, right.second, 0.0);
  const Eigen::Vector2d f(std::cos(right.second), std::sin(right.second)), l(-f.y(), f.x());
  ob.velocity = velocity_along_and_across.x() * f + velocity_along_and_across.y() * l;
  ob.moving = moving;
  return ob;
}

const core::ObjectUse* useOf(const core::LaneGridResult& r, int32_t id) {
  for (const auto& u : r.objects)
    if (u.id == id) return &u;
  return nullptr;
}

void expectSameStates(const core::LaneGridResult& a, const core::LaneGridResult& b, const std::string& what) {
  ASSERT_EQ(a.lanes.size(), b.lanes.size()) << what;
  for (std::size_t li = 0; li < a.lanes.size(); ++li) {
    ASSERT_EQ(a.lanes[li].cells.size(), b.lanes[li].cells.size()) << what;
    for (std::size_t ci = 0; ci < a.lanes[li].cells.size(); ++ci) {
      EXPECT_EQ(a.lanes[li].cells[ci].state, b.lanes[li].cells[ci].state)
          << what << ": lane " << a.lanes[li].lane << " cell " << ci;
      EXPECT_EQ(a.lanes[li].cells[ci].cause_object, b.lanes[li].cells[ci].cause_object)
          << what << ": lane " << a.lanes[li].lane << " cell " << ci;
    }
  }
}

}  // namespace

TEST(LaneGrid, StoppedFlagWinsOverVelocityNoise) {
  // A stopped car (moving = false) whose velocity estimate is noisy: 0.8 m/s along its lane, across it, and
  // backwards, all above the old raw-speed threshold of 0.5 m/s. No Safety anywhere, it stays on its lane, and the
  // grid is exactly that of the same car with zero velocity.
  const core::LaneGridResult still = overtakingWith({rightCar({0.0, 0.0}, false)});
  ASSERT_NE(useOf(still, 7), nullptr);
  for (const Eigen::Vector2d& noise :
       {Eigen::Vector2d(0.8, 0.0), Eigen::Vector2d(0.0, 0.8), Eigen::Vector2d(-0.9, 0.3)}) {
    const std::string what = "noise " + std::to_string(noise.x()) + ", " + std::to_string(noise.y()) + " m/s";
    const core::LaneGridResult r = overtakingWith({rightCar(noise, false)});
    for (const auto& l : r.lanes) EXPECT_EQ(countState(l, CellState::Safety), 0) << what << ", lane " << l.lane;
    const core::ObjectUse* u = useOf(r, 7);
    ASSERT_NE(u, nullptr) << what << ": the stopped car is still matched to its lane";
    EXPECT_FALSE(u->moving) << what;
    EXPECT_EQ(u->safety_length, 0.0) << what;
    EXPECT_EQ(u->lane, useOf(still, 7)->lane) << what;
    expectSameStates(r, still, what);
  }
}

TEST(LaneGrid, StoppedBlockerWithVelocityNoiseStillProtects) {
  // The T-intersection's two stopped blockers on the left-turn connector (as in TIntersectionBlockersProtect...),
  // with 0.8 m/s of velocity noise across their lane: as long as the tracker says stopped, they protect the
  // eastbound lane exactly as with zero velocity (a heading taken from the noise would drop them from their lane).
  namespace t = core::case_study::t_intersection;
  const TBlockers b = tIntersectionBlockers();
  ASSERT_EQ(b.objects.size(), 2u);
  const Case& c = b.c;
  const auto& g = b.g;
  std::vector<core::TrackedObject> objects = b.objects;
  core::LaneGridCharacterizer ch;
  const core::LaneGridResult still = settled(ch, c, g, objects);
  for (auto& o : objects) {
    o.velocity = 0.8 * Eigen::Vector2d(-std::sin(o.box.yaw), std::cos(o.box.yaw));
    o.moving = false;
  }
  const core::LaneGridResult noisy = settled(ch, c, g, objects);
  ASSERT_EQ(noisy.objects.size(), 2u) << "both blockers stay on the connector";
  bool blocks = false;
  for (const auto& u : noisy.objects) {
    EXPECT_FALSE(u.moving);
    blocks |= std::find(u.blocks.begin(), u.blocks.end(), t::kEastboundJunction) != u.blocks.end();
  }
  EXPECT_TRUE(blocks);
  EXPECT_GT(countState(*noisy.find(t::kEastboundWest), CellState::Protected), 10);
  expectSameStates(noisy, still, "blockers with velocity noise");

  // Noise along the lane (the heading is right either way) must not make them moving either: no Safety area ahead
  // of the blockers, also with protect_with_primary_stopped (whose rule reads the same flag).
  core::CharacterizerParams p;
  p.protect_with_primary_stopped = true;
  core::LaneGridCharacterizer ch_primary(p);
  objects = b.objects;
  const core::LaneGridResult primary_still = settled(ch_primary, c, g, objects);
  for (auto& o : objects) o.velocity = 0.9 * Eigen::Vector2d(std::cos(o.box.yaw), std::sin(o.box.yaw));
  expectSameStates(settled(ch_primary, c, g, objects), primary_still,
                   "protect_with_primary_stopped, noise along the lane");
}

TEST(LaneGrid, MovingFlagWithASmallSpeedGetsItsSafetyArea) {
  // moving = true at 0.4 m/s (below the old raw threshold of 0.5 m/s): it has a Safety area of V^2 / (2 |a|).
  namespace o = core::case_study::overtaking;
  const core::LaneGridResult r = overtakingWith({rightCar({0.4, 0.0}, true)});
  const core::ObjectUse* u = useOf(r, 7);
  ASSERT_NE(u, nullptr);
  EXPECT_TRUE(u->moving);
  EXPECT_NEAR(u->safety_length, 0.16 / 12.0, 1e-9);
  // With a gentle deceleration (-0.02 m/s^2: d = 4 m) its Safety cells show in its shadow, beyond its front (22.25).
  core::CharacterizerParams gentle;
  gentle.deceleration = -0.02;
  const core::LaneGridResult rg = overtakingWith({rightCar({0.4, 0.0}, true)}, gentle);
  const core::GridLane* l = rg.find(o::kRightLane[1]);
  ASSERT_NE(l, nullptr);
  int safety = 0;
  for (const auto& c : l->cells) {
    if (c.s_begin >= 22.25 + 0.5 && c.s_end <= 22.25 + 4.0 - 0.5 && c.base_state == CellState::Hidden) {
      EXPECT_EQ(c.state, CellState::Safety) << "s " << c.s_begin;
      ++safety;
    }
    if (c.s_begin >= 22.25 + 4.5) {
      EXPECT_NE(c.state, CellState::Safety) << "s " << c.s_begin;
    }
  }
  EXPECT_GE(safety, 2);
  // Moving with no velocity at all: moving, on its lane (heading from its box), a zero-length Safety area.
  const core::LaneGridResult zero = overtakingWith({rightCar({0.0, 0.0}, true)});
  ASSERT_NE(useOf(zero, 7), nullptr);
  EXPECT_TRUE(useOf(zero, 7)->moving);
  EXPECT_EQ(useOf(zero, 7)->safety_length, 0.0);
}

TEST(LaneGrid, SpeedFallbackIgnoresTheFlagWhenAskedTo) {
  // moving_source = Speed, for detectors that do not set the flag: speed > moving_speed decides, the flag is unread.
  core::CharacterizerParams p;
  p.moving_source = core::MovingSource::Speed;
  const core::LaneGridResult fast = overtakingWith({rightCar({0.8, 0.0}, false)}, p);
  ASSERT_NE(useOf(fast, 7), nullptr);
  EXPECT_TRUE(useOf(fast, 7)->moving);
  EXPECT_NEAR(useOf(fast, 7)->safety_length, 0.64 / 12.0, 1e-9);
  const core::LaneGridResult slow = overtakingWith({rightCar({0.3, 0.0}, true)}, p);
  ASSERT_NE(useOf(slow, 7), nullptr);
  EXPECT_FALSE(useOf(slow, 7)->moving);
  // The default reads the flag.
  EXPECT_EQ(core::CharacterizerParams{}.moving_source, core::MovingSource::Flag);
  EXPECT_FALSE(useOf(overtakingWith({rightCar({0.8, 0.0}, false)}), 7)->moving);
  p.moving_source = static_cast<core::MovingSource>(7);
  EXPECT_THROW(core::LaneGridCharacterizer{p}, core::InvalidArgument);
}

TEST(LaneGrid, ObjectsOutsideTheAoiAreIgnoredAndBadParamsThrow) {
  namespace t = core::case_study::t_intersection;
  Case c = makeCase(core::CaseStudy::TIntersection, 3.5, -22.0, M_PI / 2, t::kEastboundEast);
  const auto g = visibilityGrid(Point2(3.5, -21.0), 100.0, {});
  core::LaneGridCharacterizer ch;
  const auto r = ch.characterize(c.map, c.aoi, g.view, g.fov, {car(5, Point2(60, 60), 0.0, 10.0)});
  EXPECT_TRUE(r.objects.empty());
  for (const auto& l : r.lanes) EXPECT_EQ(countState(l, CellState::Safety), 0);
  // No grid at all: everything unknown, in or out of view by the cell centre.
  const auto none = ch.characterize(c.map, c.aoi, core::GridView{}, g.fov, {});
  for (const auto& l : none.lanes) {
    for (const auto& cell : l.cells) EXPECT_TRUE(cell.state == CellState::Hidden || cell.state == CellState::Unknown);
  }

  core::CharacterizerParams p;
  p.deceleration = 6.0;
  EXPECT_THROW(core::LaneGridCharacterizer{p}, core::InvalidArgument);
  p = {};
  p.free_fraction = 1.5;
  EXPECT_THROW(core::LaneGridCharacterizer{p}, core::InvalidArgument);
  p = {};
  p.free_threshold = 80;
  EXPECT_THROW(core::LaneGridCharacterizer{p}, core::InvalidArgument);
}

// ------------------------------------------------------------------ bad input: typed errors, never a crash

TEST(LaneGrid, BadGridFovAoiOrObjectsThrowInvalidArgumentNamingThem) {
  namespace t = core::case_study::t_intersection;
  Case c = makeCase(core::CaseStudy::TIntersection, 3.5, -22.0, M_PI / 2, t::kEastboundEast);
  const auto g = visibilityGrid(Point2(3.5, -21.0), 100.0, {});
  core::LaneGridCharacterizer ch;
  auto expectThrowNaming = [&](const core::GridView& grid, const core::Ring2& fov, const core::AreaOfInterest& aoi,
                               const std::vector<core::TrackedObject>& objects, const std::string& needle) {
    try {
      ch.characterize(c.map, aoi, grid, fov, objects);
      ADD_FAILURE() << "no InvalidArgument naming '" << needle << "'";
    } catch (const core::InvalidArgument& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  core::GridView bad = g.view;
  bad.origin.x() = NAN;
  expectThrowNaming(bad, g.fov, c.aoi, {}, "origin");
  bad = g.view;
  bad.origin.y() = 1e12;
  expectThrowNaming(bad, g.fov, c.aoi, {}, "origin");
  for (double res : {1e-30, 0.0, -0.2, double(NAN), 1e9}) {
    bad = g.view;
    bad.resolution = res;
    expectThrowNaming(bad, g.fov, c.aoi, {}, "resolution");
  }
  bad = g.view;
  bad.width = 1 << 30;
  expectThrowNaming(bad, g.fov, c.aoi, {}, "size");
  bad = g.view;
  bad.data = nullptr;
  expectThrowNaming(bad, g.fov, c.aoi, {}, "no data");

  core::Ring2 fov = g.fov;
  fov[7].y() = NAN;
  expectThrowNaming(g.view, fov, c.aoi, {}, "field of view: vertex 7");
  fov = {Point2(-1e9, -1e9), Point2(1e9, -1e9), Point2(1e9, 1e9), Point2(-1e9, 1e9)};
  expectThrowNaming(g.view, fov, c.aoi, {}, "field of view: vertex 0");

  core::AreaOfInterest aoi = c.aoi;
  ASSERT_FALSE(aoi.lanes.empty());
  ASSERT_FALSE(aoi.lanes[0].cells.empty());
  aoi.lanes[0].cells[0].polygon[1].x() = INFINITY;
  expectThrowNaming(g.view, g.fov, aoi, {}, "area of interest lane");

  for (auto corrupt : std::vector<std::function<void(core::TrackedObject&)>>{
           [](core::TrackedObject& o) { o.box.centre.x() = NAN; }, [](core::TrackedObject& o) { o.box.yaw = INFINITY; },
           [](core::TrackedObject& o) { o.box.length = 1e9; }, [](core::TrackedObject& o) { o.velocity.y() = NAN; }}) {
    core::TrackedObject o = car(4, Point2(3.5, 0.0), M_PI / 2, 3.0);
    corrupt(o);
    expectThrowNaming(g.view, g.fov, c.aoi, {o}, "object 0 (id 4)");
  }
  // The characterizer keeps working after each refusal.
  EXPECT_NO_THROW(ch.characterize(c.map, c.aoi, g.view, g.fov, {}));
}

TEST(LaneGrid, FarFieldOfViewVerticesGiveTheSameStatesAsNearOnes) {
  // Vertices within the coordinate limit whose grid rows overflow an int at a 1 mm resolution: the rows must be
  // clamped, not wrapped. Both fields of view contain the whole grid, so the states must agree.
  namespace t = core::case_study::t_intersection;
  Case c = makeCase(core::CaseStudy::TIntersection, 3.5, -22.0, M_PI / 2, t::kEastboundEast);
  std::vector<int8_t> data(3000 * 3000, -1);  // 3 m x 3 m around the ego, all unknown
  core::GridView grid;
  grid.data = data.data();
  grid.width = grid.height = 3000;
  grid.resolution = 1e-3;
  grid.origin = Point2(2.0, -23.5);
  core::LaneGridCharacterizer ch;
  const auto square = [](double h) { return core::Ring2{Point2(-h, -h), Point2(h, -h), Point2(h, h), Point2(-h, h)}; };
  const auto near = ch.characterize(c.map, c.aoi, grid, square(1e3), {});
  const auto far = ch.characterize(c.map, c.aoi, grid, square(9e6), {});
  ASSERT_EQ(near.lanes.size(), far.lanes.size());
  int hidden = 0;
  for (std::size_t l = 0; l < near.lanes.size(); ++l) {
    ASSERT_EQ(near.lanes[l].cells.size(), far.lanes[l].cells.size());
    for (std::size_t k = 0; k < near.lanes[l].cells.size(); ++k) {
      EXPECT_EQ(near.lanes[l].cells[k].state, far.lanes[l].cells[k].state) << "lane " << l << " cell " << k;
      hidden += near.lanes[l].cells[k].state == CellState::Hidden ? 1 : 0;
    }
  }
  EXPECT_GT(hidden, 0) << "the cells over the grid are unknown and in view";
}

TEST(GridCoverage, FarOrHugePolygonsAndBadGridsAreRefusedNotOverflowed) {
  std::vector<int8_t> data(100, 0);
  core::GridView g;
  g.data = data.data();
  g.width = g.height = 10;
  g.resolution = 1e-3;
  std::vector<core::CellCoverage> cov;
  // Far from the grid (grid units beyond an int): its area, no cell.
  const core::Ring2 far{Point2(5e6, 5e6), Point2(5e6 + 1, 5e6), Point2(5e6 + 1, 5e6 + 1)};
  EXPECT_NEAR(core::gridCoverage(g, far, cov), 0.5, 1e-2);
  EXPECT_TRUE(cov.empty());
  // Over the grid but 1e7 grid cells wide: refused (its accumulator would take terabytes).
  const core::Ring2 huge{Point2(-5e3, -5e3), Point2(5e3, -5e3), Point2(5e3, 5e3), Point2(-5e3, 5e3)};
  EXPECT_THROW(core::gridCoverage(g, huge, cov), core::InvalidArgument);
  const core::Ring2 nan{Point2(0.001, 0.001), Point2(NAN, 0.002), Point2(0.002, 0.003)};
  EXPECT_THROW(core::gridCoverage(g, nan, cov), core::InvalidArgument);
  core::ClassAreaIntegrator integrator;
  core::GridView bad = g;
  bad.origin = Point2(NAN, 0.0);
  EXPECT_THROW(integrator.begin(bad), core::InvalidArgument);
  bad = g;
  bad.resolution = 1e-30;
  EXPECT_THROW(integrator.begin(bad), core::InvalidArgument);
  EXPECT_THROW(core::checkGridView(bad), core::InvalidArgument);
  EXPECT_NO_THROW(core::checkGridView(g));
}

// ------------------------------------------------------------------ the characterizer's steps, one by one

namespace {
namespace detail = core::detail;

// The overtaking scene with a grid of one value everywhere and a 100 m field of view around the origin.
struct UniformScene {
  Case c;
  std::vector<int8_t> data;
  core::GridView g;
  core::Ring2 fov;
};
UniformScene uniformScene(int8_t value) {
  namespace o = core::case_study::overtaking;
  UniformScene s{makeCase(core::CaseStudy::Overtaking, 0.0, 0.0, 0.0, o::kMiddleLane[4]),
                 std::vector<int8_t>(1000000, value),
                 {},
                 {}};
  s.g.resolution = 0.2;
  s.g.width = s.g.height = 1000;
  s.g.origin = Point2(-100.0, -100.0);
  s.g.data = s.data.data();
  for (int k = 0; k < 360; ++k) s.fov.emplace_back(60 * std::cos(k * M_PI / 180), 60 * std::sin(k * M_PI / 180));
  return s;
}
// Step 1 alone, with the default parameters.
void baseStates(const Case& c, const core::GridView& g, const core::Ring2& fov, core::LaneGridResult& r,
                detail::LaneIndex& index) {
  const core::CharacterizerParams p;
  detail::CoverageBuffers buf;
  buf.setThresholds(p);
  detail::coverageAndBaseState(c.map, c.aoi, g, fov, p, buf, r, index);
}
}  // namespace

TEST(LaneGridSteps, CoverageAndBaseStateReadTheGridAndTheFieldOfView) {
  core::CharacterizerParams p;
  detail::CoverageBuffers buf;
  buf.setThresholds(p);
  for (const int8_t v : {int8_t{0}, int8_t{100}, int8_t{-1}}) {
    UniformScene s = uniformScene(v);
    core::LaneGridResult r;
    detail::LaneIndex index;
    detail::coverageAndBaseState(s.c.map, s.c.aoi, s.g, s.fov, p, buf, r, index);
    ASSERT_EQ(r.lanes.size(), s.c.aoi.lanes.size());
    int inside = 0, outside = 0;
    for (std::size_t li = 0; li < r.lanes.size(); ++li) {
      EXPECT_EQ(index.at(s.c.aoi.lanes[li].lane), li);
      ASSERT_EQ(r.lanes[li].cells.size(), s.c.aoi.lanes[li].cells.size());
      for (std::size_t ci = 0; ci < r.lanes[li].cells.size(); ++ci) {
        const core::GridCell& cell = r.lanes[li].cells[ci];
        const core::AoiCell& ac = s.c.aoi.lanes[li].cells[ci];
        EXPECT_EQ(cell.state, cell.base_state);
        EXPECT_NEAR(cell.free + cell.occupied + cell.hidden + cell.unknown, 1.0, 1e-6);
        const double d = ac.center.norm();
        if (d > 58.0 && d < 62.0) continue;  // cells across the field of view's border
        const bool in = d <= 58.0;
        (in ? inside : outside)++;
        // Free and Occupied come from the grid wherever it is; unknown is Hidden in view, Unknown out of it.
        const CellState want = v == 0     ? CellState::Free
                               : v == 100 ? CellState::Occupied
                               : in       ? CellState::Hidden
                                          : CellState::Unknown;
        EXPECT_EQ(cell.base_state, want) << "value " << int(v) << " lane " << ac.lane << " cell " << ci;
      }
    }
    EXPECT_GT(inside, 100);
    EXPECT_GT(outside, 50);
  }
}

TEST(LaneGridSteps, MatchReachPassesOverOnlyLanesNoCentreCanBeOn) {
  // Issue 20: matchObject with prepareMatchReach() skips the projection onto lanes whose centreline is farther from
  // an object's centre than their largest half width and the margin. The same answer as without it, for centres
  // scattered over and beside the roads of two maps (the T-intersection's curved connectors), every heading,
  // moving or not, and margins from 0 to 3 m; and the reach is recomputed when a lane's geometry changes.
  std::mt19937 rng(20);
  std::size_t matched = 0, total = 0;
  namespace o = core::case_study::overtaking;
  for (const bool t : {true, false}) {
    const Case c = t ? makeCase(core::CaseStudy::TIntersection, 3.5, -22.0, M_PI / 2, 1013)
                     : makeCase(core::CaseStudy::Overtaking, 0.0, 0.0, 0.0, o::kMiddleLane[4]);
    ASSERT_FALSE(c.aoi.lanes.empty());
    std::vector<core::detail::CoverageBuffers::MatchReach> reach;
    detail::prepareMatchReach(c.map, c.aoi, reach);
    core::Box2 box;
    for (const auto& l : c.aoi.lanes)
      for (const auto& cell : l.cells)
        for (const auto& v : cell.polygon) box.extend(v);
    std::uniform_real_distribution<double> ux(box.min.x() - 10.0, box.max.x() + 10.0),
        uy(box.min.y() - 10.0, box.max.y() + 10.0), uyaw(-M_PI, M_PI), umargin(0.0, 3.0);
    for (int k = 0; k < 4000; ++k) {
      core::CharacterizerParams p;
      p.lane_match_margin = umargin(rng);
      // Half of them on a lane's centreline, pushed sideways, so that the lateral test decides.
      Point2 centre(ux(rng), uy(rng));
      if (k % 2 == 0) {
        const auto& al = c.aoi.lanes[static_cast<std::size_t>(k / 2) % c.aoi.lanes.size()];
        const core::Lane* lane = c.map.find(al.lane);
        ASSERT_NE(lane, nullptr);
        const double s = std::uniform_real_distribution<double>(0.0, lane->length())(rng);
        const double h = lane->centerline.headingAt(s);
        const double side = std::uniform_real_distribution<double>(-5.0, 5.0)(rng);
        centre = lane->centerline.pointAt(s) + side * Point2(-std::sin(h), std::cos(h));
      }
      const core::TrackedObject o = car(k, centre, uyaw(rng), k % 3 == 0 ? 0.0 : 5.0);
      const auto plain = detail::matchObject(c.map, c.aoi, o, p);
      const auto fast = detail::matchObject(c.map, c.aoi, o, p, &reach);
      ++total;
      ASSERT_EQ(plain.has_value(), fast.has_value()) << "object " << k;
      if (!plain) continue;
      ++matched;
      EXPECT_EQ(plain->lane_index, fast->lane_index);
      EXPECT_EQ(plain->s, fast->s);
      EXPECT_EQ(plain->moving, fast->moving);
    }
  }
  EXPECT_GT(matched, total / 10);  // the lateral test did decide many of them
  // A lane moved sideways: its reach is recomputed (a stale one would pass over the new place).
  Case c = makeCase(core::CaseStudy::Overtaking, 0.0, 0.0, 0.0, o::kMiddleLane[4]);
  std::vector<core::detail::CoverageBuffers::MatchReach> reach;
  detail::prepareMatchReach(c.map, c.aoi, reach);
  const auto right = onLane(c.map, o::kRightLane[1], 20.0);
  core::CharacterizerParams p;
  const core::TrackedObject ob = car(7, right.first, right.second, 5.0);
  ASSERT_TRUE(detail::matchObject(c.map, c.aoi, ob, p, &reach).has_value());
  std::vector<core::Lane> lanes = c.map.lanes();
  std::vector<core::LaneRelations> rel;
  for (const core::Lane& l : lanes) rel.push_back(c.map.relations(l.id));
  for (core::Lane& l : lanes) {
    auto shift = [](core::LaneBound& b) {
      std::vector<Point2> pts = b.line.points();
      for (Point2& q : pts) q += Point2(0.0, 50.0);
      b.line = core::Polyline(std::move(pts));
    };
    shift(l.left);
    shift(l.right);
    l = core::makeLane(l.id, l.left, l.right);
  }
  const core::LaneMap moved(std::move(lanes), std::move(rel), core::LoadReport{});
  core::TrackedObject there = ob;
  there.box.centre += Point2(0.0, 50.0);
  detail::prepareMatchReach(moved, c.aoi, reach);
  const auto plain = detail::matchObject(moved, c.aoi, there, p);
  const auto fast = detail::matchObject(moved, c.aoi, there, p, &reach);
  ASSERT_EQ(plain.has_value(), fast.has_value());
  ASSERT_TRUE(fast.has_value());
  EXPECT_EQ(plain->lane_index, fast->lane_index);
}

TEST(LaneGridSteps, MatchObjectFindsTheLaneAlongWhichItDrives) {
  namespace o = core::case_study::overtaking;
  const Case c = makeCase(core::CaseStudy::Overtaking, 0.0, 0.0, 0.0, o::kMiddleLane[4]);
  core::CharacterizerParams p;
  const auto right = onLane(c.map, o::kRightLane[1], 20.0);
  const auto m = detail::matchObject(c.map, c.aoi, car(7, right.first, right.second, 5.0), p);
  ASSERT_TRUE(m.has_value());
  EXPECT_EQ(c.aoi.lanes[m->lane_index].lane, o::kRightLane[1]);
  EXPECT_NEAR(m->s, 20.0, 1e-6);
  EXPECT_TRUE(m->moving);
  // Stopped and turned round: still on its lane (a box's heading is ambiguous by pi), not moving.
  const auto back = detail::matchObject(c.map, c.aoi, car(7, right.first, right.second + M_PI, 0.0), p);
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(c.aoi.lanes[back->lane_index].lane, o::kRightLane[1]);
  EXPECT_FALSE(back->moving);
  // Moving across the lanes: on none of them. Far off the road: on none.
  EXPECT_FALSE(detail::matchObject(c.map, c.aoi, car(7, right.first, right.second + M_PI / 2, 5.0), p).has_value());
  EXPECT_FALSE(detail::matchObject(c.map, c.aoi, car(7, Point2(20.0, 60.0), 0.0, 5.0), p).has_value());
  // The moving rule: the flag, or with MovingSource::Speed the speed against moving_speed.
  core::TrackedObject slow = car(7, right.first, right.second, 0.3);
  slow.moving = true;
  EXPECT_TRUE(detail::isMoving(slow, p));
  p.moving_source = core::MovingSource::Speed;
  EXPECT_FALSE(detail::isMoving(slow, p));
}

TEST(LaneGridSteps, OccupyUnderFootprintFillsUnseenCellsOnly) {
  namespace o = core::case_study::overtaking;
  for (const int8_t v : {int8_t{-1}, int8_t{0}}) {
    UniformScene s = uniformScene(v);
    core::LaneGridResult r;
    detail::LaneIndex index;
    baseStates(s.c, s.g, s.fov, r, index);
    const auto right = onLane(s.c.map, o::kRightLane[1], 20.0);
    const core::TrackedObject ob = car(7, right.first, right.second, 0.0);
    core::Ring2 a, b;
    detail::occupyUnderFootprint(s.c.map, s.c.aoi, ob, detail::cellReach(s.c.aoi), 0.01, true, a, b, r);
    int occupied = 0;
    for (const auto& l : r.lanes) {
      for (const auto& cell : l.cells) {
        if (cell.state != CellState::Occupied) continue;
        EXPECT_EQ(l.lane, o::kRightLane[1]);
        EXPECT_TRUE(cell.s_end > 17.75 && cell.s_begin < 22.25) << cell.s_begin;
        EXPECT_EQ(cell.occupying_object, 7);
        EXPECT_EQ(cell.base_state, CellState::Occupied);
        ++occupied;
      }
    }
    int under = 0;
    for (const auto& cell : s.c.aoi.find(o::kRightLane[1])->cells) under += cell.s_end > 17.75 && cell.s_begin < 22.25;
    EXPECT_GE(under, 5);
    EXPECT_EQ(occupied, v == 0 ? 0 : under) << "Free stays Free; unseen cells under the car become Occupied";
  }
}

TEST(LaneGridSteps, SafetyAreaIsTheBrakingDistanceAheadOfTheFront) {
  namespace o = core::case_study::overtaking;
  UniformScene s = uniformScene(-1);
  core::CharacterizerParams p;
  core::LaneGridResult r;
  detail::LaneIndex index;
  baseStates(s.c, s.g, s.fov, r, index);
  // 12 m/s, 4.5 m long, its centre 60 m into lanelet 2002: the 12 m safety area runs from 62.25 m to 74.25 m.
  const auto at = onLane(s.c.map, o::kRightLane[1], 60.0);
  const core::TrackedObject ob = car(7, at.first, at.second, 12.0);
  const auto m = detail::matchObject(s.c.map, s.c.aoi, ob, p);
  ASSERT_TRUE(m.has_value());
  detail::CellMarks safety;
  safety.reset(r);
  EXPECT_NEAR(detail::markSafety(s.c.map, index, ob, *m, r, p, safety), 12.0, 1e-9);
  double marked = 0.0;
  for (std::size_t li = 0; li < r.lanes.size(); ++li) {
    for (std::size_t ci = 0; ci < r.lanes[li].cells.size(); ++ci) {
      if (!safety.flag[li][ci]) continue;
      const core::GridCell& cell = r.lanes[li].cells[ci];
      EXPECT_EQ(safety.by[li][ci], 7);
      EXPECT_EQ(r.lanes[li].lane, o::kRightLane[1]);
      EXPECT_GT(cell.s_end, 62.25);
      EXPECT_LT(cell.s_begin, 74.25);
      marked += cell.s_end - cell.s_begin;
    }
  }
  EXPECT_NEAR(marked, 12.0, 2.0) << "whole cells overlapping the 12 m";
  EXPECT_GE(marked, 12.0);
  // Not moving: no area at all.
  detail::CellMarks none;
  none.reset(r);
  EXPECT_EQ(
      detail::markSafety(s.c.map, index, car(7, at.first, at.second, 0.0), {m->lane_index, m->s, false}, r, p, none),
      0.0);
  for (const auto& l : none.flag) EXPECT_EQ(std::count(l.begin(), l.end(), 1), 0);
}

TEST(LaneGridSteps, PrecedenceKeepsFreeAndOccupiedThenProtectedOverSafety) {
  core::LaneGridResult r;
  r.lanes.resize(1);
  const CellState base[] = {CellState::Free,    CellState::Occupied, CellState::Hidden,
                            CellState::Unknown, CellState::Hidden,   CellState::Unknown};
  for (int i = 0; i < 6; ++i) {
    core::GridCell c;
    c.index = static_cast<std::size_t>(i);
    c.s_begin = i;
    c.s_end = i + 1;
    c.base_state = c.state = base[i];
    r.lanes[0].cells.push_back(c);
  }
  detail::CellMarks protect, safety;
  protect.reset(r);
  safety.reset(r);
  safety.mark(r, 0, -1.0, 10.0, 5);   // every cell
  protect.mark(r, 0, -1.0, 4.0, 9);   // cells 0..3
  protect.mark(r, 0, -1.0, 10.0, 3);  // the first object wins: only cells 4, 5 get 3
  detail::applyPrecedence(protect, safety, r);
  const CellState want[] = {CellState::Free,      CellState::Occupied,  CellState::Protected,
                            CellState::Protected, CellState::Protected, CellState::Protected};
  const int32_t cause[] = {-1, -1, 9, 9, 3, 3};
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(r.lanes[0].cells[i].state, want[i]) << i;
    EXPECT_EQ(r.lanes[0].cells[i].cause_object, cause[i]) << i;
  }
  detail::CellMarks no_protect;
  no_protect.reset(r);
  for (auto& c : r.lanes[0].cells) c.state = c.base_state, c.cause_object = -1;
  detail::applyPrecedence(no_protect, safety, r);
  EXPECT_EQ(r.lanes[0].cells[2].state, CellState::Safety);
  EXPECT_EQ(r.lanes[0].cells[3].cause_object, 5);
  EXPECT_EQ(r.lanes[0].cells[0].state, CellState::Free);
}

TEST(LaneGridSteps, SummaryMeasuresFromTheInteractionPoint) {
  // One merging AOI(1) lane, interaction point 10 m from the ego, cells of 1 m walked upstream: Free to 14 m, an
  // Occupied cell (object 4 at 3 m/s) at 14-15 m, Free to 20 m, then Hidden.
  core::AreaOfInterest aoi;
  aoi.lanes.resize(1);
  aoi.lanes[0].lane = 77;
  core::LaneGridResult r;
  r.lanes.resize(1);
  core::GridLane& gl = r.lanes[0];
  gl.lane = 77;
  gl.order = 1;
  gl.type = core::InteractionType::Merging;
  gl.interaction_distance = 10.0;
  gl.speed_limit = 10.0;
  for (int i = 0; i < 20; ++i) {
    core::GridCell c;
    c.index = static_cast<std::size_t>(i);
    c.s_begin = 100.0 - i - 1;
    c.s_end = 100.0 - i;
    c.distance = 10.5 + i;
    c.state = c.base_state = i < 10 ? (i == 4 ? CellState::Occupied : CellState::Free) : CellState::Hidden;
    c.observed = i < 10;
    if (i == 4) c.occupying_object = 4;
    gl.cells.push_back(c);
  }
  core::TrackedObject ob;
  ob.id = 4;
  ob.velocity = Eigen::Vector2d(3.0, 0.0);
  detail::summarizeLanes(aoi, {{77, 0}}, {ob}, r);
  EXPECT_NEAR(gl.visible_distance, 10.0, 1e-9);
  EXPECT_NEAR(gl.worst_case_arrival, 1.0, 1e-9);
  EXPECT_EQ(gl.first_occupied_index, 4);
  EXPECT_EQ(gl.first_occupied_object, 4);
  EXPECT_NEAR(gl.first_occupied_speed, 3.0, 1e-9);
  EXPECT_NEAR(gl.first_occupied_distance, 4.5, 1e-9);
  EXPECT_NEAR(gl.length_by_state[static_cast<int>(CellState::Free)], 9.0, 1e-9);
  EXPECT_NEAR(gl.length_by_state[static_cast<int>(CellState::Hidden)], 10.0, 1e-9);
}

TEST(LaneGridSteps, ProtectedAreaRunsUpstreamOfTheBlocker) {
  namespace t = core::case_study::t_intersection;
  const TBlockers b = tIntersectionBlockers();
  ASSERT_EQ(b.objects.size(), 2u);
  core::CharacterizerParams p;
  core::LaneGridResult r;
  detail::LaneIndex index;
  baseStates(b.c, b.g.view, b.g.fov, r, index);
  detail::CellMarks protect;
  protect.reset(r);
  const auto reach = detail::cellReach(b.c.aoi);
  const auto m = detail::matchObject(b.c.map, b.c.aoi, b.objects[0], p);
  ASSERT_TRUE(m.has_value());
  EXPECT_EQ(b.c.aoi.lanes[m->lane_index].lane, t::kLeftTurnConnector);
  EXPECT_EQ(b.c.aoi.lanes[m->lane_index].order, 2);
  core::Ring2 ca, cb;
  // Standing for less than blocker_min_stationary_s, or moving: not a blocker at all.
  EXPECT_FALSE(detail::mayBlock(*m, 0.5, b.c.aoi, p));
  EXPECT_FALSE(detail::mayBlock({m->lane_index, m->s, true}, 10.0, b.c.aoi, p));
  EXPECT_TRUE(detail::mayBlock(*m, 1.0, b.c.aoi, p));
  const auto m2 = detail::matchObject(b.c.map, b.c.aoi, b.objects[1], p);
  ASSERT_TRUE(m2.has_value());
  std::vector<std::vector<core::LaneId>> blocks;
  // The front car alone stands diagonally across the south half: 1.7 m stay open beside it, nothing is closed.
  detail::markProtected(b.c.map, b.c.aoi, index, {{&b.objects[0], *m}}, reach, p, r, protect, ca, cb, blocks);
  ASSERT_EQ(blocks.size(), 1u);
  EXPECT_TRUE(blocks[0].empty());
  for (const auto& l : protect.flag) EXPECT_EQ(std::count(l.begin(), l.end(), 1), 0);
  // The two together, less than a two-wheeler's width apart, close the eastbound lane from bound to bound.
  detail::markProtected(b.c.map, b.c.aoi, index, {{&b.objects[0], *m}, {&b.objects[1], *m2}}, reach, p, r, protect, ca,
                        cb, blocks);
  ASSERT_EQ(blocks.size(), 2u);
  EXPECT_EQ(blocks[0], std::vector<core::LaneId>{t::kEastboundJunction});
  EXPECT_EQ(blocks[1], std::vector<core::LaneId>{t::kEastboundJunction});
  // On the blocked lane, the cells before the first one under the footprint; nothing on the path's lanes.
  const std::size_t junction = index.at(t::kEastboundJunction);
  double first_under = 1e9;
  for (const auto& ac : b.c.aoi.lanes[junction].cells) {
    for (const auto& o : b.objects) {
      if (o.box.contains(ac.center, 1.0)) first_under = std::min(first_under, ac.s_begin);
    }
  }
  for (std::size_t ci = 0; ci < r.lanes[junction].cells.size(); ++ci) {
    const core::GridCell& cell = r.lanes[junction].cells[ci];
    if (cell.s_end < first_under - 1.0) {
      EXPECT_TRUE(protect.flag[junction][ci]) << cell.s_begin;
    }
    if (cell.s_begin > first_under + 2.0) {
      EXPECT_FALSE(protect.flag[junction][ci]) << cell.s_begin;
    }
  }
  for (std::size_t li = 0; li < r.lanes.size(); ++li) {
    if (b.c.aoi.lanes[li].type == core::InteractionType::Keeping) {
      EXPECT_EQ(std::count(protect.flag[li].begin(), protect.flag[li].end(), 1), 0) << r.lanes[li].lane;
    }
  }
}

TEST(LaneGridSteps, TheBlockerHoldLastsUntilTheChainCouldOpenAGap) {
  // Issue 16, the blocker hold: how far a stopped blocker must move before a gap of min_passing_width (1 m) could
  // open, and how long that takes. Lane 1: y in [-1.75, 1.75].
  const core::Lane lane = interaction_lane_grid::test_support::straight(1, {0, 0}, {100, 0});
  const auto& left = lane.left.line.points();
  const auto& right = lane.right.line.points();
  // A car (4.5 x 1.8 m) straight across the lane, 0.5 m over either bound: to leave 1 m beside it on the right it
  // must draw its 0.5 m back over the bound and 1 m more; less the 0.2 m its true box may be smaller.
  const core::OrientedBox2 across{{50, 0}, M_PI / 2, 4.5, 1.8};
  EXPECT_NEAR(detail::blockerBoundRelease(across, right, left, lane.polygon, 1.0, 0.2), 1.3, 1e-9);
  EXPECT_NEAR(detail::blockerBoundRelease(across, left, right, lane.polygon, 1.0, 0.2), 1.3, 1e-9);
  // One 2 m long inside the lane, 0.3 m from the right bound: 1 - 0.3 - 0.2 = 0.5 m.
  const core::OrientedBox2 inside{{50, -0.45}, M_PI / 2, 2.0, 1.8};
  EXPECT_NEAR(detail::blockerBoundRelease(inside, right, left, lane.polygon, 1.0, 0.2), 0.5, 1e-9);
  // 1.3 m, started up to 0.3 s ago unnoticed at 3 m/s^2 (0.9 m/s now): (sqrt(0.9^2 + 2 x 3 x 1.3) - 0.9) / 3.
  core::CharacterizerParams p;
  EXPECT_NEAR(detail::blockerReleaseTime(1.3, p), (std::sqrt(8.61) - 0.9) / 3.0, 1e-9);
  // From rest after a start delay of 1 s: 1 + sqrt(2 x 1.3 / 3).
  p.blocker_moving_lag_s = 0.0;
  p.blocker_start_delay_s = 1.0;
  EXPECT_NEAR(detail::blockerReleaseTime(1.3, p), 1.0 + std::sqrt(2.6 / 3.0), 1e-9);
  EXPECT_EQ(detail::blockerReleaseTime(0.0, p), 1.0);
  for (auto set : std::vector<std::function<void(core::CharacterizerParams&)>>{
           [](core::CharacterizerParams& q) { q.blocker_max_acceleration_mps2 = 0.0; },
           [](core::CharacterizerParams& q) { q.blocker_moving_lag_s = -0.1; },
           [](core::CharacterizerParams& q) { q.blocker_start_delay_s = std::nan(""); },
           [](core::CharacterizerParams& q) { q.blocker_box_margin_m = 3.0; }}) {
    core::CharacterizerParams q;
    set(q);
    EXPECT_THROW(q.validate(), core::InvalidArgument);
  }

  // The T-intersection's two left-turners close the eastbound lane together: the closed stretch is the cells they
  // cover, and the chain's weakest link (the gap between them, both may move) decides the release.
  namespace t = core::case_study::t_intersection;
  const TBlockers b = tIntersectionBlockers();
  core::CharacterizerParams d;
  core::LaneGridResult r;
  detail::LaneIndex index;
  baseStates(b.c, b.g.view, b.g.fov, r, index);
  detail::CellMarks protect;
  protect.reset(r);
  const auto reach = detail::cellReach(b.c.aoi);
  const auto m0 = detail::matchObject(b.c.map, b.c.aoi, b.objects[0], d);
  const auto m1 = detail::matchObject(b.c.map, b.c.aoi, b.objects[1], d);
  ASSERT_TRUE(m0 && m1);
  core::Ring2 ca, cb;
  std::vector<std::vector<core::LaneId>> blocks;
  std::vector<detail::ClosedLane> closed;
  detail::markProtected(b.c.map, b.c.aoi, index, {{&b.objects[0], *m0}}, reach, d, r, protect, ca, cb, blocks, &closed);
  EXPECT_TRUE(closed.empty()) << "one alone closes nothing";
  detail::markProtected(b.c.map, b.c.aoi, index, {{&b.objects[0], *m0}, {&b.objects[1], *m1}}, reach, d, r, protect, ca,
                        cb, blocks, &closed);
  ASSERT_EQ(closed.size(), 1u);
  const detail::ClosedLane& cl = closed[0];
  EXPECT_EQ(b.c.aoi.lanes[cl.lane_index].lane, t::kEastboundJunction);
  EXPECT_EQ(cl.boxes.size(), 2u);
  double lo = 1e9, hi = -1e9;
  for (const auto& ac : b.c.aoi.lanes[cl.lane_index].cells) {
    for (const auto& o : b.objects) {
      if (core::convexClipArea(ac.polygon, o.box.corners()) > 0.0) {
        lo = std::min(lo, ac.s_begin);
        hi = std::max(hi, ac.s_end);
      }
    }
  }
  EXPECT_DOUBLE_EQ(cl.s_begin, lo);
  EXPECT_DOUBLE_EQ(cl.s_end, hi);
  core::Ring2 c0 = b.objects[0].box.corners(), c1 = b.objects[1].box.corners();
  // Their gap, by brute force over the edges (a check apart from the code's box distance).
  double gap = 1e9;
  for (int i = 0; i < 4; ++i) {
    for (int k = 0; k < 4; ++k) {
      for (int step = 0; step <= 100; ++step) {
        const Point2 p0 = c0[i] + (c0[(i + 1) % 4] - c0[i]) * (step / 100.0);
        for (int step2 = 0; step2 <= 100; ++step2) {
          const Point2 p1 = c1[k] + (c1[(k + 1) % 4] - c1[k]) * (step2 / 100.0);
          gap = std::min(gap, (p1 - p0).norm());
        }
      }
    }
  }
  ASSERT_LT(gap, 1.0);
  EXPECT_LE(cl.release_distance_m, std::max(0.0, 0.5 * (1.0 - gap) - 0.2) + 0.01);
  EXPECT_NEAR(cl.release_s, detail::blockerReleaseTime(cl.release_distance_m, d), 1e-12);
}

TEST(LaneGrid, TheBlockerHoldNeverMakesAnArrivalEarlierNorComesBeforeTheBlockerHasStoodStill) {
  // Issue 16, the blocker hold in the characterizer: a truck (12 x 2.5 m) stopped on the left-turn connector across
  // the eastbound lane, seen from the east along that lane. It closes the lane (Protected) with a release of 0.70 s,
  // longer than a frame. Against the same frames with a release of nearly 0 (15 m/s^2, moving for 3 s unnoticed):
  // no arrival is earlier, and before the truck has stood still for blocker_min_stationary_s (1 s) nothing differs.
  // Measured, not asserted: the hold does not engage here (no arrival is later either): the truck stands obliquely
  // (the closed stretch is 9 m of the lane), and in its middle cell 0.84 m^2 lie ahead of it that the grid does not
  // see free (0.08 m^2 free), so the characterizer cannot rule out a road user ahead of it in its stretch (see
  // docs/earliest_arrival.md "Blocker hold"); the hold itself is tested on the tracker (hidden_space_test).
  namespace t = core::case_study::t_intersection;
  const Case c = makeCase(core::CaseStudy::TIntersection, 3.5, -22.0, M_PI / 2, t::kEastboundEast);
  const core::Conflict* across = nullptr;
  for (const auto& k : c.map.relations(t::kLeftTurnConnector).conflicts) {
    if (k.other == t::kEastboundJunction) across = &k;
  }
  ASSERT_NE(across, nullptr);
  const auto at = onLane(c.map, t::kLeftTurnConnector, 0.5 * (across->s_begin + across->s_end));
  core::TrackedObject bus = car(7, at.first, at.second, 0.0);
  bus.cls = core::ObjectClass::Truck;
  bus.box.length = 12.0;
  bus.box.width = 2.5;
  bus.height = 3.0;
  const std::vector<core::TrackedObject> objects{bus};
  const test_support::VisibilityGrid g = visibilityGrid(Point2(10.0, -1.75), 70.0, {bus.box});
  core::CharacterizerParams fast;
  fast.blocker_max_acceleration_mps2 = 15.0;
  fast.blocker_moving_lag_s = 3.0;
  core::LaneGridCharacterizer held, free_to_go(fast);
  int later = 0, earlier = 0, before_differs = 0, blocks = 0;
  double most = 0.0;
  for (int k = 0; k <= 25; ++k) {
    const int64_t stamp = k * 100'000'000LL;
    const core::LaneGridResult ra = held.characterize(c.map, c.aoi, g.view, g.fov, objects, stamp);
    const core::LaneGridResult rz = free_to_go.characterize(c.map, c.aoi, g.view, g.fov, objects, stamp);
    ASSERT_EQ(ra.lanes.size(), rz.lanes.size());
    for (const auto& u : ra.objects) {
      blocks += std::count(u.blocks.begin(), u.blocks.end(), t::kEastboundJunction) > 0 ? 1 : 0;
    }
    for (std::size_t li = 0; li < ra.lanes.size(); ++li) {
      for (std::size_t ci = 0; ci < ra.lanes[li].cells.size(); ++ci) {
        const double x = ra.lanes[li].cells[ci].earliest_arrival, y = rz.lanes[li].cells[ci].earliest_arrival;
        if (k < 10) {
          before_differs += std::abs(x - y) > 1e-9 ? 1 : 0;
          continue;
        }
        later += x > y + 1e-9 ? 1 : 0;
        earlier += x < y - 1e-9 ? 1 : 0;
        if (x > y + 1e-9) most = std::max(most, x - y);
      }
    }
  }
  EXPECT_GT(blocks, 0) << "the bus closes the eastbound lane";
  EXPECT_EQ(before_differs, 0) << "newly stopped: no protection, no hold";
  EXPECT_EQ(earlier, 0);
  // Whenever it engages, by at most the release (here 0.70 s: the truck's weakest link is 1.36 m).
  EXPECT_LE(most, 0.71) << later << " cells later";
}

// ------------------------------------------------------------------ Protected, corrected (issue 16)

TEST(LaneGridProtected, ACarCrossingAtSpeedProtectsNothing) {
  // Seen on a new scenario: a car crossing the eastbound lane at 5 m/s (on the left-turn connector, AOI(2)) made
  // the lane and its 138 m predecessor Protected. A moving road user blocks nothing: it is gone a moment later.
  namespace t = core::case_study::t_intersection;
  TBlockers b = tIntersectionBlockers();
  ASSERT_EQ(b.objects.size(), 2u);
  std::vector<core::TrackedObject> objects{b.objects[0]};
  objects[0].velocity = 5.0 * Eigen::Vector2d(std::cos(objects[0].box.yaw), std::sin(objects[0].box.yaw));
  objects[0].moving = true;
  core::LaneGridCharacterizer ch;
  const core::LaneGridResult r = settled(ch, b.c, b.g, objects);
  // Standing still there with the second car, the two close the lane.
  core::LaneGridCharacterizer ch_still;
  EXPECT_GT(protectedCells(settled(ch_still, b.c, b.g, b.objects)), 20);
  ASSERT_EQ(r.objects.size(), 1u);
  EXPECT_EQ(r.objects[0].lane, t::kLeftTurnConnector);
  EXPECT_TRUE(r.objects[0].blocks.empty());
  EXPECT_EQ(protectedCells(r), 0);
}

TEST(LaneGridProtected, ABoxSpillingIntoALaneDoesNotCloseIt) {
  // Seen: a bus whose box spilled into the next lane declared that open lane unreachable. A 12 m bus waiting at
  // the start of the left-turn connector, its front 0.1 m, 0.5 m or 1.5 m into the eastbound lane (3.5 m wide):
  // 3.4, 3.0 or 2.0 m stay open beside it, so nothing is Protected.
  namespace t = core::case_study::t_intersection;
  TBlockers b = tIntersectionBlockers();
  const core::Lane& east = b.c.map.lane(t::kEastboundJunction);
  const double y_edge = east.boundsAt(12.0).second.y() < east.boundsAt(12.0).first.y() ? east.boundsAt(12.0).second.y()
                                                                                       : east.boundsAt(12.0).first.y();
  ASSERT_NEAR(y_edge, -3.5, 1e-6) << "the eastbound lane's southern bound";
  for (const double spill : {0.1, 0.5, 1.5}) {
    core::TrackedObject bus = car(5, Point2(0.0, y_edge + spill - 6.0), M_PI / 2, 0.0);
    bus.cls = core::ObjectClass::Truck;
    bus.box.length = 12.0;
    bus.box.width = 2.5;
    core::LaneGridCharacterizer ch;
    const auto g = visibilityGrid(Point2(3.5, -21.0), 70.0, {bus.box});
    const core::LaneGridResult r = settled(ch, b.c, g, {bus});
    ASSERT_EQ(r.objects.size(), 1u) << spill;
    EXPECT_EQ(r.objects[0].lane, t::kLeftTurnConnector) << spill;
    EXPECT_TRUE(r.objects[0].blocks.empty()) << "spill " << spill << " m";
    EXPECT_EQ(protectedCells(r), 0) << "spill " << spill << " m";
  }
  // Across all but 0.5 m of the lane: too narrow even for a two-wheeler, the lane behind it is Protected.
  core::TrackedObject bus = car(5, Point2(0.0, y_edge + 3.0 - 6.0), M_PI / 2, 0.0);
  bus.box.length = 12.0;
  bus.box.width = 2.5;
  core::LaneGridCharacterizer ch;
  const auto g = visibilityGrid(Point2(3.5, -21.0), 70.0, {bus.box});
  const core::LaneGridResult r = settled(ch, b.c, g, {bus});
  ASSERT_EQ(r.objects.size(), 1u);
  EXPECT_EQ(r.objects[0].blocks, std::vector<core::LaneId>{t::kEastboundJunction});
  EXPECT_GT(countState(*r.find(t::kEastboundJunction), CellState::Protected), 5);
}

TEST(LaneGridProtected, ProtectionStopsAtAPredecessorThatAlsoLeadsIntoTheAoi) {
  // The blockers close the eastbound lane through the junction; its predecessor (the lane from the west) also leads
  // to the right turn into the stem. When that turn is an AOI lane (made so here: its traffic could reach the
  // ego's path round the blockers), protection must not flow into the predecessor.
  namespace t = core::case_study::t_intersection;
  TBlockers b = tIntersectionBlockers();
  const auto& succ = b.c.map.relations(t::kEastboundWest).successors;
  ASSERT_NE(std::find(succ.begin(), succ.end(), t::kEastboundToStem), succ.end());
  ASSERT_EQ(b.c.aoi.find(t::kEastboundToStem), nullptr);
  core::AoiLane turn;
  turn.lane = t::kEastboundToStem;
  turn.order = 2;
  turn.type = core::InteractionType::Crossing;
  b.c.aoi.lanes.push_back(turn);
  core::LaneGridCharacterizer ch;
  const core::LaneGridResult r = settled(ch, b.c, b.g, b.objects);
  bool blocks = false;
  for (const auto& u : r.objects) {
    blocks |= std::find(u.blocks.begin(), u.blocks.end(), t::kEastboundJunction) != u.blocks.end();
  }
  EXPECT_TRUE(blocks) << "the blocked lane itself";
  EXPECT_EQ(countState(*r.find(t::kEastboundWest), CellState::Protected), 0);
  // Without the turn in the AOI (its traffic leaves the AOI: it cannot reach the path) the lane from the west is
  // Protected as before.
  b.c.aoi.lanes.pop_back();
  core::LaneGridCharacterizer ch2;
  EXPECT_GT(countState(*settled(ch2, b.c, b.g, b.objects).find(t::kEastboundWest), CellState::Protected), 20);
}

TEST(LaneGridSummary, VisibleDistanceCountsWhatTheGridObservedNotWhatObjectsAdd) {
  // Seen on the T-intersection snapshot: "visible 100 m, all seen" with a far limit of 79.5 m, because Protected
  // cells out of view counted as seen. The blockers' scene with a 70 m sensor: the lane from the west is Protected
  // beyond the field of view, yet the visible distance stops at the first cell the grid did not observe.
  namespace t = core::case_study::t_intersection;
  const TBlockers b = tIntersectionBlockers();
  core::LaneGridCharacterizer ch;
  const core::LaneGridResult r = settled(ch, b.c, b.g, b.objects);
  const core::GridLane* west = r.find(t::kEastboundWest);
  ASSERT_NE(west, nullptr);
  double first_unobserved = 1e9;
  int protected_unobserved = 0;
  for (const core::GridLane* l : {r.find(t::kEastboundJunction), west}) {
    ASSERT_NE(l, nullptr);
    for (const auto& c : l->cells) {
      const double from = std::max(west->interaction_distance, c.distance - 0.5 * (c.s_end - c.s_begin));
      if (c.distance + 0.5 * (c.s_end - c.s_begin) < west->interaction_distance) continue;
      if (c.base_state == CellState::Free) {
        EXPECT_TRUE(c.observed) << c.s_begin;
      }
      if (c.base_state == CellState::Hidden || c.base_state == CellState::Unknown) {
        EXPECT_FALSE(c.observed);
      }
      if (!c.observed) first_unobserved = std::min(first_unobserved, from);
      protected_unobserved += !c.observed && c.state == CellState::Protected;
    }
  }
  EXPECT_GT(protected_unobserved, 10);
  EXPECT_NEAR(west->visible_distance, first_unobserved - west->interaction_distance, 1e-9);
  double reach = 0.0;
  for (const auto& c : west->cells) reach = std::max(reach, c.distance + 0.5 * (c.s_end - c.s_begin));
  EXPECT_LT(west->visible_distance, reach - west->interaction_distance - 10.0) << "not all seen";
}

TEST(LaneGridProtected, TIntersectionProtectionHoldsWhenTheTurnLanesLineIsDashed) {
  // Issue 16: with the line beside the left-turn lane dashed (a lane change permitted, simulated here with
  // include_forbidden_lane_changes), the left-turn lane was an AOI(1) "changing" lane. With the paper's orders it is
  // AOI(2): the cars waiting on its connector still protect the lane from the west.
  namespace t = core::case_study::t_intersection;
  TBlockers b = tIntersectionBlockers();
  core::AoiParams p;
  p.include_forbidden_lane_changes = true;
  b.c.aoi = core::computeAreaOfInterest(b.c.map, b.c.route, {3.5, -22.0}, M_PI / 2, 0.0, p);
  ASSERT_NE(b.c.aoi.find(t::kLeftTurnLane), nullptr);
  EXPECT_EQ(b.c.aoi.find(t::kLeftTurnLane)->order, 2);
  core::LaneGridCharacterizer ch;
  const core::LaneGridResult r = settled(ch, b.c, b.g, b.objects);
  EXPECT_GT(countState(*r.find(t::kEastboundWest), CellState::Protected), 20);
}

TEST(LaneGrid, ATrucksSideReturnsDoNotOccupyTheNextLaneButACarInTheLaneAlwaysDoes) {
  // Issue 15, the sliver rule: a truck on the right lane whose side returns straddle the lane line put a strip of
  // occupied grid cells 0.03 m into the middle lane (0.03 m^2 per metre of it, under 1 % of a cell); a car in the
  // middle lane ahead of the ego shows its rear face (a 0.2 m band, 0.36 m^2) and hides its body. Over eleven positions
  // of the car, 0.1 m apart across a cell boundary: no middle-lane cell beside the truck is Occupied (nor Free:
  // occupied evidence below occupied_min_area keeps a cell from being Free), while every cell the car's footprint
  // covers is Occupied (its face from the grid, the rest from its tracked box), and without tracking the face's cells
  // are Occupied or Hidden, never Free. The old rule (0.01 m^2, a quarter of a grid cell) made the truck's neighbours
  // Occupied.
  namespace o = core::case_study::overtaking;
  UniformScene s = uniformScene(0);
  const core::Lane& right = s.c.map.lane(o::kRightLane[1]);
  const double y_line = right.left.line.points().front().y();  // the line between the right and the middle lane
  ASSERT_NEAR(right.left.line.points().back().y(), y_line, 1e-5) << "a straight road along x (projected map)";
  // Grid rows at y_line + 0.03 + 0.2 k: the truck's side row [y_line - 0.17, y_line + 0.03] spills 0.03 m over the
  // line.
  s.g.origin = Point2(-100.0, y_line + 0.03 - 100.0);
  const double res = s.g.resolution;
  auto cellOf = [&](const Point2& p) {
    return std::make_pair(static_cast<int>(std::floor((p.x() - s.g.origin.x()) / res)),
                          static_cast<int>(std::floor((p.y() - s.g.origin.y()) / res)));
  };
  auto set = [&](int col, int row, int8_t v) {
    s.data[static_cast<std::size_t>(row) * static_cast<std::size_t>(s.g.width) + col] = v;
  };
  const auto truck_at = onLane(s.c.map, o::kRightLane[1], 25.0);
  core::TrackedObject truck = car(1, truck_at.first + Point2(0.0, (y_line - 0.05 - 1.25) - truck_at.first.y()), 0.0,
                                  8.0);  // its left side 0.05 m inside the right lane
  truck.cls = core::ObjectClass::Truck;
  truck.box.length = 10.0;
  truck.box.width = 2.5;
  const int side_row = cellOf(Point2(0.0, y_line)).second;
  const int truck_c0 = cellOf(truck.box.centre - Point2(5.0, 0.0)).first;
  const int truck_c1 = cellOf(truck.box.centre + Point2(5.0, 0.0)).first;
  for (int col = truck_c0; col <= truck_c1; ++col) set(col, side_row, 100);
  const std::vector<int8_t> with_truck = s.data;
  const core::AoiLane* middle = s.c.aoi.find(o::kMiddleLane[1]);
  ASSERT_NE(middle, nullptr);
  int positions = 0;
  for (int k = 0; k <= 10; ++k) {
    s.data = with_truck;
    s.g.data = s.data.data();
    // The car 40 m ahead on the middle lane; its rear face the grid columns of a 0.2 m band at its rear, its body
    // unseen.
    const auto at = onLane(s.c.map, o::kMiddleLane[1], 40.0 + 0.1 * k);
    const core::TrackedObject c = car(2, at.first, at.second, 0.0);
    const double rear = c.box.centre.x() - 0.5 * c.box.length;
    for (int col = cellOf(Point2(rear, 0.0)).first; col <= cellOf(Point2(rear + c.box.length, 0.0)).first; ++col) {
      for (int row = cellOf(Point2(0.0, -0.9)).second; row <= cellOf(Point2(0.0, 0.9)).second; ++row) {
        // Returns off the face land in the grid cells the face passes through (a 0.2 m band from it).
        const double x0 = s.g.origin.x() + col * res, y = s.g.origin.y() + (row + 0.5) * res;
        if (std::abs(y - c.box.centre.y()) > 0.5 * c.box.width) continue;
        if (x0 < rear + 0.2 && x0 + res > rear) {
          set(col, row, 100);
        } else if (c.box.contains(Point2(x0 + 0.5 * res, y))) {
          set(col, row, -1);
        }
      }
    }
    // Its shadow: the middle of the lane unseen for 20 m behind its face.
    for (int col = cellOf(Point2(rear + 0.2, 0.0)).first; col <= cellOf(Point2(rear + 20.0, 0.0)).first; ++col) {
      for (int row = cellOf(Point2(0.0, -1.2)).second; row <= cellOf(Point2(0.0, 1.2)).second; ++row) {
        const double x = s.g.origin.x() + (col + 0.5) * res;
        if (x >= rear + 0.2) set(col, row, -1);
      }
    }
    for (const double min_area : {0.01, core::CharacterizerParams().occupied_min_area}) {
      for (const bool tracked : {true, false}) {
        core::CharacterizerParams p;
        p.occupied_min_area = min_area;
        p.occupied_from_objects = tracked;
        core::LaneGridCharacterizer ch(p);
        const core::LaneGridResult r = ch.characterize(s.c.map, s.c.aoi, s.g, s.fov, {truck, c});
        const core::GridLane* gl = r.find(o::kMiddleLane[1]);
        ASSERT_NE(gl, nullptr);
        int beside_truck_occupied = 0, beside_truck = 0, car_cells = 0;
        for (std::size_t ci = 0; ci < gl->cells.size(); ++ci) {
          const core::GridCell& cell = gl->cells[ci];
          const core::Ring2& poly = middle->cells[ci].polygon;
          const double under_car = core::convexClipArea(poly, c.box.corners());
          const double beside = std::min(cell.s_end, truck.box.centre.x() + 5.0) -
                                std::max(cell.s_begin, truck.box.centre.x() - 5.0);  // stations are x here
          if (beside > 0.5) {
            ++beside_truck;
            beside_truck_occupied += cell.state == CellState::Occupied ? 1 : 0;
            if (min_area > 0.01) {
              EXPECT_NE(cell.state, CellState::Free) << "occupied evidence is not free";
            }
          }
          if (under_car < 0.01) continue;
          ++car_cells;
          if (tracked) {
            EXPECT_EQ(cell.state, CellState::Occupied)
                << "car at +" << 0.1 * k << " m, cell " << ci << " under it " << under_car << " m^2, min " << min_area;
          } else {
            EXPECT_NE(cell.state, CellState::Free) << "car at +" << 0.1 * k << " m, cell " << ci;
          }
        }
        EXPECT_GE(beside_truck, 8);
        EXPECT_GE(car_cells, 5);
        if (min_area > 0.01) {
          EXPECT_EQ(beside_truck_occupied, 0) << "the truck's side returns made its neighbours Occupied";
        } else {
          EXPECT_GE(beside_truck_occupied, 8) << "the old rule: any quarter of a grid cell";
        }
      }
    }
    ++positions;
  }
  EXPECT_EQ(positions, 11);
  core::CharacterizerParams bad;
  bad.occupied_min_area = -0.1;
  EXPECT_THROW(bad.validate(), core::InvalidArgument);
  bad.occupied_min_area = 2.5;
  EXPECT_THROW(bad.validate(), core::InvalidArgument);
  bad.occupied_min_area = NAN;
  EXPECT_THROW(bad.validate(), core::InvalidArgument);
}
