// Fuzz target: a Lanelet2 OSM map as bytes -> loader -> lane graph construction (successors, neighbours,
// conflicts), then the per-update queries that run on whatever graph the loader built: pose matching, routing and
// the area of interest. Input: the XML text itself (seeds: the shared maps, pieces of them, the built-in maps).

#include <cmath>
#include <string>

#include "interaction_lane_grid/core/aoi/area_of_interest.hpp"
#include "interaction_lane_grid/core/common/errors.hpp"
#include "interaction_lane_grid/core/map/lane_map.hpp"
#include "interaction_lane_grid/core/map/routing.hpp"
#include "map_checks.hpp"
#include "targets.hpp"

namespace ilg_fuzz {
namespace {

namespace core = interaction_lane_grid::core;

}  // namespace

int osmLoader(const uint8_t* data, std::size_t size) {
  const std::string xml(reinterpret_cast<const char*>(data), size);
  core::LaneMap map;
  try {
    map = core::loadLaneMapFromString(xml, {}, "<fuzz>");
  } catch (const core::Error&) {
    return 0;  // MapLoadError: documented for unusable maps
  }
  ++reach().maps_loaded;
  checkLaneMapInvariants(map);
  try {
    exerciseLaneGraph(map);
  } catch (const core::Error&) {
    return 0;
  }
  return 0;
}

}  // namespace ilg_fuzz

ILG_FUZZ_ENTRY(ilg_fuzz::osmLoader)
