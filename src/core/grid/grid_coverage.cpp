#include "interaction_lane_grid/core/grid/grid_coverage.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#if defined(__SSE2__)
#include <emmintrin.h>
#include <immintrin.h>
#endif

#include "interaction_lane_grid/core/common/errors.hpp"

namespace interaction_lane_grid {
namespace core {

void checkGridView(const GridView& g) {
  auto bad = [](const std::string& what) { throw InvalidArgument("occupancy grid: " + what); };
  if (g.width < 0 || g.height < 0 || g.width > kMaxGridSideCells || g.height > kMaxGridSideCells ||
      static_cast<double>(g.width) * g.height > kMaxGridCells) {
    bad("size " + std::to_string(g.width) + " x " + std::to_string(g.height) + " cells is beyond " +
        std::to_string(kMaxGridSideCells) + " cells a side or " + std::to_string(kMaxGridCells) + " cells");
  }
  if (!(g.resolution >= kMinGridResolutionM && g.resolution <= kMaxGridResolutionM)) {
    bad("resolution " + std::to_string(g.resolution) + " m is outside [" + std::to_string(kMinGridResolutionM) + ", " +
        std::to_string(kMaxGridResolutionM) + "] m");
  }
  if (!usablePoint(g.origin)) {
    bad("origin (" + std::to_string(g.origin.x()) + ", " + std::to_string(g.origin.y()) + ") is not finite or beyond " +
        std::to_string(kMaxCoordinateM) + " m");
  }
  if (g.data == nullptr && g.width > 0 && g.height > 0) bad("no data for a non-empty grid");
}

double gridCoverage(const GridView& grid, const Ring2& polygon, std::vector<CellCoverage>& out,
                    CoverageScratch& scratch) {
  out.clear();
  return forEachCellCoverage(grid, polygon, scratch, [&out](int col, int row, double area) {
    out.push_back(CellCoverage{col, row, area});
  });
}

double gridCoverage(const GridView& grid, const Ring2& polygon, std::vector<CellCoverage>& out) {
  CoverageScratch scratch;
  return gridCoverage(grid, polygon, out, scratch);
}

void ClassAreaIntegrator::begin(const GridView& grid) {
  checkGridView(grid);
  grid_ = grid;
  const std::size_t h = static_cast<std::size_t>(std::max(grid.height, 0));
  if (lo_.size() != h) {
    lo_.assign(h, 1);
    hi_.assign(h, 0);
    row_base_.assign(h, 0);
  } else {
    for (int r = row_min_; r <= row_max_; ++r) {
      lo_[static_cast<std::size_t>(r)] = 1;
      hi_[static_cast<std::size_t>(r)] = 0;
    }
  }
  row_min_ = grid.height;
  row_max_ = -1;
  points_.clear();
  starts_.assign(1, 0);
  boxes_.clear();
  built_ = false;
  prev_index_ = -1;
}

int ClassAreaIntegrator::add(const Ring2& polygon) {
  const GridView& g = grid_;
  if (polygon.size() < 3 || !(g.resolution > 0.0) || g.data == nullptr) return -1;
  const std::size_t first = points_.size();
  points_.resize(first + polygon.size());
  const Box2 box = detail::toGridUnits(g, polygon, points_.data() + first);
  // The grid units themselves: a finite polygon on a far origin or a tiny resolution overflows them.
  const bool finite = std::all_of(points_.begin() + static_cast<std::ptrdiff_t>(first), points_.end(),
                                  [](const Point2& p) { return p.allFinite(); });
  if (!finite || !(box.min.y() >= 0.0 && box.min.x() >= 0.0 && box.max.y() < g.height && box.max.x() < g.width)) {
    points_.resize(first);
    return -1;
  }
  const GridBox b{detail::floorInt(box.min.y()), detail::floorInt(box.max.y()), detail::floorInt(box.min.x()),
                  detail::floorInt(box.max.x())};
  for (int r = b.r0; r <= b.r1; ++r) {
    int& lo = lo_[static_cast<std::size_t>(r)];
    int& hi = hi_[static_cast<std::size_t>(r)];
    if (lo > hi) {
      lo = b.c0;
      hi = b.c1;
    } else {
      lo = std::min(lo, b.c0);
      hi = std::max(hi, b.c1);
    }
  }
  row_min_ = std::min(row_min_, b.r0);
  row_max_ = std::max(row_max_, b.r1);
  starts_.push_back(points_.size());
  boxes_.push_back(b);
  built_ = false;
  return static_cast<int>(boxes_.size()) - 1;
}

void ClassAreaIntegrator::setClassTable(int table, const std::array<uint8_t, 256>& classes) {
  if (table < 0 || table >= kTables) {
    throw InvalidArgument("ClassAreaIntegrator::setClassTable: table " + std::to_string(table) + " is not in [0, " +
                          std::to_string(kTables) + ")");
  }
  for (std::size_t v = 0; v < 256; ++v) {
    const int k = classes[v];
    increments_[static_cast<std::size_t>(table)][v] = Counts{{k == 0 ? 1 : 0, k == 1 ? 1 : 0, k == 2 ? 1 : 0, 1}};
  }
}

void ClassAreaIntegrator::prepareCounts() {
  static_assert(kClasses == 3, "a Counts holds kClasses counts and the count of every cell");
  if (!identity_set_) {
    for (int k = 0; k < 256; ++k) identity_[static_cast<std::size_t>(k)] = Counts{{k == 0, k == 1, k == 2, 1}};
    identity_set_ = true;
  }
  std::ptrdiff_t total = 0;
  for (int r = row_min_; r <= row_max_; ++r) {
    const std::size_t ri = static_cast<std::size_t>(r);
    row_base_[ri] = total - lo_[ri];
    if (lo_[ri] <= hi_[ri]) total += hi_[ri] - lo_[ri] + 2;  // columns lo..hi + 1
  }
  counts_.resize(static_cast<std::size_t>(total));
  prev_index_ = -1;  // edge sums belong to the counts they were made with
  built_ = false;
}

double ClassAreaIntegrator::areas(int index, Areas& out) {
  if (index < 0 || static_cast<std::size_t>(index) >= boxes_.size() || !built_) {
    throw InvalidArgument("ClassAreaIntegrator::areas: polygon " + std::to_string(index) +
                          (built_ ? " is not in this batch" : ": build() has not run since the last add()"));
  }
  const GridBox& b = boxes_[static_cast<std::size_t>(index)];
  const Point2* poly = points_.data() + starts_[static_cast<std::size_t>(index)];
  const std::size_t n = starts_[static_cast<std::size_t>(index) + 1] - starts_[static_cast<std::size_t>(index)];
  const Counts* counts = counts_.data();
  const std::ptrdiff_t* row_base = row_base_.data();
  if (prev_index_ < 0 || index != prev_index_ + 1) prev_edges_.clear();
  double sum[4] = {0.0, 0.0, 0.0, 0.0};
  edges_.clear();
  for (std::size_t i = 0; i < n; ++i) {
    EdgeSums e{poly[i], poly[(i + 1) % n], {0.0, 0.0, 0.0, 0.0}};
    // Neighbouring cells share their cut: an edge the previous polygon had the other way round contributes the
    // opposite (the sums are linear in the edge and the counts are the batch's).
    const EdgeSums* shared = nullptr;
    for (const EdgeSums& o : prev_edges_) {
      if (o.q == e.p && o.p == e.q) {
        shared = &o;
        break;
      }
    }
    if (shared != nullptr) {
      for (int c = 0; c < 4; ++c) e.s[c] = -shared->s[c];
    } else {
#if defined(__SSE2__)
      // Two lanes at a time by hand: the compiler keeps this loop scalar, and it is the innermost one.
      __m128d s01 = _mm_setzero_pd(), s23 = _mm_setzero_pd();
      detail::walkEdge(e.p, e.q, b.r0, b.r1, 0.0, grid_.width, [&](int r, int k, double dy, double xm) {
        // The piece adds a = dy * f at column k and dy - a from k + 1 on: weigh by the prefix counts there.
        const double a = dy * (static_cast<double>(k + 1) - xm);
        const __m128d va = _mm_set1_pd(a), vr = _mm_set1_pd(dy - a);
        const __m128i* p = reinterpret_cast<const __m128i*>(counts + (row_base[r] + k));  // p[1]: column k + 1
        const __m128i ck = _mm_loadu_si128(p), ck1 = _mm_loadu_si128(p + 1);
        // int32 -> double is exact: the same sums as doubles would give.
        const __m128d k01 = _mm_cvtepi32_pd(ck), k23 = _mm_cvtepi32_pd(_mm_unpackhi_epi64(ck, ck));
        const __m128d l01 = _mm_cvtepi32_pd(ck1), l23 = _mm_cvtepi32_pd(_mm_unpackhi_epi64(ck1, ck1));
        s01 = _mm_add_pd(s01, _mm_add_pd(_mm_mul_pd(va, k01), _mm_mul_pd(vr, l01)));
        s23 = _mm_add_pd(s23, _mm_add_pd(_mm_mul_pd(va, k23), _mm_mul_pd(vr, l23)));
      });
      _mm_storeu_pd(e.s, s01);
      _mm_storeu_pd(e.s + 2, s23);
#else
      detail::walkEdge(e.p, e.q, b.r0, b.r1, 0.0, grid_.width, [&](int r, int k, double dy, double xm) {
        const double a = dy * (static_cast<double>(k + 1) - xm), rest = dy - a;
        const Counts* p = counts + (row_base[r] + k);
        for (int c = 0; c < 4; ++c) {
          e.s[c] += a * static_cast<double>(p[0].n[c]) + rest * static_cast<double>(p[1].n[c]);
        }
      });
#endif
    }
    for (int c = 0; c < 4; ++c) sum[c] += e.s[c];
    edges_.push_back(e);
  }
  prev_edges_.swap(edges_);
  prev_index_ = index;
  // Rows sum to zero, so sum(coverage * class) = -sum(contribution * cells left of it); counter-clockwise rings
  // accumulate negative coverage, and the all-cells lane gives the orientation.
  const double cell_area = grid_.resolution * grid_.resolution;
  const double sign = sum[3] > 0.0 ? 1.0 : -1.0;
  for (int c = 0; c < kClasses; ++c) out[static_cast<std::size_t>(c)] = std::max(0.0, sign * sum[c]) * cell_area;
  return std::abs(sum[3]) * cell_area;
}

namespace detail {
void throwBadRun(const char* who, int row, int c0, int c1, int table, int next) {
  throw InvalidArgument(std::string(who) + ": run [" + std::to_string(c0) + ", " + std::to_string(c1) + "] table " +
                        std::to_string(table) + " of row " + std::to_string(row) +
                        " does not continue its span at column " + std::to_string(next) +
                        ", names no table or the runs end before the span");
}
}  // namespace detail

void ClassCountTables::set(int table, const std::array<uint8_t, 256>& classes) {
  if (table < 0 || table >= kTables) {
    throw InvalidArgument("ClassCountTables::set: table " + std::to_string(table) + " is not in [0, " +
                          std::to_string(kTables) + ")");
  }
  for (std::size_t v = 0; v < 256; ++v) {
    const int k = classes[v];
    increments[static_cast<std::size_t>(table)][v] =
        Counts{{static_cast<int16_t>(k == 0), static_cast<int16_t>(k == 1), static_cast<int16_t>(k == 2), 0}};
  }
}

bool ClassAreaPlan::plan(const GridView& lattice, const Ring2* const* polygons, std::size_t n) {
  lo_.clear();
  hi_.clear();
  offset_.clear();
  count_size_ = 0;
  scratch_ = nullptr;
  index_.clear();
  weight_.clear();
  edge_starts_.assign(1, 0);
  refs_.clear();
  starts_.assign(1, 0);
  areas_.clear();
  sums_.clear();
  built_ = false;
  resolution_ = lattice.resolution;
  origin_ = lattice.origin;
  shift_r_ = shift_c_ = 0;
  if (n == 0 || !(resolution_ > 0.0) || !std::isfinite(resolution_) || !origin_.allFinite()) return false;
  // The polygons in grid units of the lattice, one after the other.
  points_.clear();
  std::vector<uint32_t>& point_starts = touched_starts_;
  point_starts.assign(1, 0);
  Box2 box;
  for (std::size_t i = 0; i < n; ++i) {
    const Ring2& p = *polygons[i];
    if (p.size() < 3) return false;
    const std::size_t first = points_.size();
    points_.resize(first + p.size());
    const Box2 b = detail::toGridUnits(lattice, p, points_.data() + first);
    box.extend(b.min);
    box.extend(b.max);
    point_starts.push_back(static_cast<uint32_t>(points_.size()));
  }
  if (!std::all_of(points_.begin(), points_.end(), [](const Point2& p) { return p.allFinite(); })) return false;
  if (!(box.max.x() - box.min.x() <= kMaxCoverageSpanCells && box.max.y() - box.min.y() <= kMaxCoverageSpanCells) ||
      !(std::abs(box.min.x()) < 1e9 && std::abs(box.min.y()) < 1e9 && std::abs(box.max.x()) < 1e9 &&
        std::abs(box.max.y()) < 1e9)) {
    return false;
  }
  row0_ = detail::floorInt(box.min.y());
  col0_ = detail::floorInt(box.min.x());
  const int rows = detail::floorInt(box.max.y()) - row0_ + 1, cols = detail::floorInt(box.max.x()) - col0_ + 1;
  const Point2 base(col0_, row0_);
  for (Point2& p : points_) p -= base;
  // Every edge's pieces (forEachCellCoverage's), an edge shared with the polygon before (the other way round) once:
  // its pieces are the same with the opposite sign. Per row, the columns they fall in set the span of counts.
  lo_.assign(static_cast<std::size_t>(rows), std::numeric_limits<int>::max());
  hi_.assign(static_cast<std::size_t>(rows), std::numeric_limits<int>::min());
  pieces_.clear();
  piece_starts_.assign(1, 0);              // per edge
  std::size_t prev_first = 0, prev_n = 0;  // the previous polygon's edges: refs_[prev_first, prev_first + prev_n)
  int32_t edges = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Point2* poly = points_.data() + point_starts[i];
    const std::size_t m = point_starts[i + 1] - point_starts[i];
    const Point2* prev = i > 0 ? points_.data() + point_starts[i - 1] : nullptr;
    const std::size_t first_ref = refs_.size();
    for (std::size_t e = 0; e < m; ++e) {
      const Point2& a = poly[e];
      const Point2& b = poly[(e + 1) % m];
      int32_t ref = 0;
      for (std::size_t k = 0; k < prev_n && prev != nullptr; ++k) {
        if (prev[k] == b && prev[(k + 1) % prev_n] == a) {
          ref = -refs_[prev_first + k];
          break;
        }
      }
      if (ref == 0) {
        detail::walkEdge(a, b, 0, rows - 1, 0.0, cols, [&](int r, int k, double dy, double xm) {
          const double wa = dy * (static_cast<double>(k + 1) - xm);
          pieces_.push_back(Piece{r, k, wa, dy - wa});
          int& lo = lo_[static_cast<std::size_t>(r)];
          int& hi = hi_[static_cast<std::size_t>(r)];
          lo = std::min(lo, k);
          hi = std::max(hi, k);
        });
        piece_starts_.push_back(static_cast<uint32_t>(pieces_.size()));
        ref = ++edges;
      }
      refs_.push_back(ref);
    }
    prev_first = first_ref;
    prev_n = m;
    starts_.push_back(static_cast<uint32_t>(refs_.size()));
  }
  // Row r's counts: offset_[r] + j holds the counts of columns [lo, lo + j), j = 0 .. hi - lo + 1.
  offset_.resize(static_cast<std::size_t>(rows));
  int32_t total = 0;
  first_row_ = rows;
  last_row_ = -1;
  lo_min_ = std::numeric_limits<int>::max();
  hi_max_ = std::numeric_limits<int>::min();
  for (int r = 0; r < rows; ++r) {
    const std::size_t ri = static_cast<std::size_t>(r);
    offset_[ri] = total;
    if (lo_[ri] > hi_[ri]) continue;
    total += hi_[ri] - lo_[ri] + 2;
    first_row_ = std::min(first_row_, r);
    last_row_ = r;
    lo_min_ = std::min(lo_min_, lo_[ri]);
    hi_max_ = std::max(hi_max_, hi_[ri]);
  }
  if (last_row_ < 0) {
    starts_.assign(1, 0);
    refs_.clear();
    return false;
  }
  count_size_ = total;

