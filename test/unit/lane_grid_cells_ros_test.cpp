// The lookup behind a click on the RViz LaneGrid display (pick id -> cell of the message) and what the selection
// panel then shows of the cell, without a display.

#include <set>
#include <string>

#include <gtest/gtest.h>

#include "interaction_lane_grid/AoiLane.h"
#include "interaction_lane_grid/ros/lane_grid_cells.hpp"

namespace rg = interaction_lane_grid::ros_glue;
using interaction_lane_grid::AoiLane;
using interaction_lane_grid::LaneGrid;
using interaction_lane_grid::LaneGridCell;
using interaction_lane_grid::LaneGridLane;

namespace {
// Lanes with 3, 0 and 2 cells (an empty lane must not shift the ids of the next one).
LaneGrid grid() {
  LaneGrid g;
  for (const auto& [id, n] : {std::pair<int64_t, int>{1011, 3}, {1012, 0}, {1013, 2}}) {
    LaneGridLane l;
    l.lane = id;
    for (int i = 0; i < n; ++i) {
      LaneGridCell c;
      c.index = static_cast<uint32_t>(10 + i);
      l.cells.push_back(c);
    }
    g.lanes.push_back(l);
  }
  return g;
}

std::string detail(const std::vector<rg::CellDetail>& rows, const std::string& name) {
  for (const auto& r : rows) {
    if (r.name == name) return r.value;
  }
  return "(missing " + name + ")";
}
}  // namespace

TEST(LaneGridCells, PickIdsRoundTripOverEveryCell) {
  const LaneGrid g = grid();
  std::set<uint32_t> ids;
  for (std::size_t l = 0; l < g.lanes.size(); ++l) {
    for (std::size_t c = 0; c < g.lanes[l].cells.size(); ++c) {
      const uint32_t id = rg::cellPickId(g, {l, c});
      EXPECT_NE(id, 0u) << "0 is the pick render's background";
      ids.insert(id);
      const auto back = rg::cellForPickId(g, id);
      ASSERT_TRUE(back.has_value()) << id;
      EXPECT_EQ(back->lane, l);
      EXPECT_EQ(back->cell, c);
    }
  }
  EXPECT_EQ(ids, (std::set<uint32_t>{1, 2, 3, 4, 5}));
}

TEST(LaneGridCells, IdsOutsideTheMessageFindNothing) {
  const LaneGrid g = grid();
  EXPECT_FALSE(rg::cellForPickId(g, 0).has_value());
  EXPECT_FALSE(rg::cellForPickId(g, 6).has_value());
  EXPECT_FALSE(rg::cellForPickId(g, 0xffffffu).has_value());
  EXPECT_FALSE(rg::cellForPickId(LaneGrid(), 1).has_value());
  // The last cell: lane 2 (1013), second cell.
  const auto last = rg::cellForPickId(g, 5);
  ASSERT_TRUE(last.has_value());
  EXPECT_EQ(last->lane, 2u);
  EXPECT_EQ(last->cell, 1u);
}

TEST(LaneGridCells, DetailsNameEverythingThePanelShows) {
  LaneGridLane lane;
  lane.lane = -1011;
  lane.order = 1;
  lane.type = AoiLane::MERGING;
  LaneGridCell c;
  c.index = 42;
  c.state = LaneGridCell::PROTECTED;
  c.base_state = LaneGridCell::FREE;
  c.free_fraction = 0.95f;
  c.occupied_fraction = 0.0f;
  c.hidden_fraction = 0.05f;
  c.unknown_fraction = 0.0f;
  c.s_begin = 12.0;
  c.s_end = 13.0;
  c.distance = 34.26;
  c.occupying_object = -1;
  c.cause_object = 2;
  EXPECT_EQ(rg::cellTitle(lane, c), "lane -1011 cell 42");
  const auto rows = rg::cellDetails(lane, c);
  EXPECT_EQ(detail(rows, "State"), "Protected");
  EXPECT_EQ(detail(rows, "Base state"), "Free");
  EXPECT_EQ(detail(rows, "Free fraction"), "0.95");
  EXPECT_EQ(detail(rows, "Occupied fraction"), "0.00");
  EXPECT_EQ(detail(rows, "Hidden fraction"), "0.05");
  EXPECT_EQ(detail(rows, "Unknown fraction"), "0.00");
  EXPECT_EQ(detail(rows, "s range [m]"), "12.0 .. 13.0");
  EXPECT_EQ(detail(rows, "Distance [m]"), "34.3");
  EXPECT_EQ(detail(rows, "Occupying object"), "none");
  EXPECT_EQ(detail(rows, "Cause object"), "2");
  EXPECT_EQ(detail(rows, "Lane"), "merging, AOI(1)");
  for (const auto& r : rows) EXPECT_FALSE(r.description.empty()) << r.name;
}

TEST(LaneGridCells, StateNamesFollowTheMessageConstants) {
  EXPECT_EQ(rg::cellStateName(LaneGridCell::FREE), "Free");
  EXPECT_EQ(rg::cellStateName(LaneGridCell::OCCUPIED), "Occupied");
  EXPECT_EQ(rg::cellStateName(LaneGridCell::PROTECTED), "Protected");
  EXPECT_EQ(rg::cellStateName(LaneGridCell::SAFETY), "Safety");
  EXPECT_EQ(rg::cellStateName(LaneGridCell::HIDDEN), "Hidden");
  EXPECT_EQ(rg::cellStateName(LaneGridCell::UNKNOWN), "Unknown");
  EXPECT_EQ(rg::cellStateName(9), "state 9");
}
