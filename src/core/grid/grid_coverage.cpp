#include "interaction_lane_grid/core/grid/grid_coverage.hpp"

#include <algorithm>
#include <string>

#if defined(__SSE2__)
#include <emmintrin.h>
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

}  // namespace core
}  // namespace interaction_lane_grid