  // Per edge, its pieces' weights merged per count; the count of every cell left of column k is k - lo, which gives
  // its share of the signed area from the geometry alone.
  dense_.assign(static_cast<std::size_t>(total), 0.0);
  seen_.assign(static_cast<std::size_t>(total), 0);
  const double cell_area = resolution_ * resolution_;
  std::vector<double>& edge_all = sums_;  // scratch until the first build
  edge_all.assign(static_cast<std::size_t>(edges), 0.0);
  for (int32_t e = 0; e < edges; ++e) {
    touched_.clear();
    double all = 0.0;
    auto add = [&](int32_t idx, double w) {
      if (!seen_[static_cast<std::size_t>(idx)]) {
        seen_[static_cast<std::size_t>(idx)] = 1;
        touched_.push_back(idx);
      }
      dense_[static_cast<std::size_t>(idx)] += w;
    };
    for (uint32_t j = piece_starts_[static_cast<std::size_t>(e)]; j < piece_starts_[static_cast<std::size_t>(e) + 1];
         ++j) {
      const Piece& p = pieces_[j];
      const std::size_t ri = static_cast<std::size_t>(p.row);
      const int32_t idx = offset_[ri] + (p.col - lo_[ri]);
      add(idx, p.a);
      add(idx + 1, p.b);
      all += p.a * static_cast<double>(p.col - lo_[ri]) + p.b * static_cast<double>(p.col + 1 - lo_[ri]);
    }
    for (const int32_t idx : touched_) {
      const std::size_t k = static_cast<std::size_t>(idx);
      if (dense_[k] != 0.0) {
        index_.push_back(idx);
        weight_.push_back(dense_[k] * cell_area);
      }
      dense_[k] = 0.0;
      seen_[k] = 0;
    }
    edge_starts_.push_back(static_cast<uint32_t>(index_.size()));
    edge_all[static_cast<std::size_t>(e)] = all;
  }
  // Per polygon, its signed area from its edges; counter-clockwise rings accumulate negative coverage, so the sign
  // is folded into the polygon's references.
  for (std::size_t i = 0; i < n; ++i) {
    double all = 0.0;
    for (uint32_t j = starts_[i]; j < starts_[i + 1]; ++j) {
      const int32_t ref = refs_[j];
      all += ref > 0 ? edge_all[static_cast<std::size_t>(ref - 1)] : -edge_all[static_cast<std::size_t>(-ref - 1)];
    }
    if (!(all > 0.0)) {
      for (uint32_t j = starts_[i]; j < starts_[i + 1]; ++j) refs_[j] = -refs_[j];
    }
    areas_.push_back(std::abs(all) * cell_area);
  }
  sums_.assign(4 * static_cast<std::size_t>(edges), 0.0);
  return true;
}

namespace {
// Each edge's class sums: the weighted reads of its entries, in two chains (even and odd entries) so that the adds
// do not wait on each other, added at the end. The AVX2 version takes the same steps in each lane (a multiply, then
// an add: no fused multiply-add), so both give the same sums to the last bit.
#if defined(__SSE2__)
// One entry's counts (4 x int16, all >= 0) widened to 4 x int32.
inline __m128i loadCounts(const ClassCountTables::Counts* c) {
  return _mm_unpacklo_epi16(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(c)), _mm_setzero_si128());
}
void evaluateEdgesSse2(const ClassCountTables::Counts* counts, const int32_t* idx, const double* w,
                       const uint32_t* starts, std::size_t edges, double* sums) {
  for (std::size_t e = 0; e < edges; ++e) {
    __m128d a01 = _mm_setzero_pd(), a23 = _mm_setzero_pd(), b01 = _mm_setzero_pd(), b23 = _mm_setzero_pd();
    uint32_t j = starts[e];
    const uint32_t end = starts[e + 1];
    for (; j + 2 <= end; j += 2) {
      const __m128i c = loadCounts(counts + idx[j]);
      const __m128i d = loadCounts(counts + idx[j + 1]);
      const __m128d wc = _mm_set1_pd(w[j]), wd = _mm_set1_pd(w[j + 1]);
      a01 = _mm_add_pd(a01, _mm_mul_pd(wc, _mm_cvtepi32_pd(c)));
      a23 = _mm_add_pd(a23, _mm_mul_pd(wc, _mm_cvtepi32_pd(_mm_unpackhi_epi64(c, c))));
      b01 = _mm_add_pd(b01, _mm_mul_pd(wd, _mm_cvtepi32_pd(d)));
      b23 = _mm_add_pd(b23, _mm_mul_pd(wd, _mm_cvtepi32_pd(_mm_unpackhi_epi64(d, d))));
    }
    if (j < end) {
      const __m128i c = loadCounts(counts + idx[j]);
      const __m128d wc = _mm_set1_pd(w[j]);
      a01 = _mm_add_pd(a01, _mm_mul_pd(wc, _mm_cvtepi32_pd(c)));
      a23 = _mm_add_pd(a23, _mm_mul_pd(wc, _mm_cvtepi32_pd(_mm_unpackhi_epi64(c, c))));
    }
    _mm_storeu_pd(sums + 4 * e, _mm_add_pd(a01, b01));
    _mm_storeu_pd(sums + 4 * e + 2, _mm_add_pd(a23, b23));
  }
}
#else
void evaluateEdgesScalar(const ClassCountTables::Counts* counts, const int32_t* idx, const double* w,
                         const uint32_t* starts, std::size_t edges, double* sums) {
  for (std::size_t e = 0; e < edges; ++e) {
    double a[4] = {0.0, 0.0, 0.0, 0.0}, b[4] = {0.0, 0.0, 0.0, 0.0};
    uint32_t j = starts[e];
    const uint32_t end = starts[e + 1];
    for (; j + 2 <= end; j += 2) {
      for (int c = 0; c < 4; ++c) {
        a[c] += w[j] * static_cast<double>(counts[idx[j]].n[c]);
        b[c] += w[j + 1] * static_cast<double>(counts[idx[j + 1]].n[c]);
      }
    }
    if (j < end) {
      for (int c = 0; c < 4; ++c) a[c] += w[j] * static_cast<double>(counts[idx[j]].n[c]);
    }
    for (int c = 0; c < 4; ++c) sums[4 * e + static_cast<std::size_t>(c)] = a[c] + b[c];
  }
}
#endif

#if defined(__x86_64__) && defined(__GNUC__)
__attribute__((target("avx2"))) void evaluateEdgesAvx2(const ClassCountTables::Counts* counts, const int32_t* idx,
                                                       const double* w, const uint32_t* starts, std::size_t edges,
                                                       double* sums) {
  for (std::size_t e = 0; e < edges; ++e) {
    __m256d a = _mm256_setzero_pd(), b = _mm256_setzero_pd();
    uint32_t j = starts[e];
    const uint32_t end = starts[e + 1];
    for (; j + 2 <= end; j += 2) {
      const __m256d c = _mm256_cvtepi32_pd(loadCounts(counts + idx[j]));
      const __m256d d = _mm256_cvtepi32_pd(loadCounts(counts + idx[j + 1]));
      a = _mm256_add_pd(a, _mm256_mul_pd(_mm256_broadcast_sd(w + j), c));
      b = _mm256_add_pd(b, _mm256_mul_pd(_mm256_broadcast_sd(w + j + 1), d));
    }
    if (j < end) {
      const __m256d c = _mm256_cvtepi32_pd(loadCounts(counts + idx[j]));
      a = _mm256_add_pd(a, _mm256_mul_pd(_mm256_broadcast_sd(w + j), c));
    }
    _mm256_storeu_pd(sums + 4 * e, _mm256_add_pd(a, b));
  }
}
const bool kHaveAvx2 = __builtin_cpu_supports("avx2");
#else
constexpr bool kHaveAvx2 = false;
#endif
}  // namespace

