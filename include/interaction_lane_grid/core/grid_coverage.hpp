#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "interaction_lane_grid/core/geometry.hpp"

namespace interaction_lane_grid {
namespace core {

/// A read-only view of an occupancy grid (nav_msgs/OccupancyGrid layout, unrotated): row-major, row index along
/// +y, int8 cells (0 free .. 100 occupied, -1 unknown).
struct GridView {
  const int8_t* data = nullptr;
  int width = 0;               ///< cells along x
  int height = 0;              ///< cells along y
  double resolution = 0.2;     ///< cell size [m]
  Point2 origin{0.0, 0.0};     ///< corner of cell (0, 0) in the fixed frame [m]

  int8_t at(int col, int row) const { return data[static_cast<std::size_t>(row) * width + col]; }
};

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
template <typename Visit>
double forEachCellCoverage(const GridView& grid, const Ring2& polygon, CoverageScratch& scratch, Visit&& visit);

/// The same, collected into `out` (cleared first).
double gridCoverage(const GridView& grid, const Ring2& polygon, std::vector<CellCoverage>& out,
                    CoverageScratch& scratch);
double gridCoverage(const GridView& grid, const Ring2& polygon, std::vector<CellCoverage>& out);

// ------------------------------------------------------------------------------------------------ implementation

namespace detail {
// floor() without the libm call: this runs a few hundred times per AOI cell.
inline int floorInt(double x) {
  const int i = static_cast<int>(x);
  return x < i ? i - 1 : i;
}
// An edge piece inside column k of the polygon's box with signed height dy and mean x (relative to the box's
// first column): the column gets dy * (k + 1 - x) (its part right of the edge), every column further right gets dy;
// stored as differences along the row. The box spans the whole polygon, so no bounds checks are needed.
inline void accumulate(double* row, int k, double dy, double xm) {
  const double f = static_cast<double>(k + 1) - xm;
  row[k] += dy * f;
  row[k + 1] += dy * (1.0 - f);
}
}  // namespace detail

template <typename Visit>
double forEachCellCoverage(const GridView& grid, const Ring2& polygon, CoverageScratch& scratch, Visit&& visit) {
  const std::size_t n = polygon.size();
  if (n < 3 || grid.width <= 0 || grid.height <= 0 || !(grid.resolution > 0.0)) return 0.0;
  const double inv = 1.0 / grid.resolution;
  const double cell_area = grid.resolution * grid.resolution;
  std::vector<Point2>& poly = scratch.polygon;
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
  const double shift = static_cast<double>(c0);
  for (std::size_t i = 0; i < n; ++i) {
    const Point2& p = poly[i];
    const Point2& q = poly[(i + 1) % n];
    if (p.y() == q.y()) continue;  // horizontal edges cover nothing
    const double dir = q.y() > p.y() ? 1.0 : -1.0;
    const Point2& lo = q.y() > p.y() ? p : q;
    const Point2& hi = q.y() > p.y() ? q : p;
    const double dxdy = (hi.x() - lo.x()) / (hi.y() - lo.y());
    const double dy_per_x = dxdy != 0.0 ? dir / std::abs(dxdy) : 0.0;  // hoisted: a division per piece cost more
    const int rs = std::max(vr0, detail::floorInt(lo.y()));
    const int re = std::min(vr1, detail::floorInt(hi.y()));
    // Walk the rows the edge crosses (only those visited matter), x advancing by dxdy per unit of y.
    double ya = std::max(lo.y(), static_cast<double>(rs));
    double xa = lo.x() - shift + (ya - lo.y()) * dxdy;
    for (int r = rs; r <= re; ++r) {
      const double yb = std::min(hi.y(), static_cast<double>(r + 1));
      if (!(yb > ya)) break;
      const double xb = xa + (yb - ya) * dxdy;
      const double d = (yb - ya) * dir;
      double* row = acc.data() + static_cast<std::size_t>(r - r0) * stride;
      const double xl = std::min(xa, xb), xr = std::max(xa, xb);
      const int jl = std::max(0, detail::floorInt(xl)), jr = std::min(cols - 1, detail::floorInt(xr));
      if (jl == jr || !(xr > xl)) {
        detail::accumulate(row, jl, d, 0.5 * (xl + xr));
      } else {
        // Split the row's piece at column boundaries: x is linear in y, so dy is shared in proportion to x.
        for (int j = jl; j <= jr; ++j) {
          const double x0 = std::max(xl, static_cast<double>(j)), x1 = std::min(xr, static_cast<double>(j + 1));
          if (x1 > x0) detail::accumulate(row, j, dy_per_x * (x1 - x0), 0.5 * (x0 + x1));
        }
      }
      ya = yb;
      xa = xb;
    }
  }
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

}  // namespace core
}  // namespace interaction_lane_grid
