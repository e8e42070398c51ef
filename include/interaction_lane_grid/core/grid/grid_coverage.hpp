#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "interaction_lane_grid/core/common/errors.hpp"
#include "interaction_lane_grid/core/common/geometry.hpp"
#include "interaction_lane_grid/core/common/input_checks.hpp"

namespace interaction_lane_grid {
namespace core {

/// A read-only view of an occupancy grid (nav_msgs/OccupancyGrid layout, unrotated): row-major, row index along
/// +y, int8 cells (0 free .. 100 occupied, -1 unknown).
struct GridView {
  const int8_t* data = nullptr;
  int width = 0;            ///< cells along x
  int height = 0;           ///< cells along y
  double resolution = 0.2;  ///< cell size [m]
  Point2 origin{0.0, 0.0};  ///< corner of cell (0, 0) in the fixed frame [m]

  int8_t at(int col, int row) const { return data[static_cast<std::size_t>(row) * width + col]; }
};

/// @throws InvalidArgument naming the field when the view is unusable: width or height negative or beyond
/// kMaxGridSideCells (kMaxGridCells in all), resolution outside [kMinGridResolutionM, kMaxGridResolutionM], origin
/// not finite or beyond kMaxCoordinateM, or no data for a non-empty grid (core/input_checks.hpp).
void checkGridView(const GridView& grid);

/// One grid cell's share of a polygon.
struct CellCoverage {
  int col = 0, row = 0;
  double area = 0.0;  ///< area of the polygon inside the grid cell [m^2]
};

/// Reusable buffers of the coverage functions: keep one per caller.
struct CoverageScratch {
  std::vector<Point2> polygon;  // in grid units
  std::vector<double> accumulator;
};

/// Exact area of a simple polygon inside each grid cell it touches, by signed-area accumulation: each edge adds its
/// share to the cells it crosses, a prefix sum per row gives the covered fraction. Calls visit(col, row, area [m^2])
/// for every grid cell inside the grid with a non-zero share. Returns the polygon's total area [m^2].
/// @throws InvalidArgument when a vertex is not finite or the polygon's box overlaps the grid and spans more than
/// kMaxCoverageSpanCells grid cells on a side (its accumulator would not fit in memory).
template <typename Visit>
double forEachCellCoverage(const GridView& grid, const Ring2& polygon, CoverageScratch& scratch, Visit&& visit);
constexpr double kMaxCoverageSpanCells = 1e4;

/// The same, collected into `out` (cleared first).
double gridCoverage(const GridView& grid, const Ring2& polygon, std::vector<CellCoverage>& out,
                    CoverageScratch& scratch);
double gridCoverage(const GridView& grid, const Ring2& polygon, std::vector<CellCoverage>& out);

/// Areas of many nearby polygons per class of grid cell, from their edges alone. A grid cell's coverage is the prefix
/// sum of edge contributions along its row (see forEachCellCoverage), so a polygon's area in class c is minus the sum
/// of its contributions at column k times the number of class-c cells left of k. With per-row prefix counts built
/// once for a batch of polygons (one stretch of a lane's cells), each polygon costs its edge pieces instead of every
/// grid cell of its bounding box. Reuse one per caller: it keeps its buffers.
class ClassAreaIntegrator {
 public:
  static constexpr int kClasses = 3;  ///< classes 0, 1, 2 are counted
  using Areas = std::array<double, kClasses>;

