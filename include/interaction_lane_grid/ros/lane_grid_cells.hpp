#pragma once

// Finding and describing single cells of a LaneGrid message, for RViz's selection panel. Pure functions of the
// message (no Ogre, no display), so the lookup behind a click can be tested on its own.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "interaction_lane_grid/LaneGrid.h"

namespace interaction_lane_grid {
namespace ros_glue {

/// A cell of a message: lanes[lane].cells[cell].
struct CellRef {
  std::size_t lane = 0;
  std::size_t cell = 0;
  bool operator==(const CellRef& o) const { return lane == o.lane && cell == o.cell; }
};

/// The id a cell is drawn with in RViz's per-cell pick pass: 1 + its position among all the message's cells in
/// lane order. 0 stays free for "no cell" (the pick render's black background); ids use the 24 bits of a colour.
uint32_t cellPickId(const LaneGrid& msg, CellRef ref);
/// The inverse of cellPickId; nothing for 0 or an id past the message's cells.
std::optional<CellRef> cellForPickId(const LaneGrid& msg, uint64_t id);

/// Name of a LaneGridCell state ("Free" ... "Unknown"; "state N" for an unknown value).
std::string cellStateName(uint8_t state);

/// "lane L cell I" (I: the cell's walk-order index on its lane).
std::string cellTitle(const LaneGridLane& lane, const LaneGridCell& cell);

/// One line of a cell's details in the selection panel.
struct CellDetail {
  std::string name;
  std::string value;
  std::string description;
};
/// State (and base state), the four fractions, s-range, distance, occupying and cause object of a cell.
std::vector<CellDetail> cellDetails(const LaneGridLane& lane, const LaneGridCell& cell);

}  // namespace ros_glue
}  // namespace interaction_lane_grid
