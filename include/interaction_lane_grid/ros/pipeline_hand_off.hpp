#pragma once

// The hand-over between the pipeline's stages as the nodelets do it: through their messages. offline_lane_grid runs
// core::Pipeline with it, so that its LaneGrids are the nodelets' bit for bit (the messages' float32 fields round
// the field of view's and the AOI cells' vertices, the grid's resolution, lane widths, object speeds).

#include <geometry_msgs/TransformStamped.h>

#include "interaction_lane_grid/core/pipeline/pipeline.hpp"

namespace interaction_lane_grid {
namespace ros_glue {

/// core::HandOff through the messages and conversions the nodelets use (lane_map, area_of_interest, objects,
/// field_of_view, occupancy_grid), each converted to the message and back.
class MessageHandOff : public core::HandOff {
 public:
  std::shared_ptr<const core::LaneMap> map(const std::shared_ptr<const core::LaneMap>& m) const override;
  core::AreaOfInterest areaOfInterest(const core::AreaOfInterest& aoi) const override;
  std::vector<core::TrackedObject> objects(const std::vector<core::TrackedObject>& o) const override;
  core::Ring2 ring(const core::Ring2& r) const override;
  double resolution(double r) const override;
};

/// The ego's position [m] and heading [rad] from the fixed frame -> base frame transform, as the lane-map server
/// takes them (tf2::getYaw of the quaternion).
void egoPose(const geometry_msgs::TransformStamped& base_in_fixed, core::Point2& xy, double& yaw);

}  // namespace ros_glue
}  // namespace interaction_lane_grid