  /// Starts a batch on `grid` (its data must live until the batch's last areas() call).
  void begin(const GridView& grid);
  /// Adds a polygon to the batch and returns its index there; -1 when it is degenerate or its box leaves the grid
  /// (use forEachCellCoverage for it).
  int add(const Ring2& polygon);
  /// Counts the batch's grid cells per class: classify_row(row, first_col, last_col, uint8_t* classes) writes the
  /// class of every column of the span (0..kClasses-1 are counted, anything else is not). A whole row at a time, so
  /// the caller can merge its own per-row structures (e.g. field-of-view spans) along it.
  template <typename ClassifyRow>
  void build(ClassifyRow&& classify_row);
  /// Number of class tables buildFromGrid() can use.
  static constexpr int kTables = 2;
  /// Sets class table `table` (0..kTables-1) of buildFromGrid(): grid value (as uint8) -> class (0..kClasses-1 are
  /// counted, anything else is not). Kept across batches.
  /// @throws InvalidArgument if `table` is out of range.
  void setClassTable(int table, const std::array<uint8_t, 256>& classes);
  /// Counts the batch's grid cells per class from the grid's own values, a run of columns at a time:
  /// classify_runs(row, first_col, last_col, count) calls count(c0, c1, table) for consecutive runs [c0, c1] that
  /// cover the span [first_col, last_col] from left to right (empty runs, c1 < c0, are allowed); the cells of a run
  /// take their class from class table `table` (e.g. one table in the field of view, one out of it). The same
  /// counts as build() with those classes, without a pass per cell to write them.
  /// @throws InvalidArgument when the runs do not cover a span in order or name a table out of range.
  template <typename ClassifyRuns>
  void buildFromGrid(ClassifyRuns&& classify_runs);
  /// Area [m^2] of the batch's polygon `index` in each class; returns its total area [m^2]. Evaluating neighbours in
  /// turn is cheaper: an edge shared with the previously evaluated polygon is walked once.
  /// @throws InvalidArgument if `index` is not a polygon of the batch or build() has not run since it was added.
  double areas(int index, Areas& out);

