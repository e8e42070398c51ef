#pragma once

// core::TrackedObject <-> TrackedObject.msg, and RViz markers of objects.

#include <string>
#include <vector>

#include <visualization_msgs/MarkerArray.h>

#include "interaction_lane_grid/TrackedObjectArray.h"
#include "interaction_lane_grid/core/perception/objects.hpp"

namespace interaction_lane_grid {
namespace ros_glue {

void toMsg(const core::TrackedObject& o, TrackedObject& msg);
/// Reads a message from any detector; fields it lacks keep defaults (speed from velocity when 0).
core::TrackedObject fromMsg(const TrackedObject& msg);
std::vector<core::TrackedObject> fromMsg(const TrackedObjectArray& msg);

/// Boxes coloured by class, velocity arrows and id labels; stale markers of vanished ids are deleted.
visualization_msgs::MarkerArray objectMarkers(const TrackedObjectArray& objects);

}  // namespace ros_glue
}  // namespace interaction_lane_grid
