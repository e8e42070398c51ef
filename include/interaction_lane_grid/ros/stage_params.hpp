#pragma once

// Every nodelet's parameters: its stage's (core::*StageParams, core/pipeline/stages.hpp) and its ROS-only ones
// (frames, tf timeouts, rates, markers). One loader per nodelet, reading a ParamSource: the nodelet's private
// namespace, or the same names from a parameter file (offline_lane_grid --params), so that both run with the same
// settings. Each loader checks ranges and names the wrong parameter (ParamError). README documents every name.

#include <cstdint>
#include <limits>
#include <string>

#include "interaction_lane_grid/core/map/lane_map.hpp"
#include "interaction_lane_grid/core/pipeline/stages.hpp"
#include "interaction_lane_grid/ros/message_checks.hpp"
#include "interaction_lane_grid/ros/params.hpp"

namespace interaction_lane_grid {
namespace ros_glue {

/// GroundSegmentation nodelet (config/ground_segmentation.yaml).
struct GroundSegmentationNodeletParams {
  std::string base_frame = "base_link";
  double tf_timeout_s = 0.05;      // wait for the cloud's transform [s]
  bool publish_labelled = false;   // also ~points_labelled (fields + uint8 label: 0 invalid, 1 ground, 2 other)
  double expected_rate_hz = 10.0;  // for diagnostics
  double max_stamp_skew_s = kDefaultMaxStampSkewS;  // clouds stamped further from the clock: dropped [s]
  std::string fixed_frame = "map";                  // odom or map: the frame the sensor's motion is taken in
  core::GroundStageParams stage;                    // use_tf, deskew, the segmenter's parameters
};
GroundSegmentationNodeletParams loadGroundSegmentationParams(const ParamSource& pnh);

/// FreeSpace nodelet (config/free_space.yaml).
struct FreeSpaceNodeletParams {
  std::string fixed_frame = "map";
  double tf_timeout_s = 0.05;
  double expected_rate_hz = 10.0;
  double max_stamp_skew_s = kDefaultMaxStampSkewS;  // clouds stamped further from the clock: dropped [s]
  core::FreeSpaceStageParams stage;
};
FreeSpaceNodeletParams loadFreeSpaceParams(const ParamSource& pnh);

/// Objects nodelet (config/objects.yaml).
struct ObjectsNodeletParams {
  std::string fixed_frame = "map";
  std::string base_frame = "base_link";
  double tf_timeout_s = 0.05;
  double expected_rate_hz = 10.0;
  double max_stamp_skew_s = kDefaultMaxStampSkewS;  // clouds stamped further from the clock: dropped [s]
  core::ObjectsStageParams stage;                   // clustering, tracking
};
ObjectsNodeletParams loadObjectsParams(const ParamSource& pnh);

/// LaneMapServer nodelet (config/lane_map_server.yaml).
struct LaneMapServerNodeletParams {
  std::string map_path;                                              // file path or builtin:NAME
  double origin_lat_deg = std::numeric_limits<double>::quiet_NaN();  // NaN: the map's default origin
  double origin_lon_deg = std::numeric_limits<double>::quiet_NaN();
  std::string projection = "auto";  // auto | latlon | local_xy
  std::string frame = "local";      // local | utm | mgrs: metric frame of lat/lon maps
  int utm_zone = 0;                 // 1..60; 0: the origin's zone
  double centerline_step_m = 0.5;
  double route_update_rate_hz = 10.0;
  std::string map_frame = "map";
  std::string base_frame = "base_link";
  bool marker_lane_ids = false;
  bool aoi_cell_borders = true;  // draw cell borders in the AOI markers
  std::string sync_topic;        // non-empty: the AOI is computed at the stamp of each cloud on this topic
  // lane_map_local (issue 20): the map around the ego, re-cut when the AOI nears its edge; radius 0: not published.
  double local_map_radius_m = 1000.0;
  double local_map_recentre_margin_m = 200.0;
  // goal_lanelet (0: none until ~goal or ~route), lane_change_penalty, oncoming_lane_change_penalty,
  // max_heading_error_deg, ego_lane_hysteresis, aoi/*: the route stage's.
  core::RouteStageParams stage;
};
/// @p require_map_path false: map_path may be empty (offline_lane_grid takes --map).
LaneMapServerNodeletParams loadLaneMapServerParams(const ParamSource& pnh, bool require_map_path = true);
/// How to load the map (origin, projection, frame, centerline step).
core::LaneMapOptions mapOptions(const LaneMapServerNodeletParams& p);
/// A lane id parameter: 64-bit (real maps use 19-digit ids) while XmlRpc ints are 32-bit, so it may also be given
/// as a string ("8230290393821926464") or an integral double below 2^53. 0 when absent.
int64_t laneIdParam(const ParamSource& pnh, const std::string& name);

/// GridCharacterizer nodelet (config/grid_characterizer.yaml).
struct GridCharacterizerNodeletParams {
  double marker_alpha = 0.8;
  // Without grids for this long, a LaneGrid with status NO_OUTPUT says the grid is missing [s] (0: off).
  double grid_timeout_s = 0.3;
  double max_stamp_skew_s = kDefaultMaxStampSkewS;  // inputs stamped further from the clock are dropped
  // A grid waits up to this long (wall time) for the objects and field of view of its own scan [s] (0: no wait).
  double max_input_wait_s = 0.15;
  // Wait for equal stamps at all: true when objects and field of view come from this stack's nodelets on the same
  // cloud; false for a detector at its own rate (its nearest objects are then predicted to the grid's stamp).
  bool wait_for_same_scan = true;
  core::CharacterizerStageParams stage;  // input_tolerance, require_objects, the characterizer's parameters
};
GridCharacterizerNodeletParams loadGridCharacterizerParams(const ParamSource& pnh);

}  // namespace ros_glue
}  // namespace interaction_lane_grid