 private:
  GridView grid_;
  std::vector<int> lo_, hi_;              // per grid row: the batch's columns [lo, hi]; lo > hi when unused
  std::vector<std::ptrdiff_t> row_base_;  // per grid row: index of column 0's prefix count (may be negative)
  // Per used row, hi - lo + 2 prefix counts (cells of each class left of column k), as int32: built with one
  // integer vector add per cell (floating-point adds chained their latency through the row), half the memory of
  // doubles, and converted exactly where an edge piece reads them. The fourth lane counts every cell: it yields the
  // polygon's signed area.
  struct Counts {
    int32_t n[4];
  };
  static_assert(sizeof(Counts) == 4 * sizeof(int32_t), "Counts are read as one SSE2 vector");
  std::vector<Counts> counts_;
  // Per class table: grid value -> the increment of the counts.
  std::array<std::array<Counts, 256>, kTables> increments_{};
  std::array<Counts, 256> identity_{};  // class k < kClasses -> its unit increment (for build())
  bool identity_set_ = false;
  void prepareCounts();  // row bases and storage of the batch's counts
  // row_fn(row, lo, hi, out) per used row, out[j] to hold the counts after column lo + j (the row's zero is set).
  template <typename RowFn>
  void forEachRow(RowFn&& row_fn);
  struct GridBox {
    int r0, r1, c0, c1;  // rows and columns of grid cells the polygon's box touches
  };
  std::vector<Point2> points_;       // the batch's polygons in grid units, one after the other
  std::vector<std::size_t> starts_;  // polygon i is points_[starts_[i], starts_[i + 1])
  std::vector<GridBox> boxes_;
  bool built_ = false;
  int prev_index_ = -1;           // the polygon prev_edges_ belong to
  std::vector<uint8_t> classes_;  // scratch, one row's classes
  struct EdgeSums {
    Point2 p, q;  // grid units
    double s[4];  // the edge's share of each class sum
  };
  std::vector<EdgeSums> edges_, prev_edges_;  // of the current and the previous polygon (same batch)
  int row_min_ = 0, row_max_ = -1;
};

/// The per-grid-value increments of the prefix counts of ClassAreaPlan, in two class tables (e.g. one in the field
/// of view, one out of it): grid value (as uint8) -> class 0..2 counted, anything else not.
struct ClassCountTables {
  /// A run's counts fit int16: a plan's rows span at most kMaxCoverageSpanCells (1e4) columns. Half the bytes of
  /// int32 counts: the stretch's counts stay in L1, and the counts are the same integers (issue 20).
  struct Counts {
    int16_t n[4];  ///< classes 0, 1, 2; the fourth is unused (kept for the vector width)
  };
  static_assert(kMaxCoverageSpanCells + 2 < 32767, "a plan's row of counts must fit int16");
  static constexpr int kTables = 2;
  std::array<std::array<Counts, 256>, kTables> increments{};
  /// @throws InvalidArgument if `table` is out of range.
  void set(int table, const std::array<uint8_t, 256>& classes);
};

/// The prefix counts of one ClassAreaPlan at a time, shared by the plans of a caller: the batch evaluated is the one
/// built last, and its counts stay in the caches (one buffer per plan would stream megabytes per frame).
struct ClassCountScratch {
  std::vector<ClassCountTables::Counts> counts;
  const void* owner = nullptr;  ///< the plan that built them
};

/// ClassAreaIntegrator split in its two halves (issue 20): what depends on the polygons' geometry alone is planned
/// once and kept across frames, what depends on the grid's values is computed per frame. plan() walks the edges of a
/// batch of nearby polygons on a grid lattice (resolution, origin) and keeps, per edge, the weights of the prefix
/// counts it reads (the edge pieces of forEachCellCoverage, merged per count); an edge a polygon shares with the
/// one before it (the cut between neighbouring lane cells) is kept once and read by both. build() makes the prefix
/// counts from a grid on that lattice, at any window position (origins a whole number of grid cells apart: the
/// free-space window snaps to its lattice), and each edge's class sums with one weighted read per planned entry;
/// areas() adds a polygon's edges. The same areas as ClassAreaIntegrator and forEachCellCoverage up to rounding
/// (the sums are taken in another order).
class ClassAreaPlan {
 public:
  static constexpr int kClasses = 3;
  using Areas = std::array<double, kClasses>;
  /// Plans polygons[0, n) on the lattice of `lattice` (its resolution and origin; its size does not matter).
  /// Returns false (an empty plan) when a polygon has fewer than 3 vertices or one not finite, or the batch spans
  /// more than kMaxCoverageSpanCells grid cells on a side.
  bool plan(const GridView& lattice, const Ring2* const* polygons, std::size_t n);
  std::size_t size() const { return areas_.size(); }
  /// Whether `grid` is on the planned lattice (same resolution, origin a whole number of grid cells from the
  /// planned one) and holds every grid cell the batch touches. Sets the window position build() reads.
  bool fits(const GridView& grid);
  /// Whether `grid` is on the planned lattice (whatever the window position and size).
  bool onLattice(const GridView& grid) const;
  /// The prefix counts from `grid`'s values (the grid of the last fits() that returned true): classify_runs(row,
  /// first_col, last_col, count) as ClassAreaIntegrator::buildFromGrid (rows and columns of `grid`), its runs
  /// counted with tables.increments[table]; then every planned edge's class sums.
  /// @throws InvalidArgument when the runs do not cover a span in order or name a table out of range.
  /// The counts are written to `scratch`; areas() answers until another plan builds there.
  template <typename ClassifyRuns>
  void build(const GridView& grid, const ClassCountTables& tables, ClassCountScratch& scratch,
             ClassifyRuns&& classify_runs);
  /// Area [m^2] of polygon `i` in each class (after build(), its scratch not built on since); returns its total area
  /// [m^2].
  /// @throws InvalidArgument if `i` is not a polygon of the plan or its counts are not in the scratch.
  double areas(std::size_t i, Areas& out) const;
  /// The polygon's total area [m^2] (from the geometry alone).
  double area(std::size_t i) const { return areas_[i]; }

