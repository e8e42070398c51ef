#include "interaction_lane_grid/core/grid/lane_grid.hpp"

#include "interaction_lane_grid/core/grid/lane_grid_steps.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>
#include <string>
#include <unordered_map>
#include <unordered_set>

#include "interaction_lane_grid/core/common/errors.hpp"
#include "interaction_lane_grid/core/common/input_checks.hpp"

namespace interaction_lane_grid {
namespace core {

const char* toString(CellState s) {
  switch (s) {
    case CellState::Free:
      return "free";
    case CellState::Occupied:
      return "occupied";
    case CellState::Protected:
      return "protected";
    case CellState::Safety:
      return "safety";
    case CellState::Hidden:
      return "hidden";
    case CellState::Unknown:
      return "unknown";
  }
  return "unknown";
}

void CharacterizerParams::validate() const {
  auto bad = [](const std::string& field, double v, const std::string& rule) {
    throw InvalidArgument("characterizer parameter " + field + " = " + std::to_string(v) + " " + rule);
  };
  if (occupied_threshold < 1 || occupied_threshold > 100)
    bad("occupied_threshold", occupied_threshold, "must be in [1, 100]");
  if (free_threshold < 0 || free_threshold >= occupied_threshold) {
    bad("free_threshold", free_threshold, "must be in [0, occupied_threshold)");
  }
  if (!(occupied_min_grid_cells >= 0.0)) bad("occupied_min_grid_cells", occupied_min_grid_cells, "must be >= 0");
  if (!(occupied_min_area >= 0.0 && occupied_min_area <= 2.0)) {
    bad("occupied_min_area", occupied_min_area, "must be in [0, 2] [m^2]");
  }
  if (!(free_fraction > 0.0 && free_fraction <= 1.0)) bad("free_fraction", free_fraction, "must be in (0, 1]");
  if (!(deceleration < 0.0) || !std::isfinite(deceleration)) bad("deceleration", deceleration, "must be < 0");
  if (!(moving_speed >= 0.0)) bad("moving_speed", moving_speed, "must be >= 0");
  for (const auto& [name, c] : {std::make_pair("pedestrian", pedestrian), std::make_pair("two_wheeler", two_wheeler)}) {
    if (!(c.deceleration < 0.0) || !std::isfinite(c.deceleration)) {
      bad(std::string(name) + ".deceleration", c.deceleration, "must be < 0 [m/s^2]");
    }
    if (!(c.moving_speed >= 0.0) || !std::isfinite(c.moving_speed)) {
      bad(std::string(name) + ".moving_speed", c.moving_speed, "must be >= 0 [m/s]");
    }
  }
  if (!(pedestrian_max_speed > 0.0) || !std::isfinite(pedestrian_max_speed)) {
    bad("pedestrian_max_speed", pedestrian_max_speed, "must be > 0 [m/s]");
  }
  if (moving_source != MovingSource::Flag && moving_source != MovingSource::Speed) {
    bad("moving_source", static_cast<double>(moving_source), "must be Flag or Speed");
  }
  if (!(lane_match_margin >= 0.0)) bad("lane_match_margin", lane_match_margin, "must be >= 0");
  if (!(lane_match_heading > 0.0 && lane_match_heading <= M_PI)) {
    bad("lane_match_heading", lane_match_heading, "must be in (0, pi]");
  }
  if (!(default_speed_limit > 0.0)) bad("default_speed_limit", default_speed_limit, "must be > 0");
  if (!(blocker_min_stationary_s >= 0.0) || !std::isfinite(blocker_min_stationary_s)) {
    bad("blocker_min_stationary_s", blocker_min_stationary_s, "must be >= 0 [s]");
  }
  if (!(min_passing_width > 0.0) || !std::isfinite(min_passing_width)) {
    bad("min_passing_width", min_passing_width, "must be > 0 [m]");
  }
  if (!(blocker_min_overlap_area > 0.0) || !std::isfinite(blocker_min_overlap_area)) {
    bad("blocker_min_overlap_area", blocker_min_overlap_area, "must be > 0 [m^2]");
  }
  if (!(blocker_max_acceleration_mps2 > 0.0 && blocker_max_acceleration_mps2 <= 15.0)) {
    bad("blocker_max_acceleration_mps2", blocker_max_acceleration_mps2, "must be in (0, 15] [m/s^2]");
  }
  if (!(blocker_moving_lag_s >= 0.0 && blocker_moving_lag_s <= 3.0)) {
    bad("blocker_moving_lag_s", blocker_moving_lag_s, "must be in [0, 3] [s]");
  }
  if (!(blocker_start_delay_s >= 0.0 && blocker_start_delay_s <= 10.0)) {
    bad("blocker_start_delay_s", blocker_start_delay_s, "must be in [0, 10] [s]");
  }
  if (!(blocker_box_margin_m >= 0.0 && blocker_box_margin_m <= 2.0)) {
    bad("blocker_box_margin_m", blocker_box_margin_m, "must be in [0, 2] [m]");
  }
  if (!(seen_margin >= 0.0 && seen_margin <= 2.0)) bad("seen_margin", seen_margin, "must be in [0, 2] [m]");
  HiddenSpaceParams h = hidden_space;  // its speed limit is ours
  h.default_speed_limit_mps = default_speed_limit;
  h.validate();
  arrival.validate();
}

std::size_t LaneGridResult::cellCount() const {
  std::size_t n = 0;
  for (const auto& l : lanes) n += l.cells.size();
  return n;
}

const GridLane* LaneGridResult::find(LaneId id) const {
  for (const auto& l : lanes)
    if (l.lane == id) return &l;
  return nullptr;
}

namespace detail {
void CoverageBuffers::setThresholds(const CharacterizerParams& p) {
  // Grid value -> 0 free, 1 occupied, 2 unknown: one table lookup per grid cell instead of a chain of branches.
  for (int b = 0; b < 256; ++b) {
    const int v = static_cast<int8_t>(static_cast<uint8_t>(b));
    value_class[static_cast<std::size_t>(b)] = v >= p.occupied_threshold           ? 1
                                               : (v >= 0 && v <= p.free_threshold) ? 0
                                                                                   : 2;
  }
  // The integrator's tables: unknown in view is class 2 (hidden), out of view 3 (not counted).
  std::array<uint8_t, 256> out_of_view = value_class;
  for (uint8_t& k : out_of_view) k = k == 2 ? 3 : k;
  tables.set(0, value_class);
  tables.set(1, out_of_view);
  integrator.setClassTable(0, value_class);
  integrator.setClassTable(1, out_of_view);
}
}  // namespace detail

namespace {
CharacterizerParams withHiddenSpaceSpeed(CharacterizerParams p) {
  p.validate();
  p.hidden_space.default_speed_limit_mps = p.default_speed_limit;
  p.arrival.speed_factor = p.hidden_space.speed_factor;
  return p;
}
}  // namespace

LaneGridCharacterizer::LaneGridCharacterizer(const CharacterizerParams& params)
    : params_(withHiddenSpaceSpeed(params)), hidden_(params_.hidden_space) {
  coverage_.setThresholds(params_);
}

namespace {

/// Below this speed a velocity's direction is noise [m/s]: a moving object's heading then comes from its box.
constexpr double kMinHeadingSpeed = 0.1;

// Field of view as per-row spans (even-odd rule on each grid row's centre line), built edge by edge in one pass
// per frame (a row-by-row build would test every edge once per row).
class FovRows {
 public:
  FovRows(const Ring2& fov, const GridView& g, std::vector<double>& xs, std::vector<int>& start)
      : fov_(fov), g_(g), xs_(xs), start_(start) {
    for (const auto& p : fov_) box_.extend(p);
    const int h = std::max(g.height, 0);
    start_.assign(static_cast<std::size_t>(h) + 1, 0);
    xs_.clear();
    if (fov_.size() < 3 || h == 0 || !(g.resolution > 0.0)) return;
    // Count the crossings per row, then fill them (CSR layout), then sort each row's few crossings.
    const std::size_t n = fov_.size();
    auto rowsOf = [&](const Point2& a, const Point2& b, int* r0, int* r1) {
      const double lo = std::min(a.y(), b.y()), hi = std::max(a.y(), b.y());
      // Rows whose centre y = origin + (r + 0.5) res lies in [lo, hi).
      // Clamped as doubles: a far vertex's row overflows an int.
      const double f0 = std::ceil((lo - g.origin.y()) / g.resolution - 0.5);
      const double f1 = std::ceil((hi - g.origin.y()) / g.resolution - 0.5) - 1.0;
      *r0 = static_cast<int>(std::clamp(f0, 0.0, static_cast<double>(h)));
      *r1 = static_cast<int>(std::clamp(f1, -1.0, static_cast<double>(h - 1)));
    };
    for (std::size_t i = 0, j = n - 1; i < n; j = i++) {
      int r0, r1;
      rowsOf(fov_[i], fov_[j], &r0, &r1);
      for (int r = r0; r <= r1; ++r) ++start_[static_cast<std::size_t>(r) + 1];
    }
    for (int r = 0; r < h; ++r) start_[static_cast<std::size_t>(r) + 1] += start_[static_cast<std::size_t>(r)];
    xs_.resize(static_cast<std::size_t>(start_.back()));
    std::vector<int>& fill = fill_;
    fill.assign(start_.begin(), start_.end() - 1);
    for (std::size_t i = 0, j = n - 1; i < n; j = i++) {
      const Point2& a = fov_[i];
      const Point2& b = fov_[j];
      int r0, r1;
      rowsOf(a, b, &r0, &r1);
      for (int r = r0; r <= r1; ++r) {
        const double y = g.origin.y() + (r + 0.5) * g.resolution;
        xs_[static_cast<std::size_t>(fill[static_cast<std::size_t>(r)]++)] =
            a.x() + (y - a.y()) * (b.x() - a.x()) / (b.y() - a.y());
      }
    }
    for (int r = 0; r < h; ++r) {
      std::sort(xs_.begin() + start_[static_cast<std::size_t>(r)],
                xs_.begin() + start_[static_cast<std::size_t>(r) + 1]);
    }
    cols_.resize(xs_.size());
    cols_ready_.assign(static_cast<std::size_t>(h), 0);
  }
  bool inside(int col, int row) {
    if (fov_.size() < 3) return false;  // no field of view: nothing unknown is in view
    if (row < 0 || row >= g_.height) return pointInRing(fov_, cellCentre(col, row));
    return inRow(row, g_.origin.x() + (col + 0.5) * g_.resolution);
  }
  /// Columns [lo, hi] of a grid row (inside the grid) in runs in or out of view, left to right:
  /// run(c0, c1, in_view). A cell is in view when its centre x lies in one of the row's spans [xs[i], xs[i + 1]);
  /// the runs' ends are found from the row's sorted crossings, a few per row instead of a test per cell.
  template <typename Run>
  void forEachRun(int row, int lo, int hi, Run&& run) {
    if (fov_.size() < 3) {  // no field of view: nothing is in view
      run(lo, hi, false);
      return;
    }
    int i = start_[static_cast<std::size_t>(row)];
    const int e = start_[static_cast<std::size_t>(row) + 1];
    // A cell's centre is at or right of crossing j exactly when its column is at least cols_[j].
    const int* k = rowColumns(row);
    // The first span not ending left of column lo, by bisection (a jagged field of view crosses a row many times).
    const int p = static_cast<int>(std::upper_bound(k + i, k + e, lo) - k);
    i = (p - i) % 2 == 1 ? p - 1 : p;
    for (int c = lo; c <= hi;) {
      while (i + 1 < e && c >= k[i + 1]) i += 2;  // spans ending left of the cell
      if (i + 1 >= e) {
        run(c, hi, false);
        return;
      }
      const bool in_view = c >= k[i];
      const int end = std::min(hi + 1, in_view ? k[i + 1] : k[i]);  // > c
      run(c, end - 1, in_view);
      c = end;
    }
  }
  bool inside(const Point2& p) {
    if (fov_.size() < 3 || !box_.contains(p)) return false;
    const double row = std::floor((p.y() - g_.origin.y()) / g_.resolution);
    if (row >= 0 && row < g_.height && g_.resolution > 0.0) return inRow(static_cast<int>(row), p.x());
    return pointInRing(fov_, p);
  }

