#include "interaction_lane_grid/ros/pipeline_hand_off.hpp"

#include <tf2/utils.h>

#include "interaction_lane_grid/AreaOfInterest.h"
#include "interaction_lane_grid/LaneMap.h"
#include "interaction_lane_grid/TrackedObjectArray.h"
#include "interaction_lane_grid/ros/aoi_conversions.hpp"
#include "interaction_lane_grid/ros/lane_map_conversions.hpp"
#include "interaction_lane_grid/ros/object_conversions.hpp"

namespace interaction_lane_grid {
namespace ros_glue {

std::shared_ptr<const core::LaneMap> MessageHandOff::map(const std::shared_ptr<const core::LaneMap>& m) const {
  LaneMap msg;
  toMsg(*m, msg);
  return std::make_shared<const core::LaneMap>(fromMsg(msg));  // as GridCharacterizerNodelet::onMap
}

core::AreaOfInterest MessageHandOff::areaOfInterest(const core::AreaOfInterest& aoi) const {
  AreaOfInterest msg;
  toMsg(aoi, msg);
  return fromMsg(msg);
}

std::vector<core::TrackedObject> MessageHandOff::objects(const std::vector<core::TrackedObject>& o) const {
  TrackedObjectArray msg;
  for (const auto& x : o) {
    TrackedObject m;
    toMsg(x, m);
    msg.objects.push_back(m);
  }
  return fromMsg(msg);
}

core::Ring2 MessageHandOff::ring(const core::Ring2& r) const {
  // geometry_msgs/Point32, read back in the grid's frame (the same frame: the identity transform).
  core::Ring2 out;
  out.reserve(r.size());
  for (const auto& v : r) out.emplace_back(static_cast<float>(v.x()), static_cast<float>(v.y()));
  return out;
}

double MessageHandOff::resolution(double r) const { return static_cast<float>(r); }  // nav_msgs/MapMetaData

void egoPose(const geometry_msgs::TransformStamped& base_in_fixed, core::Point2& xy, double& yaw) {
  xy = core::Point2(base_in_fixed.transform.translation.x, base_in_fixed.transform.translation.y);
  yaw = tf2::getYaw(base_in_fixed.transform.rotation);
}

}  // namespace ros_glue
}  // namespace interaction_lane_grid
