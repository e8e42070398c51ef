#pragma once

// core::LaneGridResult -> LaneGrid.msg and the paper's coloured cell markers.

#include <string>

#include <std_msgs/ColorRGBA.h>
#include <visualization_msgs/MarkerArray.h>

#include "interaction_lane_grid/AoiLane.h"
#include "interaction_lane_grid/LaneGrid.h"
#include "interaction_lane_grid/core/aoi/area_of_interest.hpp"
#include "interaction_lane_grid/core/grid/lane_grid.hpp"

namespace interaction_lane_grid {
namespace ros_glue {

/// Lanes, cells (with the AOI's polygons) and summaries; header, status and ages are left to the caller.
void toMsg(const core::LaneGridResult& grid, const core::AreaOfInterest& aoi, LaneGrid& msg);

/// The go / no-go line of a lane (issue 16), e.g. "lane 1012: earliest arrival at the conflict 4.1 s, ego clears it
/// in 3.2 s: go, margin 0.9 s"; empty when the lane's conflict was not evaluated.
std::string conflictSummary(const LaneGridLane& lane);

/// The paper's palette: Free green, Occupied brown, Protected purple, Safety orange, Hidden red, Unknown black.
std_msgs::ColorRGBA stateColour(uint8_t state, float alpha);

/// Filled cells coloured by state, plus the per-lane summary as text at the interaction point.
visualization_msgs::MarkerArray laneGridMarkers(const LaneGrid& grid, float alpha);

}  // namespace ros_glue
}  // namespace interaction_lane_grid
