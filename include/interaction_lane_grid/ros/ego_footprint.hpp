#pragma once

// The ego body filter's footprint from ROS parameters (Objects nodelet): the car's own mirrors and roof rack are
// dropped before clustering. Defaults: the Renault ZOE (core::ClusteringParams).

#include "interaction_lane_grid/ros/params.hpp"

#include "interaction_lane_grid/core/perception/clustering.hpp"

namespace interaction_lane_grid {
namespace ros_glue {

/// Loads `ego_min_x`, `ego_max_x` [m, along base_frame x] and `ego_half_width` [m, |y| in base_frame] into @p c
/// (absent: keeps @p c's values) and checks them: each in [-kMaxEgoReach, kMaxEgoReach] (half width in
/// [0, kMaxEgoHalfWidth]), ego_min_x <= ego_max_x. A footprint that does not contain base_frame's origin is allowed
/// (a base_link off the body is odd but legal).
/// @throws ParamError naming the parameter, its value and the rule.
void loadEgoFootprint(const ParamSource& pnh, core::ClusteringParams& c);

constexpr double kMaxEgoReach = 30.0;     ///< |ego_min_x|, |ego_max_x| bound [m]: a truck with a trailer fits
constexpr double kMaxEgoHalfWidth = 3.0;  ///< ego_half_width bound [m]: wider drops a neighbouring lane's cars

}  // namespace ros_glue
}  // namespace interaction_lane_grid
