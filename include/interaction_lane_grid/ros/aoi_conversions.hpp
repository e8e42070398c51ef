#pragma once

// core::AreaOfInterest -> AreaOfInterest.msg and its RViz markers.

#include <string>
#include <vector>

#include <geometry_msgs/Point32.h>
#include <std_msgs/Header.h>
#include <visualization_msgs/MarkerArray.h>

#include "interaction_lane_grid/AreaOfInterest.h"
#include "interaction_lane_grid/core/aoi/area_of_interest.hpp"
#include "interaction_lane_grid/core/map/lane_map.hpp"

namespace interaction_lane_grid {
namespace ros_glue {

void toMsg(const core::AreaOfInterest& aoi, AreaOfInterest& msg);
/// A cell's ring as message points (z = 0), as AoiCell and LaneGridCell carry it.
std::vector<geometry_msgs::Point32> toPoint32(const core::Ring2& ring);
/// The core AOI back from a message (what the characterizer needs: lanes, interactions, cells).
core::AreaOfInterest fromMsg(const AreaOfInterest& msg);

/// Lanes filled by interaction type (keeping blue, changing cyan, merging red, crossing orange; secondary order
/// paler), optional cell borders, and the interaction points.
visualization_msgs::MarkerArray aoiMarkers(const core::LaneMap& map, const core::AreaOfInterest& aoi,
                                           const std_msgs::Header& header, bool cell_borders);

/// Colour of an interaction type and order (shared with the lane-grid markers and the RViz plugins).
std_msgs::ColorRGBA interactionColour(core::InteractionType type, int order, float alpha);

}  // namespace ros_glue
}  // namespace interaction_lane_grid