 private:
  bool inRow(int row, double x) const {
    const int b = start_[static_cast<std::size_t>(row)], e = start_[static_cast<std::size_t>(row) + 1];
    for (int i = b; i + 1 < e; i += 2) {
      if (x >= xs_[static_cast<std::size_t>(i)] && x < xs_[static_cast<std::size_t>(i) + 1]) return true;
    }
    return false;
  }
  Point2 cellCentre(int col, int row) const {
    return g_.origin + Point2((col + 0.5) * g_.resolution, (row + 0.5) * g_.resolution);
  }
  const Ring2& fov_;
  const GridView& g_;
  std::vector<double>& xs_;
  std::vector<int>& start_;
  // cols_[j]: the first column whose centre x0 + c res is at or right of crossing xs_[j] (0..width), made for a row
  // when a run first asks for it: a division and a rounding per crossing, not per run.
  const int* rowColumns(int row) {
    const std::size_t r = static_cast<std::size_t>(row);
    if (!cols_ready_[r]) {
      const double x0 = g_.origin.x() + 0.5 * g_.resolution, res = g_.resolution;
      const int w = g_.width;
      auto x = [&](int c) { return x0 + c * res; };
      for (int j = start_[r]; j < start_[r + 1]; ++j) {
        const double v = xs_[static_cast<std::size_t>(j)];
        const double f = std::ceil((v - x0) / res);
        int c = f <= 0.0 ? 0 : f >= w ? w : static_cast<int>(f);
        while (c > 0 && x(c - 1) >= v) --c;
        while (c < w && x(c) < v) ++c;
        cols_[static_cast<std::size_t>(j)] = c;
      }
      cols_ready_[r] = 1;
    }
    return cols_.data();
  }
  std::vector<int> fill_;
  std::vector<int> cols_;
  std::vector<uint8_t> cols_ready_;
  Box2 box_;
};

bool segmentsCross(const Point2& a, const Point2& b, const Point2& c, const Point2& d) {
  auto cross = [](const Point2& o, const Point2& p, const Point2& q) {
    return (p.x() - o.x()) * (q.y() - o.y()) - (p.y() - o.y()) * (q.x() - o.x());
  };
  const double d1 = cross(c, d, a), d2 = cross(c, d, b), d3 = cross(a, b, c), d4 = cross(a, b, d);
  return ((d1 > 0) != (d2 > 0)) && ((d3 > 0) != (d4 > 0));
}

// Do a box footprint and a cell polygon share area (or touch)?
bool overlaps(const OrientedBox2& box, const Ring2& box_corners, const Ring2& cell) {
  for (const auto& p : cell)
    if (box.contains(p)) return true;
  for (const auto& p : box_corners)
    if (pointInRing(cell, p)) return true;
  for (std::size_t i = 0; i < cell.size(); ++i) {
    for (std::size_t k = 0; k < 4; ++k) {
      if (segmentsCross(cell[i], cell[(i + 1) % cell.size()], box_corners[k], box_corners[(k + 1) % 4])) return true;
    }
  }
  return false;
}

double angleDiff(double a, double b) { return std::abs(wrapAngle(a - b)); }

}  // namespace

void LaneGridCharacterizer::checkInputs(const GridView& grid, const Ring2& fov, const AreaOfInterest& aoi,
                                        const std::vector<TrackedObject>& objects) {
  if (grid.data != nullptr || grid.width != 0 || grid.height != 0) checkGridView(grid);
  checkRing(fov, "field of view");
  // The cells' names are made only for a ring that fails (making them for every cell cost a few % of a frame).
  // usablePoint without a branch per coordinate: |v| <= kMaxCoordinateM fails for NaN and infinity too.
  static_assert(std::isfinite(kMaxCoordinateM), "the range test must reject infinity");
  auto usable = [](const Ring2& ring) {
    bool ok = ring.size() <= kMaxPolygonVertices;
    for (const Point2& p : ring) ok &= (std::abs(p.x()) <= kMaxCoordinateM) & (std::abs(p.y()) <= kMaxCoordinateM);
    return ok;
  };
  for (const AoiLane& l : aoi.lanes) {
    for (const AoiCell& c : l.cells) {
      if (!usable(c.polygon)) {
        checkRing(c.polygon, "area of interest lane " + std::to_string(l.lane) + " cell " + std::to_string(c.index));
      }
      if (!usablePoint(c.center) || !std::isfinite(c.distance) || !std::isfinite(c.s_begin) ||
          !std::isfinite(c.s_end)) {
        throw InvalidArgument("area of interest lane " + std::to_string(l.lane) + " cell " + std::to_string(c.index) +
                              ": centre, distance or stations not finite");
      }
    }
  }
  for (std::size_t i = 0; i < objects.size(); ++i) {
    const TrackedObject& o = objects[i];
    auto size = [](double v) { return v >= 0.0 && v <= kMaxObjectSizeM; };
    if (!usablePoint(o.box.centre) || !std::isfinite(o.box.yaw) || !size(o.box.length) || !size(o.box.width) ||
        !o.velocity.allFinite() || !(o.velocity.norm() <= kMaxObjectSpeedMps) || !std::isfinite(o.yaw_rate)) {
      throw InvalidArgument("object " + std::to_string(i) + " (id " + std::to_string(o.id) +
                            "): centre, yaw, size or velocity not finite or out of range");
    }
  }
}

namespace detail {

void CellMarks::reset(const LaneGridResult& r) {
  flag.resize(r.lanes.size());
  by.resize(r.lanes.size());
  for (std::size_t li = 0; li < r.lanes.size(); ++li) {
    flag[li].assign(r.lanes[li].cells.size(), 0);
    by[li].assign(r.lanes[li].cells.size(), -1);
  }
}

void CellMarks::mark(const LaneGridResult& r, std::size_t li, double s0, double s1, int32_t id) {
  const auto& cells = r.lanes[li].cells;
  for (std::size_t ci = 0; ci < cells.size(); ++ci) {
    if (cells[ci].s_end > s0 && cells[ci].s_begin < s1 && !flag[li][ci]) {
      flag[li][ci] = 1;
      by[li][ci] = id;
    }
  }
}

bool CoverageBuffers::LanePlan::sameCells(const AoiLane& al) const {
  if (al.cells.size() != sizes.size()) return false;
  // The cells' polygons and centres bit for bit (the AOI is recomputed per pose, often to the same cells).
  std::size_t at = 0;
  for (std::size_t ci = 0; ci < al.cells.size(); ++ci) {
    const Ring2& p = al.cells[ci].polygon;
    if (p.size() != sizes[ci] || at + p.size() > points.size() ||
        (!p.empty() && std::memcmp(p.data(), points.data() + at, p.size() * sizeof(Point2)) != 0)) {
      return false;
    }
    at += p.size();
  }
  if (at + al.cells.size() != points.size()) return false;
  for (std::size_t ci = 0; ci < al.cells.size(); ++ci) {
    if (std::memcmp(&al.cells[ci].center, points.data() + at + ci, sizeof(Point2)) != 0) return false;
  }
  return true;
}

void CoverageBuffers::LanePlan::remember(const AoiLane& al) {
  points.clear();
  sizes.clear();
  for (const AoiCell& c : al.cells) {
    points.insert(points.end(), c.polygon.begin(), c.polygon.end());
    sizes.push_back(c.polygon.size());
  }
  double r2 = 0.0;
  for (const AoiCell& c : al.cells) {
    points.push_back(c.center);
    for (const Point2& p : c.polygon) r2 = std::max(r2, (p - c.center).squaredNorm());
  }
  reach = std::sqrt(r2);
  constexpr std::size_t k = CellChunks::kChunkCells;
  chunk_boxes.assign((al.cells.size() + k - 1) / k, Box2{});
  for (std::size_t ci = 0; ci < al.cells.size(); ++ci) {
    for (const Point2& p : al.cells[ci].polygon) chunk_boxes[ci / k].extend(p);
  }
  resolution = 0.0;  // no plan for these cells yet
  batch_begin.clear();
  planned.clear();
  same_frames = 0;
}

void CoverageBuffers::LanePlan::stretches(const AoiLane& al, std::vector<std::size_t>& out) {
  // Neighbours share rows and columns, so one set of per-row class counts serves a stretch and each cell costs only
  // its edges. Longer stretches waste less at their ends, shorter ones less where a lane curves (a row's span covers
  // the stretch's width there).
  constexpr double kBatchLength = 40.0;  // [m]
  out.assign(1, 0);
  for (std::size_t b0 = 0, b1 = 0; b0 < al.cells.size(); b0 = b1) {
    for (double length = 0.0; b1 < al.cells.size() && b1 - b0 < kBatchCells && length < kBatchLength; ++b1) {
      length += al.cells[b1].s_end - al.cells[b1].s_begin;
    }
    out.push_back(b1);
  }
}

namespace {
// `grid` on the lattice (resolution, origin): same resolution, origin a whole number of grid cells away.
bool sameLattice(double resolution, const Point2& origin, const GridView& grid) {
  if (!(grid.resolution == resolution) || !(resolution > 0.0)) return false;
  const double fr = (grid.origin.y() - origin.y()) / resolution, fc = (grid.origin.x() - origin.x()) / resolution;
  if (!(std::abs(fr) < 1e9 && std::abs(fc) < 1e9)) return false;
  return std::abs(fr - std::round(fr)) <= 1e-9 && std::abs(fc - std::round(fc)) <= 1e-9;
}
}  // namespace

bool CoverageBuffers::LanePlan::onLattice(const GridView& grid) const { return sameLattice(resolution, origin, grid); }

bool CoverageBuffers::LanePlan::onSeenLattice(const GridView& grid) const {
  return sameLattice(seen_resolution, seen_origin, grid);
}

void CoverageBuffers::LanePlan::replan(const AoiLane& al, const GridView& grid) {
  resolution = grid.resolution;
  origin = grid.origin;
  stretches(al, batch_begin);
  const std::size_t n = batch_begin.size() - 1;
  if (batches.size() < n) batches.resize(n);
  planned.assign(n, 0);
  std::vector<const Ring2*> polys;
  for (std::size_t b = 0; b < n; ++b) {
    polys.clear();
    for (std::size_t ci = batch_begin[b]; ci < batch_begin[b + 1]; ++ci) polys.push_back(&al.cells[ci].polygon);
    planned[b] = batches[b].plan(grid, polys.data(), polys.size()) ? 1 : 0;
  }
}

void coverageAndBaseState(const LaneMap& map, const AreaOfInterest& aoi, const GridView& grid, const Ring2& fov,
                          const CharacterizerParams& params, CoverageBuffers& buf, LaneGridResult& out,
                          LaneIndex& lane_index) {
  out.lanes.resize(aoi.lanes.size());
  const double occupied_min = params.occupied_min_area;
  // Less than this is no occupied evidence at all (a grid cell's corner inside the cell's border).
  const double evidence_min = params.occupied_min_grid_cells * grid.resolution * grid.resolution;
  const bool have_grid = grid.data != nullptr && grid.width > 0 && grid.height > 0;
  FovRows fov_rows(fov, grid, buf.fov_xs, buf.fov_start);
  if (buf.plans.size() < aoi.lanes.size()) buf.plans.resize(aoi.lanes.size());
  buf.chunks.boxes.resize(aoi.lanes.size());
  buf.reach.resize(aoi.lanes.size());
  // A cell's fractions and base state from its areas per class [m^2]; `covered`: its area inside the grid window.
  auto finish = [&](const AoiCell& ac, GridCell& c, double area, double free_a, double occ_a, double hid_a,
                    double unk_a, double covered) {
    // Area outside the grid window is unknown; whether it is in view is judged at the cell's centre.
    const double rest = area - covered;
    if (rest > 1e-6 * area) (fov_rows.inside(ac.center) ? hid_a : unk_a) += rest;
    // Shares under 1e-9 of the cell are rounding (the exact areas cancel to about 1e-14 of it): zero, so that no
    // state is chosen by the order of a sum (a cell all free and occupied was Hidden or Unknown by 1e-16 of either).
    const double noise = 1e-9 * area;
    for (double* a : {&free_a, &occ_a, &hid_a, &unk_a}) *a = *a < noise ? 0.0 : *a;
    const double inv = area > 0.0 ? 1.0 / area : 0.0;
    c.free = free_a * inv;
    c.occupied = occ_a * inv;
    c.hidden = hid_a * inv;
    c.unknown = unk_a * inv;
    // Occupied from occupied_min_area of occupied evidence; less of it (a few stray returns) is not enough to call
    // the cell occupied, nor to call it free (issue 15's sliver rule).
    const bool evidence = occ_a > 0.0 && occ_a >= evidence_min;
    if (evidence && occ_a >= occupied_min) {
      c.base_state = CellState::Occupied;
    } else if (!evidence && c.free >= params.free_fraction) {
      c.base_state = CellState::Free;
    } else if (hid_a >= unk_a) {
      c.base_state = CellState::Hidden;
    } else {
      c.base_state = CellState::Unknown;
    }
    c.state = c.base_state;
    c.observed = c.base_state == CellState::Free || c.base_state == CellState::Occupied;
  };
  for (std::size_t li = 0; li < aoi.lanes.size(); ++li) {
    const AoiLane& al = aoi.lanes[li];
    GridLane& gl = out.lanes[li];
    lane_index[al.lane] = li;
    gl.lane = al.lane;
    gl.order = al.order;
    gl.type = al.type;
    gl.interaction_distance = al.interaction.distance;
    const Lane* lane = map.find(al.lane);
    // A VRU lane's own worst case (a jogger on a crosswalk, not the street's limit): worstCaseSpeedMps.
    gl.speed_limit = lane != nullptr ? worstCaseSpeedMps(*lane, params.hidden_space) : params.default_speed_limit;
    gl.cells.resize(al.cells.size());
    for (std::size_t ci = 0; ci < al.cells.size(); ++ci) {
      const AoiCell& ac = al.cells[ci];
      GridCell& c = gl.cells[ci];
      c.index = ac.index;
      c.s_begin = ac.s_begin;
      c.s_end = ac.s_end;
      c.distance = ac.distance;
    }
    CoverageBuffers::LanePlan& lp = buf.plans[li];
    if (!lp.sameCells(al)) {
      lp.remember(al);
    } else if (have_grid && !lp.onSeenLattice(grid)) {
      lp.same_frames = 0;  // the grid left the lattice: as new cells (kPlanAfterFrames), and the plan is of no use
      lp.resolution = 0.0;
    } else if (lp.same_frames < CoverageBuffers::kPlanAfterFrames) {
      ++lp.same_frames;
    }
    if (have_grid) {
      lp.seen_resolution = grid.resolution;
      lp.seen_origin = grid.origin;
    }
    buf.reach[li] = lp.reach;
    buf.chunks.boxes[li] = lp.chunk_boxes;  // a copy of a few boxes: the plans stay per position
    if (!have_grid) {
      for (std::size_t ci = 0; ci < al.cells.size(); ++ci) {
        const double area = std::abs(signedArea(al.cells[ci].polygon));
        finish(al.cells[ci], gl.cells[ci], area, 0.0, 0.0, 0.0, 0.0, 0.0);
      }
      continue;
    }
    // The lane's planned stretches of cells (kept while its cells and the grid's lattice stay the same): per frame
    // only the prefix counts and one weighted read per planned entry. Stretches reaching outside the grid window
    // take the per-grid-cell path.
    const bool planning = lp.same_frames >= CoverageBuffers::kPlanAfterFrames;
    if (planning && !lp.onLattice(grid)) lp.replan(al, grid);
    std::vector<std::size_t>& stretch = planning ? lp.batch_begin : buf.batch_scratch;
    if (!planning) CoverageBuffers::LanePlan::stretches(al, stretch);
    for (std::size_t b = 0; b + 1 < stretch.size(); ++b) {
      const std::size_t b0 = stretch[b], b1 = stretch[b + 1];
      if (!planning) {
        // Not planned (yet): the integrator walks the cells' edges over this frame's counts.
        buf.integrator.begin(grid);
        for (std::size_t ci = b0; ci < b1; ++ci) buf.in_batch[ci - b0] = buf.integrator.add(al.cells[ci].polygon);
        buf.integrator.buildFromGrid([&](int row, int lo, int hi, auto&& count) {
          fov_rows.forEachRun(row, lo, hi, [&](int c0, int c1, bool in_view) { count(c0, c1, in_view ? 0 : 1); });
        });
      }
      ClassAreaPlan* plan = planning ? &lp.batches[b] : nullptr;
      const bool use_plan = plan != nullptr && lp.planned[b] && plan->fits(grid);
      if (use_plan) {
        // Classes free 0, occupied 1, hidden 2 (unknown in view) and 3 (unknown out of view, not counted).
        // Class table 0 in view, 1 out of view (setThresholds).
        plan->build(grid, buf.tables, buf.counts, [&](int row, int lo, int hi, auto&& count) {
          fov_rows.forEachRun(row, lo, hi, [&](int c0, int c1, bool in_view) { count(c0, c1, in_view ? 0 : 1); });
        });
      }
      for (std::size_t ci = b0; ci < b1; ++ci) {
        const AoiCell& ac = al.cells[ci];
        GridCell& c = gl.cells[ci];
        if (use_plan || (!planning && buf.in_batch[ci - b0] >= 0)) {
          ClassAreaPlan::Areas a;
          const double area = use_plan ? plan->areas(ci - b0, a) : buf.integrator.areas(buf.in_batch[ci - b0], a);
          const double hid_a = std::min(a[2], std::max(0.0, area - a[0] - a[1]));
          finish(ac, c, area, a[0], a[1], hid_a, std::max(0.0, area - a[0] - a[1] - hid_a), area);
          continue;
        }
        // Accumulators in registers, selected without branches; each grid cell is classified as it is covered.
        double free_a = 0.0, occ_a = 0.0, hid_a = 0.0, unknown_a = 0.0;
        const double area = forEachCellCoverage(grid, ac.polygon, buf.scratch, [&](int col, int row, double a) {
          const uint8_t k = buf.value_class[static_cast<uint8_t>(grid.at(col, row))];
          free_a += k == 0 ? a : 0.0;
          occ_a += k == 1 ? a : 0.0;
          if (k == 2) {
            unknown_a += a;
            if (fov_rows.inside(col, row)) hid_a += a;
          }
        });
        finish(ac, c, area, free_a, occ_a, hid_a, unknown_a - hid_a, free_a + occ_a + unknown_a);
      }
    }
  }
}

bool isVulnerable(ObjectClass c) { return c == ObjectClass::Pedestrian || c == ObjectClass::TwoWheeler; }

ClassSafetyParams safetyParamsOf(ObjectClass c, const CharacterizerParams& params) {
  if (c == ObjectClass::Pedestrian) return params.pedestrian;
  if (c == ObjectClass::TwoWheeler) return params.two_wheeler;
  return {params.deceleration, params.moving_speed};
}

bool isMoving(const TrackedObject& o, const CharacterizerParams& params) {
  // The tracker's flag (2 sigma test, hysteresis), not the raw speed: velocity noise on a stopped car must neither
  // give it a Safety area nor turn its heading away from its lane (which would drop it as a blocker).
  return params.moving_source == MovingSource::Flag ? o.moving : o.speed() > safetyParamsOf(o.cls, params).moving_speed;
}

namespace {
// The lane's bounds and centreline, one after the other, as the key of its MatchReach.
void matchKey(const Lane& lane, std::vector<Point2>& key, std::array<std::size_t, 3>& sizes) {
  const std::vector<Point2>* parts[3] = {&lane.left.line.points(), &lane.right.line.points(),
                                         &lane.centerline.points()};
  key.clear();
  for (int k = 0; k < 3; ++k) {
    key.insert(key.end(), parts[k]->begin(), parts[k]->end());
    sizes[static_cast<std::size_t>(k)] = parts[k]->size();
  }
}

bool sameMatchKey(const Lane& lane, const CoverageBuffers::MatchReach& m) {
  const std::vector<Point2>* parts[3] = {&lane.left.line.points(), &lane.right.line.points(),
                                         &lane.centerline.points()};
  std::size_t at = 0;
  for (int k = 0; k < 3; ++k) {
    const std::size_t n = parts[k]->size();
    if (n != m.sizes[static_cast<std::size_t>(k)] || at + n > m.key.size() ||
        (n > 0 && std::memcmp(parts[k]->data(), m.key.data() + at, n * sizeof(Point2)) != 0)) {
      return false;
    }
    at += n;
  }
  return at == m.key.size();
}

// The largest half width boundsAt() gives anywhere on the lane: its bound points at parameter t are
// left.pointAt(t |left|) and right.pointAt(t |right|), each linear in t between its own vertices, so their
// difference is linear between the union of both bounds' vertex parameters and its length is convex there: the
// largest value is at one of those parameters (or t = 0, 1).
double largestHalfWidth(const Lane& lane) {
  const Polyline& l = lane.left.line;
  const Polyline& r = lane.right.line;
  const double ll = l.length(), lr = r.length();
  double d2 = 0.0;
  auto at = [&](double t) { d2 = std::max(d2, (l.pointAt(t * ll) - r.pointAt(t * lr)).squaredNorm()); };
  at(0.0);
  at(1.0);
  for (const double s : l.stations()) at(ll > 0.0 ? s / ll : 0.0);
  for (const double s : r.stations()) at(lr > 0.0 ? s / lr : 0.0);
  return 0.5 * std::sqrt(d2);
}

// Can an object centre at p be on the lane (|lateral| <= half width + margin)? Not when p lies outside every
// centreline chunk's box grown by the largest half width and the margin: its distance to the centreline, which is
// |lateral| of the projection, is then larger.
bool mayBeOnLane(const CoverageBuffers::MatchReach& m, const Point2& p, double margin) {
  if (!(m.half_width >= 0.0)) return true;
  const double grow = m.half_width + margin + 1e-6 * (1.0 + m.half_width);  // beyond the sums' rounding
  for (const Box2& b : m.chunks) {
    if (b.contains(p, grow)) return true;
  }
  return false;
}
}  // namespace

void prepareMatchReach(const LaneMap& map, const AreaOfInterest& aoi, std::vector<CoverageBuffers::MatchReach>& reach) {
  reach.resize(aoi.lanes.size());
  for (std::size_t li = 0; li < aoi.lanes.size(); ++li) {
    CoverageBuffers::MatchReach& m = reach[li];
    const Lane* lane = map.find(aoi.lanes[li].lane);
    if (lane == nullptr || lane->centerline.size() < 2 || lane->left.line.size() < 1 || lane->right.line.size() < 1) {
      m.key.clear();
      m.sizes = {0, 0, 0};
      m.half_width = -1.0;  // no test: matchObject projects
      m.chunks.clear();
      continue;
    }
    if (m.half_width >= 0.0 && sameMatchKey(*lane, m)) continue;
    matchKey(*lane, m.key, m.sizes);
    const double h = largestHalfWidth(*lane);
    m.half_width = std::isfinite(h) ? h : -1.0;
    m.chunks.clear();
    const std::vector<Point2>& c = lane->centerline.points();
    constexpr std::size_t k = CoverageBuffers::MatchReach::kChunkSegments;
    for (std::size_t i = 0; i + 1 < c.size(); i += k) {
      Box2 b;
      for (std::size_t j = i; j <= std::min(i + k, c.size() - 1); ++j) b.extend(c[j]);
      m.chunks.push_back(b);
    }
  }
}

std::optional<MatchedObject> matchObject(const LaneMap& map, const AreaOfInterest& aoi, const TrackedObject& o,
                                         const CharacterizerParams& params,
                                         const std::vector<CoverageBuffers::MatchReach>* reach) {
  if (!o.box.centre.allFinite() || !std::isfinite(o.box.yaw)) return std::nullopt;
  const bool moving = isMoving(o, params);
  // A moving object flagged with (almost) no velocity has no direction of motion: its box's heading then.
  const bool heading_from_motion = moving && o.speed() > kMinHeadingSpeed;
  const double heading = heading_from_motion ? std::atan2(o.velocity.y(), o.velocity.x()) : o.box.yaw;
  // The lane it drives on: centre on the lane (within a margin), heading along it, inside the pruned range.
  std::size_t best = aoi.lanes.size();
  double best_score = std::numeric_limits<double>::infinity(), best_s = 0.0;
  for (std::size_t li = 0; li < aoi.lanes.size(); ++li) {
    const AoiLane& al = aoi.lanes[li];
    const Lane* lane = map.find(al.lane);
    if (lane == nullptr || !lane->bbox.contains(o.box.centre, 5.0)) continue;
    if (reach != nullptr && li < reach->size() && !mayBeOnLane((*reach)[li], o.box.centre, params.lane_match_margin)) {
      continue;  // the lateral test below would fail
    }
    const PolylineProjection pr = lane->centerline.project(o.box.centre);
    if (pr.s < al.s_begin - 0.5 * o.box.length || pr.s > al.s_end + 0.5 * o.box.length) continue;
    const auto bounds = lane->boundsAt(pr.s);
    const double half_width = 0.5 * (bounds.first - bounds.second).norm();
    if (std::abs(pr.lateral) > half_width + params.lane_match_margin) continue;
    double dh = angleDiff(heading, lane->centerline.headingAt(pr.s));
    if (!heading_from_motion) dh = std::min(dh, M_PI - dh);  // a box's heading is ambiguous by pi
    if (dh > params.lane_match_heading) continue;
    const double score = dh + 0.3 * std::abs(pr.lateral);
    if (score < best_score) {
      best_score = score;
      best = li;
      best_s = pr.s;
    }
  }
  if (best == aoi.lanes.size()) return std::nullopt;
  return MatchedObject{best, best_s, moving, isVulnerable(o.cls)};
}

std::vector<double> cellReach(const AreaOfInterest& aoi) {
  std::vector<double> reach(aoi.lanes.size(), 0.0);
  for (std::size_t li = 0; li < aoi.lanes.size(); ++li) {
    double r2 = 0.0;
    for (const AoiCell& ac : aoi.lanes[li].cells) {
      for (const Point2& p : ac.polygon) r2 = std::max(r2, (p - ac.center).squaredNorm());
    }
    reach[li] = std::sqrt(r2);
  }
  return reach;
}

namespace {
Box2 footprintBox(const Ring2& corners) {
  Box2 b;
  for (const Point2& p : corners) b.extend(p);
  return b;
}
}  // namespace

void occupyUnderFootprint(const LaneMap& map, const AreaOfInterest& aoi, const TrackedObject& o,
                          const std::vector<double>& cell_reach, double occupied_min, bool from_objects, Ring2& clip_a,
                          Ring2& clip_b, LaneGridResult& out, bool over_free, const CellChunks* chunks,
                          double seen_margin) {
  // An Occupied cell gets the object's id. A Hidden or Unknown cell the footprint covers as much as the occupied
  // evidence threshold becomes Occupied: the road user is there even where the grid cannot see it (its own far side,
  // a border the scan hits only now and then). A Free cell stays Free: the grid's evidence of free space comes first,
  // as in the precedence; except with over_free (pedestrians, cyclists: a person's few returns leave the ground
  // beside the body seen, so the grid calls the edge of its footprint free).
  // A pedestrian's or cyclist's box is off by about its position uncertainty, and its footprint's edge covers slivers
  // of the cells beside it: grown by two sigma of its position (at most 0.3 m), its footprint covers them, on the
  // safe side (issue 17: the edge cells of a person beside a crosswalk were missed scan after scan).
  // Unseen cells are filled only under the part of the box its detector vouches for (issue 15, seenBox(): not a
  // truck prior's guessed length); grid-Occupied cells take the id under the whole box (that names, claims nothing).
  OrientedBox2 box = o.box, fill = o.seenBox(seen_margin);
  if (over_free) {
    const double sigma = std::sqrt(std::max(0.0, std::max(o.covariance(0, 0), o.covariance(1, 1))));
    const double grow = std::min(0.3, 2.0 * (std::isfinite(sigma) ? sigma : 0.0));
    for (OrientedBox2* b : {&box, &fill}) {
      b->length += 2.0 * grow;
      b->width += 2.0 * grow;
    }
  }
  const Ring2 corners = box.corners(), fill_corners = fill.corners();
  const Box2 footprint = footprintBox(corners);
  for (std::size_t li = 0; li < out.lanes.size(); ++li) {
    GridLane& gl = out.lanes[li];
    const AoiLane& al = aoi.lanes[li];  // out.lanes follows aoi.lanes
    const Lane* lane = map.find(gl.lane);
    if (lane != nullptr && !lane->bbox.intersects(footprint)) continue;  // its cells lie inside its box
    const std::vector<Box2>* runs = chunks != nullptr && li < chunks->boxes.size() ? &chunks->boxes[li] : nullptr;
    constexpr std::size_t kRun = CellChunks::kChunkCells;
    for (std::size_t ci = 0; ci < gl.cells.size(); ++ci) {
      if (runs != nullptr && ci % kRun == 0 && ci / kRun < runs->size() && !(*runs)[ci / kRun].intersects(footprint)) {
        ci += kRun - 1;  // the whole run lies away from the footprint
        continue;
      }
      GridCell& c = gl.cells[ci];
      const bool unseen = c.base_state == CellState::Hidden || c.base_state == CellState::Unknown ||
                          (over_free && c.base_state == CellState::Free);
      if (c.occupying_object >= 0 || !(c.base_state == CellState::Occupied || (unseen && from_objects))) continue;
      // A cell can touch the footprint only if its centre lies within its lane's reach of the footprint's box.
      if (!footprint.contains(al.cells[ci].center, cell_reach[li])) continue;
      if (c.base_state == CellState::Occupied) {
        if (overlaps(box, corners, al.cells[ci].polygon)) c.occupying_object = o.id;
        continue;
      }
      const double covered = convexClipArea(al.cells[ci].polygon, fill_corners, clip_a, clip_b);
      if (covered > 0.0 && covered >= occupied_min) {
        c.base_state = c.state = CellState::Occupied;
        c.occupying_object = o.id;
      }
    }
  }
}

double markSafety(const LaneMap& map, const LaneIndex& lane_index, const TrackedObject& o, const MatchedObject& m,
                  const LaneGridResult& r, const CharacterizerParams& params, CellMarks& safety) {
  if (!m.moving) return 0.0;
  const bool fast_walker = o.cls == ObjectClass::Pedestrian && o.speed() > params.pedestrian_max_speed;
  const ClassSafetyParams numbers = safetyParamsOf(fast_walker ? ObjectClass::TwoWheeler : o.cls, params);
  const double d = o.speed() * o.speed() / (2.0 * std::abs(numbers.deceleration));
  const LaneId start = r.lanes[m.lane_index].lane;
  std::vector<std::pair<LaneId, std::pair<double, double>>> stack{{start, {m.s + 0.5 * o.box.length, d}}};
  std::unordered_set<LaneId> seen;
  while (!stack.empty()) {
    const auto [lid, rest] = stack.back();
    stack.pop_back();
    const double from = rest.first, left = rest.second;
    if (left <= 0.0 || !seen.insert(lid).second) continue;
    const Lane* lane = map.find(lid);
    if (lane == nullptr) continue;
    auto it = lane_index.find(lid);
    if (it != lane_index.end()) safety.mark(r, it->second, from, from + left, o.id);
    const double beyond = left - (lane->length() - from);
    if (beyond > 0.0) {
      for (LaneId s : map.relations(lid).successors) stack.push_back({s, {0.0, beyond}});
    }
  }
  return d;
}

namespace {

double pointSegmentDistance(const Point2& p, const Point2& a, const Point2& b) {
  const Point2 d = b - a;
  const double l2 = d.squaredNorm();
  const double t = l2 > 0.0 ? std::clamp((p - a).dot(d) / l2, 0.0, 1.0) : 0.0;
  return (p - (a + t * d)).norm();
}

double segmentDistance(const Point2& a, const Point2& b, const Point2& c, const Point2& d) {
  if (segmentsCross(a, b, c, d)) return 0.0;
  return std::min(std::min(pointSegmentDistance(a, c, d), pointSegmentDistance(b, c, d)),
                  std::min(pointSegmentDistance(c, a, b), pointSegmentDistance(d, a, b)));
}

// Distance between a box and a polyline (0 when they touch or the box holds a vertex) [m].
double boxLineDistance(const OrientedBox2& box, const Ring2& corners, const std::vector<Point2>& line) {
  double best = std::numeric_limits<double>::infinity();
  for (const Point2& p : line) {
    if (box.contains(p)) return 0.0;
  }
  for (std::size_t i = 0; i + 1 < line.size(); ++i) {
    for (std::size_t k = 0; k < 4; ++k) {
      best = std::min(best, segmentDistance(line[i], line[i + 1], corners[k], corners[(k + 1) % 4]));
    }
  }
  return best;
}

// Distance between two boxes (0 when they overlap) [m].
double boxDistance(const OrientedBox2& a, const Ring2& ca, const OrientedBox2& b, const Ring2& cb) {
  for (const Point2& p : ca) {
    if (b.contains(p)) return 0.0;
  }
  for (const Point2& p : cb) {
    if (a.contains(p)) return 0.0;
  }
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < 4; ++i) {
    for (std::size_t k = 0; k < 4; ++k)
      best = std::min(best, segmentDistance(ca[i], ca[(i + 1) % 4], cb[k], cb[(k + 1) % 4]));
  }
  return best;
}

// Traffic on the lane may leave it by a lane change (a same-direction neighbour, change permitted).
bool mayChangeLane(const LaneRelations& rel) {
  return (rel.left && rel.left->lane_change_allowed) || (rel.right && rel.right->lane_change_allowed);
}

}  // namespace

double blockerBoundRelease(const OrientedBox2& box, const std::vector<Point2>& bound,
                           const std::vector<Point2>& other_bound, const Ring2& polygon, double w, double margin) {
  const Ring2 corners = box.corners();
  const double gap = boxLineDistance(box, corners, bound);
  // Depth of the box on either side of the bound: a corner outside the lane nearer this bound than the other is
  // beyond it; any other corner is on the lane's side of it.
  double out = 0.0, in = 0.0;
  for (const Point2& c : corners) {
    double to_this = std::numeric_limits<double>::infinity(), to_other = to_this;
    for (std::size_t i = 0; i + 1 < bound.size(); ++i) {
      to_this = std::min(to_this, pointSegmentDistance(c, bound[i], bound[i + 1]));
    }
    for (std::size_t i = 0; i + 1 < other_bound.size(); ++i) {
      to_other = std::min(to_other, pointSegmentDistance(c, other_bound[i], other_bound[i + 1]));
    }
    if (!pointInRing(polygon, c) && to_this <= to_other) {
      out = std::max(out, to_this);
    } else {
      in = std::max(in, to_this);
    }
  }
  const double need = (gap <= 0.0 && out > 0.0) ? w + std::min(out, in) : w - gap;
  return std::max(0.0, need - margin);
}

double blockerReleaseTime(double distance_m, const CharacterizerParams& params) {
  // From v0 = a x lag at a, no top speed (the distances are decimetres): v0 t + a t^2 / 2 = d.
  const double a = params.blocker_max_acceleration_mps2, v0 = a * params.blocker_moving_lag_s;
  const double d = std::max(0.0, distance_m);
  return params.blocker_start_delay_s + (std::sqrt(v0 * v0 + 2.0 * a * d) - v0) / a;
}

bool mayBlock(const MatchedObject& m, double stationary_s, const AreaOfInterest& aoi,
              const CharacterizerParams& params) {
  // Protected comes from vehicles only: a pedestrian or a cyclist steps aside, nobody waits behind them.
  const bool candidate = !m.vulnerable && (aoi.lanes[m.lane_index].order == 2 || params.protect_with_primary_stopped);
  return candidate && !m.moving && stationary_s >= params.blocker_min_stationary_s;
}

void markProtected(const LaneMap& map, const AreaOfInterest& aoi, const LaneIndex& lane_index,
                   const std::vector<Blocker>& blockers, const std::vector<double>& cell_reach,
                   const CharacterizerParams& params, const LaneGridResult& r, CellMarks& protect, Ring2& clip_a,
                   Ring2& clip_b, std::vector<std::vector<LaneId>>& blocks, std::vector<ClosedLane>* closed) {
  blocks.assign(blockers.size(), {});
  if (closed != nullptr) closed->clear();
  if (blockers.empty()) return;
  std::vector<Ring2> corners(blockers.size());
  std::vector<Box2> boxes(blockers.size());
  for (std::size_t k = 0; k < blockers.size(); ++k) {
    corners[k] = blockers[k].object->box.corners();
    boxes[k] = footprintBox(corners[k]);
  }
  const double w = params.min_passing_width;
  for (std::size_t li = 0; li < aoi.lanes.size(); ++li) {
    const AoiLane& al = aoi.lanes[li];
    // Protection is about traffic that could reach the ego: not the ego's own path lanes.
    if (al.order != 1 || al.type == InteractionType::Keeping) continue;
    const Lane* lane = map.find(al.lane);
    if (lane == nullptr || lane->left.line.size() < 2 || lane->right.line.size() < 2) continue;
    // Traffic could go round any blocker through a neighbour.
    if (mayChangeLane(map.relations(al.lane))) continue;
    // Members: blockers not on this lane standing on it, at least blocker_min_overlap_area of its cells under them.
    std::vector<std::size_t> members;
    std::vector<double> first, last;
    for (std::size_t k = 0; k < blockers.size(); ++k) {
      if (blockers[k].match.lane_index == li || !lane->bbox.intersects(boxes[k])) continue;
      double area = 0.0, lowest = std::numeric_limits<double>::infinity(), highest = -lowest;
      for (const AoiCell& ac : al.cells) {
        if (!boxes[k].contains(ac.center, cell_reach[li])) continue;
        const double a = convexClipArea(ac.polygon, corners[k], clip_a, clip_b);
        if (a <= 0.0) continue;
        area += a;
        lowest = std::min(lowest, ac.s_begin);
        highest = std::max(highest, ac.s_end);
      }
      if (area >= params.blocker_min_overlap_area && std::isfinite(lowest)) {
        members.push_back(k);
        first.push_back(lowest);
        last.push_back(highest);
      }
    }
    if (members.empty()) continue;
    // Nobody of width w gets past: a chain of members, each closer than w to the next, runs from one bound to the
    // other (nodes 0 and 1: the bounds; 2 + i: member i). Grown from the first bound.
    const std::size_t n = members.size() + 2;
    auto near = [&](std::size_t x, std::size_t y) {
      if (x > y) std::swap(x, y);
      if (y < 2) return false;
      const std::size_t ky = members[y - 2];
      const TrackedObject& oy = *blockers[ky].object;
      if (x < 2) return boxLineDistance(oy.box, corners[ky], (x == 0 ? lane->left : lane->right).line.points()) < w;
      const std::size_t kx = members[x - 2];
      return boxDistance(blockers[kx].object->box, corners[kx], oy.box, corners[ky]) < w;
    };
    std::vector<uint8_t> reached(n, 0);
    std::vector<std::size_t> todo{0};
    reached[0] = 1;
    while (!todo.empty()) {
      const std::size_t x = todo.back();
      todo.pop_back();
      for (std::size_t y = 1; y < n; ++y) {
        if (!reached[y] && near(x, y)) {
          reached[y] = 1;
          todo.push_back(y);
        }
      }
    }
    if (!reached[1]) continue;
    // The wall: the members reached; it protects upstream of its first station, when that lies before the lane's
    // interaction point (what is upstream must then pass it to reach the ego).
    double wall = std::numeric_limits<double>::infinity();
    int32_t cause = -1;
    for (std::size_t i = 0; i < members.size(); ++i) {
      if (reached[i + 2] && first[i] < wall) {
        wall = first[i];
        cause = blockers[members[i]].object->id;
      }
    }
    if (al.leads_into == 0 && al.interaction.lane == al.lane && wall > al.interaction.s + 1e-6) continue;
    for (std::size_t i = 0; i < members.size(); ++i) {
      if (reached[i + 2]) blocks[members[i]].push_back(al.lane);
    }
    if (closed != nullptr) {
      // The hold: how long the chain stays closed at least (blockerBoundRelease()'s doc: over every link of it).
      ClosedLane cl;
      cl.lane_index = li;
      cl.cause = cause;
      cl.s_begin = wall;
      cl.s_end = -std::numeric_limits<double>::infinity();
      double need = std::numeric_limits<double>::infinity();
      const double margin = params.blocker_box_margin_m;
      for (std::size_t y = 2; y < n; ++y) {
        if (!reached[y]) continue;
        const std::size_t ky = members[y - 2];
        cl.boxes.push_back(blockers[ky].object->box);
        cl.s_end = std::max(cl.s_end, last[y - 2]);
        const OrientedBox2& by = blockers[ky].object->box;
        for (std::size_t x = 0; x < y; ++x) {
          if ((x >= 2 && !reached[x]) || !near(x, y)) continue;
          if (x < 2) {
            const auto& bound = (x == 0 ? lane->left : lane->right).line.points();
            const auto& other = (x == 0 ? lane->right : lane->left).line.points();
            need = std::min(need, blockerBoundRelease(by, bound, other, lane->polygon, w, margin));
          } else {
            const std::size_t kx = members[x - 2];
            const double gap = boxDistance(blockers[kx].object->box, corners[kx], by, corners[ky]);
            need = std::min(need, std::max(0.0, 0.5 * (w - gap) - margin));
          }
        }
      }
      cl.release_distance_m = std::isfinite(need) ? need : 0.0;
      cl.release_s = blockerReleaseTime(cl.release_distance_m, params);
      if (cl.s_end > cl.s_begin) closed->push_back(std::move(cl));
    }
    std::vector<std::pair<std::size_t, double>> stack{{li, wall}};
    std::unordered_set<std::size_t> seen;
    while (!stack.empty()) {
      // Not a structured binding: C++17 does not let the lambda below capture one (clang refuses, gcc allows).
      const std::size_t l = stack.back().first;
      const double upto = stack.back().second;
      stack.pop_back();
      if (!seen.insert(l).second) continue;
      protect.mark(r, l, -1e300, upto, cause);
      // Into a predecessor only if all its traffic must go on into this lane: none of its other successors is an
      // AOI lane (a way towards the ego's path round the blocker) and it permits no lane change.
      for (LaneId p : map.relations(r.lanes[l].lane).predecessors) {
        auto it = lane_index.find(p);
        if (it == lane_index.end()) continue;
        const LaneRelations& prel = map.relations(p);
        const bool only_here = !mayChangeLane(prel) &&
                               std::all_of(prel.successors.begin(), prel.successors.end(),
                                           [&](LaneId s) { return s == r.lanes[l].lane || lane_index.count(s) == 0; });
        if (only_here) stack.push_back({it->second, 1e300});
      }
    }
  }
}

void applyPrecedence(const CellMarks& protect, const CellMarks& safety, LaneGridResult& out) {
  for (std::size_t li = 0; li < out.lanes.size(); ++li) {
    for (std::size_t ci = 0; ci < out.lanes[li].cells.size(); ++ci) {
      GridCell& c = out.lanes[li].cells[ci];
      if (c.base_state == CellState::Free || c.base_state == CellState::Occupied) continue;
      if (protect.flag[li][ci]) {
        c.state = CellState::Protected;
        c.cause_object = protect.by[li][ci];
      } else if (safety.flag[li][ci]) {
        c.state = CellState::Safety;
        c.cause_object = safety.by[li][ci];
      }
    }
  }
}

void summarizeLanes(const AreaOfInterest& aoi, const LaneIndex& lane_index, const std::vector<TrackedObject>& objects,
                    LaneGridResult& out) {
  std::unordered_map<int32_t, double> speed_of;
  for (const auto& o : objects) speed_of[o.id] = o.speed();
  // Per lane, the distance of the first cell not observed (for the visible distance: what the grid saw, not what
  // Protected, Safety or a tracked footprint add) and of the first one nothing is known of (the worst case).
  constexpr double kInf = std::numeric_limits<double>::infinity();
  std::vector<double> unobserved(out.lanes.size(), kInf), unknown(out.lanes.size(), kInf);
  std::vector<double> reach(out.lanes.size(), -kInf);
  for (std::size_t li = 0; li < out.lanes.size(); ++li) {
    GridLane& gl = out.lanes[li];
    for (const GridCell& c : gl.cells) {
      gl.length_by_state[static_cast<int>(c.state)] += c.s_end - c.s_begin;
      const double half = 0.5 * (c.s_end - c.s_begin);
      if (c.distance + half < gl.interaction_distance) continue;  // behind the ego on the path
      const double from = std::max(gl.interaction_distance, c.distance - half);
      if (!c.observed) unobserved[li] = std::min(unobserved[li], from);
      if (c.state == CellState::Hidden || c.state == CellState::Unknown) unknown[li] = std::min(unknown[li], from);
      reach[li] = std::max(reach[li], c.distance + half);
    }
  }
  for (std::size_t li = 0; li < out.lanes.size(); ++li) {
    GridLane& gl = out.lanes[li];
    if (gl.order != 1) continue;
    // An upstream lane continues the lane it leads into: what is unseen there hides it too.
    double first_unobserved = unobserved[li], first_unknown = unknown[li];
    LaneId next = aoi.lanes[li].leads_into;
    for (int guard = 0; next != 0 && guard < 64; ++guard) {
      auto it = lane_index.find(next);
      if (it == lane_index.end()) break;
      first_unobserved = std::min(first_unobserved, unobserved[it->second]);
      first_unknown = std::min(first_unknown, unknown[it->second]);
      next = aoi.lanes[it->second].leads_into;
    }
    gl.visible_distance = std::isfinite(first_unobserved) ? first_unobserved - gl.interaction_distance
                                                          : std::max(0.0, reach[li] - gl.interaction_distance);
    const bool give_way = gl.type == InteractionType::Merging || gl.type == InteractionType::Crossing ||
                          gl.type == InteractionType::ChangingOncoming;
    if (give_way && std::isfinite(first_unknown)) {
      gl.worst_case_arrival = (first_unknown - gl.interaction_distance) / gl.speed_limit;
    }
    for (const GridCell& c : gl.cells) {
      if (c.distance + 0.5 * (c.s_end - c.s_begin) < gl.interaction_distance) continue;
      if (c.state != CellState::Occupied) continue;
      gl.first_occupied_index = static_cast<int>(c.index);
      gl.first_occupied_object = c.occupying_object;
      gl.first_occupied_distance = std::max(0.0, c.distance - gl.interaction_distance);
      auto sp = speed_of.find(c.occupying_object);
      gl.first_occupied_speed = sp == speed_of.end() ? 0.0 : sp->second;
      break;
    }
  }
}

}  // namespace detail

LaneGridResult LaneGridCharacterizer::characterize(const LaneMap& map, const AreaOfInterest& aoi, const GridView& grid,
                                                   const Ring2& fov, const std::vector<TrackedObject>& objects) {
  return run(map, aoi, grid, fov, objects, std::vector<double>(objects.size(), 0.0));
}

LaneGridResult LaneGridCharacterizer::characterize(const LaneMap& map, const AreaOfInterest& aoi, const GridView& grid,
                                                   const Ring2& fov, const std::vector<TrackedObject>& objects,
                                                   int64_t stamp_ns) {
  if (last_stamp_ && (stamp_ns < *last_stamp_ || stamp_ns - *last_stamp_ > kMaxStampGapNs)) still_since_.clear();
  last_stamp_ = stamp_ns;
  std::unordered_map<int32_t, int64_t> still;
  std::vector<double> stationary(objects.size(), 0.0);
  for (std::size_t i = 0; i < objects.size(); ++i) {
    const TrackedObject& o = objects[i];
    if (detail::isMoving(o, params_)) continue;
    auto it = still_since_.find(o.id);
    const int64_t since = it == still_since_.end() ? stamp_ns : it->second;
    still[o.id] = since;
    stationary[i] = 1e-9 * static_cast<double>(stamp_ns - since);
  }
  still_since_.swap(still);
  LaneGridResult out = run(map, aoi, grid, fov, objects, stationary);
  // 7. Hidden space over time (issue 16).
  if (params_.track_hidden_space) {
    // The ego's own stream (its lane and path ahead): its lead vehicles and followers do not count for go / no-go
    // where the path merges with or crosses a lane (they still do wherever they may leave the path).
    const std::vector<SealedStretch> stream = egoStream(aoi);
    detail::trackHiddenSpace(map, aoi, map_generation_, stamp_ns, grid, params_.free_threshold, hidden_, out, stream,
                             &objects, &closed_, params_.min_passing_width);
    // 8. Tracked road users' arrivals; 9. go / no-go per conflict (core/grid/earliest_arrival.hpp).
    trackedArrivals(map, objects, params_.arrival, params_.default_speed_limit, out, stream, &hidden_);
    decideConflicts(map, aoi, params_.arrival, out);
  }
  return out;
}

LaneGridResult LaneGridCharacterizer::run(const LaneMap& map, const AreaOfInterest& aoi, const GridView& grid,
                                          const Ring2& fov, const std::vector<TrackedObject>& objects,
                                          const std::vector<double>& stationary_s) {
  checkInputs(grid, fov, aoi, objects);
  LaneGridResult out;
  detail::LaneIndex lane_index;
  // 1. Coverage and base state of every cell (operational level, section III-C).
  detail::coverageAndBaseState(map, aoi, grid, fov, params_, coverage_, out, lane_index);

  // 2-4. Objects on AOI lanes (section IV), one after the other: their footprint, Safety and Protected areas.
  // An object on no AOI lane (off the lanes' directions, beside them, or its velocity across its lane) has no
  // Safety or Protected area, but the seen part of its footprint still occupies the AOI cells it covers.
  detail::CellMarks safety, protect;
  safety.reset(out);
  protect.reset(out);
  const std::vector<double>& cell_reach = coverage_.reach;  // cellReach(aoi), kept with the coverage plans
  const double occupied_min = params_.occupied_min_grid_cells * grid.resolution * grid.resolution;
  std::vector<detail::Blocker> blockers;
  std::vector<std::size_t> blocker_use;  // index in out.objects of each blocker
  if (!objects.empty()) detail::prepareMatchReach(map, aoi, coverage_.match);
  for (std::size_t i = 0; i < objects.size(); ++i) {
    const TrackedObject& o = objects[i];
    const std::optional<detail::MatchedObject> m = detail::matchObject(map, aoi, o, params_, &coverage_.match);
    if (!m) {
      // On no AOI lane, it still stands where it stands: a pedestrian or cyclist crossing a road, and a vehicle that
      // matches no lane (a bus waiting on a junction's connector, parked across a lane line or off the road, turning
      // across the lanes, a track whose velocity points across its lane: issue 15, left_turn_bus lost 560 of its bus's
      // 720 cells) occupy the unseen cells under the seen part of their footprint. A person's edge cells over Free
      // ones too (over_free). Only the seen part: a parked van's 10 m truck prior reached over the crosswalk ramp a
      // pedestrian came out of (session 9, 318 truth-Hidden cells Occupied).
      detail::occupyUnderFootprint(map, aoi, o, cell_reach, occupied_min, params_.occupied_from_objects, clip_a_,
                                   clip_b_, out, detail::isVulnerable(o.cls), &coverage_.chunks, params_.seen_margin);
      if (!detail::isVulnerable(o.cls)) continue;  // no use on a lane to report (ObjectUse lists lane users and VRUs)
      ObjectUse use;
      use.id = o.id;
      use.moving = detail::isMoving(o, params_);
      out.objects.push_back(std::move(use));
      continue;
    }
    ObjectUse use;
    use.id = o.id;
    use.lane = out.lanes[m->lane_index].lane;
    use.s = m->s;
    use.moving = m->moving;
    detail::occupyUnderFootprint(map, aoi, o, cell_reach, occupied_min, params_.occupied_from_objects, clip_a_, clip_b_,
                                 out, detail::isVulnerable(o.cls), &coverage_.chunks, params_.seen_margin);
    use.safety_length = detail::markSafety(map, lane_index, o, *m, out, params_, safety);
    if (detail::mayBlock(*m, stationary_s[i], aoi, params_)) {
      blockers.push_back({&o, *m});
      blocker_use.push_back(out.objects.size());
    }
    out.objects.push_back(std::move(use));
  }
  std::vector<std::vector<LaneId>> blocks;
  detail::markProtected(map, aoi, lane_index, blockers, cell_reach, params_, out, protect, clip_a_, clip_b_, blocks,
                        &closed_);
  for (std::size_t k = 0; k < blockers.size(); ++k) out.objects[blocker_use[k]].blocks = std::move(blocks[k]);

  // 5. Final state by precedence; 6. the per-lane summary for the planner.
  detail::applyPrecedence(protect, safety, out);
  detail::summarizeLanes(aoi, lane_index, objects, out);
  return out;
}

}  // namespace core
}  // namespace interaction_lane_grid