namespace {
// The counts of one run: out[j] = acc + the increments of keys[0..j] (int16 lanes); returns the running counts.
// The AVX2 build takes the same integer steps in VEX encoding; the counts are exact integers either way.
#if defined(__SSE2__)
inline __attribute__((always_inline)) __m128i countRun(const uint8_t* keys, int32_t n,
                                                       const ClassCountTables::Counts* inc, ClassCountTables::Counts* o,
                                                       __m128i a) {
  // 8-byte counts: the low half of the vector (the high half stays zero).
  auto load = [inc](uint8_t k) { return _mm_loadl_epi64(reinterpret_cast<const __m128i*>(inc + k)); };
  auto store = [o](int32_t j, __m128i v) { _mm_storel_epi64(reinterpret_cast<__m128i*>(o + j), v); };
  int32_t j = 0;
  for (; j + 4 <= n; j += 4) {
    a = _mm_add_epi16(a, load(keys[j]));
    store(j, a);
    a = _mm_add_epi16(a, load(keys[j + 1]));
    store(j + 1, a);
    a = _mm_add_epi16(a, load(keys[j + 2]));
    store(j + 2, a);
    a = _mm_add_epi16(a, load(keys[j + 3]));
    store(j + 3, a);
  }
  for (; j < n; ++j) {
    a = _mm_add_epi16(a, load(keys[j]));
    store(j, a);
  }
  return a;
}
__m128i countRunSse2(const uint8_t* keys, int32_t n, const ClassCountTables::Counts* inc, ClassCountTables::Counts* o,
                     __m128i a) {
  return countRun(keys, n, inc, o, a);
}
#if defined(__x86_64__) && defined(__GNUC__)
__attribute__((target("avx2"))) __m128i countRunAvx2(const uint8_t* keys, int32_t n,
                                                     const ClassCountTables::Counts* inc, ClassCountTables::Counts* o,
                                                     __m128i a) {
  return countRun(keys, n, inc, o, a);
}
#endif
#endif
}  // namespace

