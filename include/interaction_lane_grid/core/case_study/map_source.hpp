#pragma once

#include <string>

#include "interaction_lane_grid/core/map/lane_map.hpp"

namespace interaction_lane_grid {
namespace core {

/// Loads a map from a file path or from `builtin:NAME`, one of the generated case-study maps
/// (`builtin:t_intersection`, `builtin:overtaking`, `builtin:roundabout`).
/// @throws MapLoadError for an unknown builtin name and whatever loadLaneMap throws.
LaneMap loadMapSource(const std::string& source, const LaneMapOptions& options = {});

}  // namespace core
}  // namespace interaction_lane_grid
