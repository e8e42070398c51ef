#include "interaction_lane_grid/core/grid_coverage.hpp"

#include <algorithm>
#include <cmath>

namespace interaction_lane_grid {
namespace core {
namespace {

// floor() without the libm call: this runs a few hundred times per AOI cell.
inline int floorInt(double x) {
  const int i = static_cast<int>(x);
  return x < i ? i - 1 : i;
}

// Accumulation buffer of one polygon's bounding box on the grid. For every piece of an edge inside one grid cell
// (column j, one row) with signed height dy and mean x, the cell gets dy * (j + 1 - x) (the part of the cell
// right of the edge) and every cell further right gets dy; stored as differences, a prefix sum along the row
// gives each cell's exact covered fraction (the signed-area rasterization used by font renderers).
struct Accumulator {
  std::vector<double> acc;
  int r0 = 0, c0 = 0, c1 = 0, stride = 0;

  void add(double* row, int j, double dy, double xm) const {
    if (j > c1) return;  // only cells further right, outside the box
    if (j < c0) {        // left of the box: full coverage for every box cell to the right
      row[0] += dy;
      return;
    }
    const int k = j - c0;
    const double f = static_cast<double>(j + 1) - xm;
    row[k] += dy * f;
    row[k + 1] += dy * (1.0 - f);
  }
};

}  // namespace

double gridCoverage(const GridView& grid, const Ring2& polygon, std::vector<CellCoverage>& out) {
  out.clear();
  const std::size_t n = polygon.size();
  if (n < 3 || grid.width <= 0 || grid.height <= 0 || !(grid.resolution > 0.0)) return 0.0;
  const double inv = 1.0 / grid.resolution;
  const double cell_area = grid.resolution * grid.resolution;
  thread_local std::vector<Point2> poly;
  thread_local Accumulator a;
  poly.resize(n);
  double vmin = 1e300, vmax = -1e300, umin = 1e300, umax = -1e300;
  for (std::size_t i = 0; i < n; ++i) {
    poly[i] = (polygon[i] - grid.origin) * inv;  // grid units
    vmin = std::min(vmin, poly[i].y());
    vmax = std::max(vmax, poly[i].y());
    umin = std::min(umin, poly[i].x());
    umax = std::max(umax, poly[i].x());
  }
  const double total = std::abs(signedArea(poly)) * cell_area;
  const int r0 = std::max(0, floorInt(vmin));
  const int r1 = std::min(grid.height - 1, floorInt(vmax));
  a.c0 = std::max(0, floorInt(umin));
  a.c1 = std::min(grid.width - 1, floorInt(umax));
  if (r0 > r1 || a.c0 > a.c1) return total;
  a.r0 = r0;
  const int cols = a.c1 - a.c0 + 1;
  a.stride = cols + 1;
  a.acc.assign(static_cast<std::size_t>(r1 - r0 + 1) * static_cast<std::size_t>(a.stride), 0.0);

  for (std::size_t i = 0; i < n; ++i) {
    const Point2& p = poly[i];
    const Point2& q = poly[(i + 1) % n];
    if (p.y() == q.y()) continue;  // horizontal edges cover nothing
    const double dir = q.y() > p.y() ? 1.0 : -1.0;
    const Point2& lo = q.y() > p.y() ? p : q;
    const Point2& hi = q.y() > p.y() ? q : p;
    const double dxdy = (hi.x() - lo.x()) / (hi.y() - lo.y());
    // dy per unit of x along this edge, hoisted out of the row loop (a division per row piece cost more than
    // the rest of the piece).
    const double dy_per_x = dxdy != 0.0 ? dir / std::abs(dxdy) : 0.0;
    const int rs = std::max(r0, floorInt(lo.y()));
    const int re = std::min(r1, floorInt(hi.y()));
    for (int r = rs; r <= re; ++r) {
      const double ya = std::max(lo.y(), static_cast<double>(r)), yb = std::min(hi.y(), static_cast<double>(r + 1));
      if (!(yb > ya)) continue;
      const double xa = lo.x() + (ya - lo.y()) * dxdy, xb = lo.x() + (yb - lo.y()) * dxdy;
      const double d = (yb - ya) * dir;
      double* row = a.acc.data() + static_cast<std::size_t>(r - r0) * static_cast<std::size_t>(a.stride);
      const double xl = std::min(xa, xb), xr = std::max(xa, xb);
      const int jl = floorInt(xl), jr = floorInt(xr);
      if (jl == jr || !(xr > xl)) {
        a.add(row, jl, d, 0.5 * (xl + xr));
        continue;
      }
      // Split the row's piece at column boundaries: x is linear in y, so dy is shared in proportion to x.
      for (int j = jl; j <= jr; ++j) {
        const double x0 = std::max(xl, static_cast<double>(j)), x1 = std::min(xr, static_cast<double>(j + 1));
        if (x1 > x0) a.add(row, j, dy_per_x * (x1 - x0), 0.5 * (x0 + x1));
      }
    }
  }
  // Written through a raw pointer into a presized buffer: push_back's bookkeeping dominated this loop.
  out.resize(static_cast<std::size_t>(r1 - r0 + 1) * static_cast<std::size_t>(cols));
  CellCoverage* dst = out.data();
  for (int r = r0; r <= r1; ++r) {
    const double* row = a.acc.data() + static_cast<std::size_t>(r - r0) * static_cast<std::size_t>(a.stride);
    double cum = 0.0;
    for (int k = 0; k < cols; ++k) {
      cum += row[k];
      const double f = std::abs(cum);  // orientation-agnostic: counter-clockwise rings accumulate negative
      if (f > 1e-12) *dst++ = CellCoverage{a.c0 + k, r, std::min(f, 1.0) * cell_area};
    }
  }
  out.resize(static_cast<std::size_t>(dst - out.data()));
  return total;
}

}  // namespace core
}  // namespace interaction_lane_grid
