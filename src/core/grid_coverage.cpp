#include "interaction_lane_grid/core/grid_coverage.hpp"

namespace interaction_lane_grid {
namespace core {

double gridCoverage(const GridView& grid, const Ring2& polygon, std::vector<CellCoverage>& out,
                    CoverageScratch& scratch) {
  out.clear();
  return forEachCellCoverage(grid, polygon, scratch,
                             [&out](int col, int row, double area) { out.push_back(CellCoverage{col, row, area}); });
}

double gridCoverage(const GridView& grid, const Ring2& polygon, std::vector<CellCoverage>& out) {
  CoverageScratch scratch;
  return gridCoverage(grid, polygon, out, scratch);
}

}  // namespace core
}  // namespace interaction_lane_grid
