#include "interaction_lane_grid/ros/ego_footprint.hpp"

#include <string>

#include "interaction_lane_grid/ros/params.hpp"

namespace interaction_lane_grid {
namespace ros_glue {

void loadEgoFootprint(const ParamSource& pnh, core::ClusteringParams& c) {
  c.ego_min_x = param(pnh, "ego_min_x", c.ego_min_x);
  c.ego_max_x = param(pnh, "ego_max_x", c.ego_max_x);
  c.ego_half_width = param(pnh, "ego_half_width", c.ego_half_width);
  requireInRange(pnh, "ego_min_x", c.ego_min_x, -kMaxEgoReach, kMaxEgoReach);
  requireInRange(pnh, "ego_max_x", c.ego_max_x, -kMaxEgoReach, kMaxEgoReach);
  requireInRange(pnh, "ego_half_width", c.ego_half_width, 0.0, kMaxEgoHalfWidth);
  if (!(c.ego_max_x >= c.ego_min_x)) {
    throw ParamError("parameter " + pnh.resolveName("ego_max_x") + " = " + std::to_string(c.ego_max_x) +
                     " must be >= " + pnh.resolveName("ego_min_x") + " = " + std::to_string(c.ego_min_x));
  }
}

}  // namespace ros_glue
}  // namespace interaction_lane_grid
