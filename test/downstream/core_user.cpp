// Uses the core and the ROS glue through the exported libraries: a map from XML (pugixml, GeographicLib), its lane
// graph (GEOS), an AOI, and the map as a message.
#include <cstdio>

#include "interaction_lane_grid/core/aoi/area_of_interest.hpp"
#include "interaction_lane_grid/core/case_study/case_study_maps.hpp"
#include "interaction_lane_grid/core/map/lane_map.hpp"
#include "interaction_lane_grid/core/map/routing.hpp"
#include "interaction_lane_grid/ros/lane_map_conversions.hpp"

namespace core = interaction_lane_grid::core;

int main() {
  const core::CaseStudy which = core::CaseStudy::TIntersection;
  const core::LaneMap map = core::loadLaneMapFromString(core::caseStudyMapXml(which), {}, "downstream");
  const core::CaseStudyDemo demo = core::caseStudyDemo(which);
  const auto route = core::planRoute(map, demo.start_lanelet_id, demo.goal_lanelet_id);
  if (!route) return 2;
  const core::AreaOfInterest aoi =
      core::computeAreaOfInterest(map, *route, core::Point2(demo.x, demo.y), demo.yaw, 8.0);
  interaction_lane_grid::LaneMap msg;
  interaction_lane_grid::ros_glue::toMsg(map, msg);
  std::printf("downstream: %zu lanes, %zu message lanes, %zu AOI cells\n", map.size(), msg.lanes.size(),
              aoi.cellCount());
  return aoi.cellCount() > 0 && msg.lanes.size() == map.size() ? 0 : 3;
}
