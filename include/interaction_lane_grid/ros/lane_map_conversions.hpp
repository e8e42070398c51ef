#pragma once

// Core lane map / route -> ROS messages and RViz markers.

#include <string>

#include <nav_msgs/Path.h>
#include <visualization_msgs/MarkerArray.h>

#include "interaction_lane_grid/IntendedPath.h"
#include "interaction_lane_grid/LaneMap.h"
#include "interaction_lane_grid/core/map/lane_map.hpp"
#include "interaction_lane_grid/core/map/routing.hpp"

namespace interaction_lane_grid {
namespace ros_glue {

/// Full LaneMap message (status from the load report).
void toMsg(const core::LaneMap& map, LaneMap& msg);

/// The core map back from a message: each lane rebuilt from its bounds at the lane's centerline_step (the bound
/// pairing that slices cells is not in the message) and checked against the centerline the message carries;
/// relations as received.
/// @throws core::Error when a lane's bounds are unusable or its rebuilt centerline is not the message's (1 mm).
core::LaneMap fromMsg(const LaneMap& msg);

/// IntendedPath fields of a route (status and header are left to the caller).
void toMsg(const core::Route& route, IntendedPath& msg);

/// The route's centerline from the ego station on, as a nav_msgs/Path (header copied from `header`).
void routeToPath(const core::LaneMap& map, const core::Route& route, const std_msgs::Header& header,
                 nav_msgs::Path& path);

/// Markers of the whole map: filled vehicle lanes, bounds, centerlines, optional lane-id labels.
visualization_msgs::MarkerArray mapMarkers(const core::LaneMap& map, const std::string& frame, bool lane_ids);

/// Filled polygon strip of a lane between two stations, appended to a TRIANGLE_LIST marker.
void appendLaneTriangles(const core::Lane& lane, double s0, double s1, visualization_msgs::Marker& marker);

}  // namespace ros_glue
}  // namespace interaction_lane_grid