void ClassAreaPlan::countRuns(const ClassCountTables& tables) {
  Counts* counts = scratch_->counts.data();
#if defined(__SSE2__)
  auto count = countRunSse2;
#if defined(__x86_64__) && defined(__GNUC__)
  if (__builtin_cpu_supports("avx2")) count = countRunAvx2;
#endif
  __m128i acc = _mm_setzero_si128();
  for (const Run& run : runs_) {
    if (run.row_start) {
      acc = _mm_setzero_si128();
      counts[run.out - 1] = Counts{{0, 0, 0, 0}};
    }
    acc =
        count(run.values, run.n, tables.increments[static_cast<std::size_t>(run.table)].data(), counts + run.out, acc);
  }
#else
  Counts acc{{0, 0, 0, 0}};
  for (const Run& run : runs_) {
    if (run.row_start) {
      acc = Counts{{0, 0, 0, 0}};
      counts[run.out - 1] = acc;
    }
    const Counts* inc = tables.increments[static_cast<std::size_t>(run.table)].data();
    for (int32_t j = 0; j < run.n; ++j) {
      for (int c = 0; c < 4; ++c) acc.n[c] = static_cast<int16_t>(acc.n[c] + inc[run.values[j]].n[c]);
      counts[run.out + j] = acc;
    }
  }
#endif
}

