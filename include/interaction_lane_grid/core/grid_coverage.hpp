#pragma once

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

/// Exact area of a simple polygon inside each grid cell it touches (cells outside the grid are not reported), by
/// signed-area accumulation: each edge adds its share to the cells it crosses, a prefix sum per row gives the
/// covered fraction. Cost grows with the edges' lengths and the bounding box, not with clipping.
/// `out` is cleared and reused. Returns the polygon's total area [m^2].
double gridCoverage(const GridView& grid, const Ring2& polygon, std::vector<CellCoverage>& out);

}  // namespace core
}  // namespace interaction_lane_grid