 private:
  using Counts = ClassCountTables::Counts;
  double resolution_ = 0.0;
  Point2 origin_{0.0, 0.0};        // the planned lattice's origin [m]
  int row0_ = 0, col0_ = 0;        // the batch's first grid row and column, relative to origin_
  int shift_r_ = 0, shift_c_ = 0;  // of the grid of the last fits(): its cell (0, 0) is planned cell (shift_r, shift_c)
  std::vector<int> lo_, hi_;       // per batch row: columns [lo, hi] (relative to col0_) the counts span
  std::vector<int32_t> offset_;    // per batch row: index of the count of no cell (left of lo)
  int32_t count_size_ = 0;         // per batch row, hi - lo + 2 prefix counts of the three classes ...
  ClassCountScratch* scratch_ = nullptr;  // ... in the scratch of the last build()
  std::vector<int32_t> index_;            // the edges' entries: a prefix count ...
  std::vector<double> weight_;            // ... and its weight [m^2 per cell counted], the cell area folded in
  std::vector<uint32_t> edge_starts_;     // edge e's entries are [edge_starts_[e], edge_starts_[e + 1])
  std::vector<int32_t> refs_;     // polygon i's edges: e + 1 added, -(e + 1) subtracted (orientation folded in) ...
  std::vector<uint32_t> starts_;  // ... are refs_[starts_[i], starts_[i + 1])
  std::vector<double> areas_;     // per polygon [m^2]
  std::vector<double> sums_;      // per edge, its class sums of the last build() (4 per edge, the fourth unused)
  void evaluateEdges();           // sums_ from the scratch's counts
  // A run of one row's grid values counted with one class table (build()).
  struct Run {
    const uint8_t* values;  // the run's first grid value
    int32_t out;            // index of its first cell's counts in the scratch
    int32_t n;              // cells
    int16_t table;
    int16_t row_start;  // the first run of its row: the row's counts start at zero
  };
  std::vector<Run> runs_;
  void countRuns(const ClassCountTables& tables);  // the scratch's prefix counts from runs_
  // Plan-time scratch.
  struct Piece {
    int32_t row, col;
    double a, b;  // weights of the counts at col and col + 1
  };
  std::vector<Piece> pieces_;
  std::vector<uint32_t> piece_starts_;
  std::vector<Point2> points_;
  std::vector<double> dense_;
  std::vector<int32_t> touched_;
  std::vector<uint8_t> seen_;
  std::vector<uint32_t> touched_starts_;
  int first_row_ = 0, last_row_ = -1;  // batch rows with counts
  int lo_min_ = 0, hi_max_ = -1;       // and their columns
  bool built_ = false;
};

// ------------------------------------------------------------------------------------------------ implementation

namespace detail {
[[noreturn]] void throwBadRun(const char* who, int row, int c0, int c1, int table, int next);
// floor() without the libm call: this runs a few hundred times per AOI cell.
inline int floorInt(double x) {
  const int i = static_cast<int>(x);
  return x < i ? i - 1 : i;
}
// The polygon in grid units (column, row coordinates of cell (0, 0)'s corner at 0) written to out[0, n), and their
// box. NaN coordinates are left out of the box: check them where it matters.
inline Box2 toGridUnits(const GridView& grid, const Ring2& polygon, Point2* out) {
  const double inv = 1.0 / grid.resolution;
  Box2 box;
  for (std::size_t i = 0; i < polygon.size(); ++i) {
    out[i] = (polygon[i] - grid.origin) * inv;
    box.extend(out[i]);
  }
  return box;
}
// An edge piece inside column k of the polygon's box with signed height dy and mean x (relative to the box's
// first column): the column gets dy * (k + 1 - x) (its part right of the edge), every column further right gets dy;
// stored as differences along the row. The box spans the whole polygon, so no bounds checks are needed.
inline void accumulate(double* row, int k, double dy, double xm) {
  const double f = static_cast<double>(k + 1) - xm;
  row[k] += dy * f;
  row[k + 1] += dy * (1.0 - f);
}
// Walks one edge p -> q (grid units) through the rows [vr0, vr1] it crosses, split at column boundaries:
// on_piece(row, k, dy, xm) for each piece, k its column relative to `shift`, dy its signed height, xm its mean x
// relative to `shift`. x - shift must be >= 0 along the edge (up to rounding), and the pieces' columns are clamped
// to [0, cols).
template <typename OnPiece>
void walkEdge(const Point2& p, const Point2& q, int vr0, int vr1, double shift, int cols, OnPiece&& on_piece) {
  if (p.y() == q.y()) return;  // horizontal edges cover nothing
  const double dir = q.y() > p.y() ? 1.0 : -1.0;
  const Point2& lo = q.y() > p.y() ? p : q;
  const Point2& hi = q.y() > p.y() ? q : p;
  const int rs = std::max(vr0, floorInt(lo.y()));
  const int re = std::min(vr1, floorInt(hi.y()));
  if (rs > re) return;
  // x >= 0, so truncation floors it (a rounding below 0 lands in column 0 either way).
  auto column = [cols](double x) { return std::min(cols - 1, std::max(0, static_cast<int>(x))); };
  if (lo.x() == hi.x()) {
    // Vertical: one column and one mean x for every row; only the end rows are partial.
    const double xm = lo.x() - shift;
    const int k = column(xm);
    for (int r = rs; r <= re; ++r) {
      const double ya = std::max(lo.y(), static_cast<double>(r)), yb = std::min(hi.y(), static_cast<double>(r + 1));
      if (yb > ya) on_piece(r, k, (yb - ya) * dir, xm);
    }
    return;
  }
  const double dxdy = (hi.x() - lo.x()) / (hi.y() - lo.y());
  const double dy_per_x = dir / std::abs(dxdy);  // hoisted: a division per piece cost more
  // Walk the rows the edge crosses (only those visited matter), x advancing by dxdy per unit of y.
  double ya = std::max(lo.y(), static_cast<double>(rs));
  double xa = lo.x() - shift + (ya - lo.y()) * dxdy;
  for (int r = rs; r <= re; ++r) {
    const double yb = std::min(hi.y(), static_cast<double>(r + 1));
    if (!(yb > ya)) break;
    const double xb = xa + (yb - ya) * dxdy;
    const double xl = std::min(xa, xb), xr = std::max(xa, xb);
    const int jl = column(xl), jr = column(xr);
    if (jl == jr) {
      on_piece(r, jl, (yb - ya) * dir, 0.5 * (xl + xr));
    } else {
      // Split the row's piece at column boundaries: x is linear in y, so dy is shared in proportion to x. The last
      // share is what is left of the row's height: on a near-vertical edge xr - xl cancels, and the shares must
      // still add up.
      double left = (yb - ya) * dir;
      for (int j = jl; j < jr; ++j) {
        const double x0 = std::max(xl, static_cast<double>(j)), x1 = static_cast<double>(j + 1);
        if (!(x1 > x0)) continue;
        const double share = dy_per_x * (x1 - x0);
        on_piece(r, j, share, 0.5 * (x0 + x1));
        left -= share;
      }
      const double x0 = std::max(xl, static_cast<double>(jr));
      if (xr > x0) on_piece(r, jr, left, 0.5 * (x0 + xr));
    }
    ya = yb;
    xa = xb;
  }
}

// walkEdge over every edge of a ring. (The callback is not called "emit": Qt code includes this header, and Qt
// defines emit as a macro.)
template <typename OnPiece>
void walkEdges(const std::vector<Point2>& poly, int vr0, int vr1, double shift, int cols, OnPiece&& on_piece) {
  const std::size_t n = poly.size();
  for (std::size_t i = 0; i < n; ++i) walkEdge(poly[i], poly[(i + 1) % n], vr0, vr1, shift, cols, on_piece);
}

}  // namespace detail

template <typename Visit>
double forEachCellCoverage(const GridView& grid, const Ring2& polygon, CoverageScratch& scratch, Visit&& visit) {
  const std::size_t n = polygon.size();
  if (n < 3 || grid.width <= 0 || grid.height <= 0 || !(grid.resolution > 0.0)) return 0.0;
  const double cell_area = grid.resolution * grid.resolution;
  std::vector<Point2>& poly = scratch.polygon;
  poly.resize(n);
  const Box2 box = detail::toGridUnits(grid, polygon, poly.data());
  const double vmin = box.min.y(), vmax = box.max.y(), umin = box.min.x(), umax = box.max.x();
  if (!std::all_of(poly.begin(), poly.end(), [](const Point2& p) { return p.allFinite(); })) {
    throw InvalidArgument("forEachCellCoverage: a polygon vertex is not finite");
  }
  const double total = std::abs(signedArea(poly)) * cell_area;
  // Decided in doubles: grid units of a far polygon overflow an int.
  if (!(vmax >= 0.0 && vmin < grid.height && umax >= 0.0 && umin < grid.width)) return total;
  if (vmax - vmin > kMaxCoverageSpanCells || umax - umin > kMaxCoverageSpanCells) {
    throw InvalidArgument("forEachCellCoverage: the polygon spans more than " +
                          std::to_string(static_cast<int>(kMaxCoverageSpanCells)) + " grid cells on a side");
  }
  // The polygon's own box (not clipped to the grid, so prefix sums start left of it); only cells inside the grid
  // are visited.
  const int r0 = detail::floorInt(vmin), r1 = detail::floorInt(vmax);
  const int c0 = detail::floorInt(umin), c1 = detail::floorInt(umax);
  const int vr0 = std::max(0, r0), vr1 = std::min(grid.height - 1, r1);
  const int vc0 = std::max(0, c0), vc1 = std::min(grid.width - 1, c1);
  if (vr0 > vr1 || vc0 > vc1) return total;
  const int cols = c1 - c0 + 1;
  const std::size_t stride = static_cast<std::size_t>(cols) + 1;
  // The accumulator is left all zero by the prefix pass below, so it is never cleared here: loads right after a
  // memset stall on store forwarding, and that cost more than the whole edge walk.
  std::vector<double>& acc = scratch.accumulator;
  const std::size_t needed = static_cast<std::size_t>(r1 - r0 + 1) * stride;
  if (acc.size() < needed) acc.resize(needed, 0.0);
  detail::walkEdges(poly, vr0, vr1, static_cast<double>(c0), cols, [&](int r, int k, double dy, double xm) {
    detail::accumulate(acc.data() + static_cast<std::size_t>(r - r0) * stride, k, dy, xm);
  });
  for (int r = vr0; r <= vr1; ++r) {
    double* row = acc.data() + static_cast<std::size_t>(r - r0) * stride;
    double cum = 0.0;
    for (int k = 0; k < cols; ++k) {
      cum += row[k];
      row[k] = 0.0;
      const int col = c0 + k;
      if (col < vc0 || col > vc1) continue;
      const double f = std::abs(cum);  // orientation-agnostic: counter-clockwise rings accumulate negative
      if (f > 1e-12) visit(col, r, std::min(f, 1.0) * cell_area);
    }
    row[cols] = 0.0;
  }
  return total;
}

namespace detail {
// The running counts of one row, advanced a run of grid cells at a time: out[j] = counts after cell j.
struct RowCounter {
#if defined(__SSE2__)
  __m128i acc = _mm_setzero_si128();
  void run(const uint8_t* keys, int n, const void* increments, void* out) {
    const __m128i* inc = static_cast<const __m128i*>(increments);
    __m128i* o = static_cast<__m128i*>(out);
    __m128i a = acc;
    int j = 0;
    for (; j + 4 <= n; j += 4) {  // unrolled: the adds chain, the loads and stores do not
      const __m128i i0 = _mm_loadu_si128(inc + keys[j]), i1 = _mm_loadu_si128(inc + keys[j + 1]);
      const __m128i i2 = _mm_loadu_si128(inc + keys[j + 2]), i3 = _mm_loadu_si128(inc + keys[j + 3]);
      a = _mm_add_epi32(a, i0);
      _mm_storeu_si128(o + j, a);
      a = _mm_add_epi32(a, i1);
      _mm_storeu_si128(o + j + 1, a);
      a = _mm_add_epi32(a, i2);
      _mm_storeu_si128(o + j + 2, a);
      a = _mm_add_epi32(a, i3);
      _mm_storeu_si128(o + j + 3, a);
    }
    for (; j < n; ++j) {
      a = _mm_add_epi32(a, _mm_loadu_si128(inc + keys[j]));
      _mm_storeu_si128(o + j, a);
    }
    acc = a;
  }
#else
  int32_t acc[4] = {0, 0, 0, 0};
  void run(const uint8_t* keys, int n, const void* increments, void* out) {
    const int32_t* inc = static_cast<const int32_t*>(increments);
    int32_t* o = static_cast<int32_t*>(out);
    for (int j = 0; j < n; ++j) {
      for (int c = 0; c < 4; ++c) o[4 * j + c] = acc[c] += inc[4 * keys[j] + c];
    }
  }
#endif
};
}  // namespace detail

template <typename RowFn>
void ClassAreaIntegrator::forEachRow(RowFn&& row_fn) {
  prepareCounts();
  for (int r = row_min_; r <= row_max_; ++r) {
    const int lo = lo_[static_cast<std::size_t>(r)], hi = hi_[static_cast<std::size_t>(r)];
    if (lo > hi) continue;
    Counts* p = counts_.data() + (row_base_[static_cast<std::size_t>(r)] + lo);
    p[0] = Counts{{0, 0, 0, 0}};
    row_fn(r, lo, hi, p + 1);
  }
  built_ = true;  // not before: a build that throws leaves no counts to read
}

template <typename ClassifyRow>
void ClassAreaIntegrator::build(ClassifyRow&& classify_row) {
  forEachRow([&](int r, int lo, int hi, Counts* out) {
    classes_.resize(static_cast<std::size_t>(hi - lo + 1));
    classify_row(r, lo, hi, classes_.data());
    detail::RowCounter counter;
    counter.run(classes_.data(), hi - lo + 1, identity_.data(), out);
  });
}

template <typename ClassifyRuns>
void ClassAreaIntegrator::buildFromGrid(ClassifyRuns&& classify_runs) {
  forEachRow([&](int r, int lo, int hi, Counts* out) {
    // Grid values as uint8 keys of the tables; add() keeps every batch row inside the grid.
    const uint8_t* values = reinterpret_cast<const uint8_t*>(grid_.data + static_cast<std::size_t>(r) *
                                                                              static_cast<std::size_t>(grid_.width));
    detail::RowCounter counter;
    int next = lo;
    classify_runs(r, lo, hi, [&](int c0, int c1, int table) {
      if (c1 < c0) return;
      if (c0 != next || c1 > hi || table < 0 || table >= kTables) {
        throw InvalidArgument("ClassAreaIntegrator::buildFromGrid: run [" + std::to_string(c0) + ", " +
                              std::to_string(c1) + "] table " + std::to_string(table) + " of row " + std::to_string(r) +
                              " does not continue its span at column " + std::to_string(next) + " or names no table");
      }
      counter.run(values + c0, c1 - c0 + 1, increments_[static_cast<std::size_t>(table)].data(), out + (c0 - lo));
      next = c1 + 1;
    });
    if (next != hi + 1) {
      throw InvalidArgument("ClassAreaIntegrator::buildFromGrid: the runs of row " + std::to_string(r) +
                            " end at column " + std::to_string(next - 1) + ", not " + std::to_string(hi));
    }
  });
}

template <typename ClassifyRuns>
void ClassAreaPlan::build(const GridView& grid, const ClassCountTables& tables, ClassCountScratch& scratch,
                          ClassifyRuns&& classify_runs) {
  if (scratch.counts.size() < static_cast<std::size_t>(count_size_)) {
    scratch.counts.resize(static_cast<std::size_t>(count_size_));
  }
  scratch.owner = nullptr;  // until built whole
  scratch_ = &scratch;
  // The runs first (checked), then counted in one pass (countRuns()).
  runs_.clear();
  const int rows = static_cast<int>(lo_.size());
  for (int r = 0; r < rows; ++r) {
    const int lo = lo_[static_cast<std::size_t>(r)], hi = hi_[static_cast<std::size_t>(r)];
    if (lo > hi) continue;
    const int32_t out = offset_[static_cast<std::size_t>(r)] + 1;
    // fits() keeps every row and column of the batch inside the grid.
    const int gr = row0_ + r - shift_r_;
    const int glo = col0_ + lo - shift_c_, ghi = col0_ + hi - shift_c_;
    const uint8_t* values = reinterpret_cast<const uint8_t*>(grid.data + static_cast<std::size_t>(gr) *
                                                                             static_cast<std::size_t>(grid.width));
    int next = glo;
    classify_runs(gr, glo, ghi, [&](int c0, int c1, int table) {
      if (c1 < c0) return;
      if (c0 != next || c1 > ghi || table < 0 || table >= ClassCountTables::kTables) {
        detail::throwBadRun("ClassAreaPlan::build", gr, c0, c1, table, next);
      }
      // Written in place: a Run built on the stack and copied was read back by one 16-byte load from the
      // narrower stores that wrote it (a store-forwarding stall per run).
      Run& run = runs_.emplace_back();
      run.values = values + c0;
      run.out = out + (c0 - glo);
      run.n = c1 - c0 + 1;
      run.table = static_cast<int16_t>(table);
      run.row_start = static_cast<int16_t>(c0 == glo);
      next = c1 + 1;
    });
    if (next != ghi + 1) detail::throwBadRun("ClassAreaPlan::build", gr, next, ghi, -1, next);
  }
  countRuns(tables);
  evaluateEdges();
  scratch.owner = this;
  built_ = true;
}

}  // namespace core
}  // namespace interaction_lane_grid