void ClassAreaPlan::evaluateEdges() {
  const std::size_t edges = edge_starts_.size() - 1;
  const ClassCountTables::Counts* counts = scratch_->counts.data();
#if defined(__x86_64__) && defined(__GNUC__)
  if (kHaveAvx2) {
    evaluateEdgesAvx2(counts, index_.data(), weight_.data(), edge_starts_.data(), edges, sums_.data());
    return;
  }
#endif
#if defined(__SSE2__)
  evaluateEdgesSse2(counts, index_.data(), weight_.data(), edge_starts_.data(), edges, sums_.data());
#else
  evaluateEdgesScalar(counts, index_.data(), weight_.data(), edge_starts_.data(), edges, sums_.data());
#endif
}

bool ClassAreaPlan::fits(const GridView& grid) {
  built_ = false;
  if (areas_.empty() || grid.data == nullptr || grid.width <= 0 || grid.height <= 0) return false;
  if (grid.resolution != resolution_) return false;
  const double fr = (grid.origin.y() - origin_.y()) / resolution_, fc = (grid.origin.x() - origin_.x()) / resolution_;
  if (!(std::abs(fr) < 1e9 && std::abs(fc) < 1e9)) return false;
  const double rr = std::round(fr), rc = std::round(fc);
  // Whole grid cells apart (the free-space window snaps its origin to its lattice): the planned weights hold.
  if (std::abs(fr - rr) > 1e-9 || std::abs(fc - rc) > 1e-9) return false;
  shift_r_ = static_cast<int>(rr);
  shift_c_ = static_cast<int>(rc);
  return row0_ + first_row_ - shift_r_ >= 0 && row0_ + last_row_ - shift_r_ < grid.height &&
         col0_ + lo_min_ - shift_c_ >= 0 && col0_ + hi_max_ - shift_c_ < grid.width;
}

bool ClassAreaPlan::onLattice(const GridView& grid) const {
  if (grid.resolution != resolution_ || !(resolution_ > 0.0)) return false;
  const double fr = (grid.origin.y() - origin_.y()) / resolution_, fc = (grid.origin.x() - origin_.x()) / resolution_;
  if (!(std::abs(fr) < 1e9 && std::abs(fc) < 1e9)) return false;
  return std::abs(fr - std::round(fr)) <= 1e-9 && std::abs(fc - std::round(fc)) <= 1e-9;
}

double ClassAreaPlan::areas(std::size_t i, Areas& out) const {
  if (i >= areas_.size() || !built_ || scratch_ == nullptr || scratch_->owner != this) {
    throw InvalidArgument("ClassAreaPlan::areas: polygon " + std::to_string(i) +
                          (i >= areas_.size() ? " is not in this plan"
                                              : ": build() has not run since fits(), or its counts were overwritten"));
  }
  double s[3] = {0.0, 0.0, 0.0};
  for (uint32_t j = starts_[i]; j < starts_[i + 1]; ++j) {
    const int32_t ref = refs_[j];
    const double* e = sums_.data() + 4 * static_cast<std::size_t>(ref > 0 ? ref - 1 : -ref - 1);
    if (ref > 0) {
      for (int c = 0; c < 3; ++c) s[c] += e[c];
    } else {
      for (int c = 0; c < 3; ++c) s[c] -= e[c];
    }
  }
  for (int c = 0; c < kClasses; ++c) out[static_cast<std::size_t>(c)] = std::max(0.0, s[c]);
  return areas_[i];
}

}  // namespace core
}  // namespace interaction_lane_grid
