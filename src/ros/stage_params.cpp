#include "interaction_lane_grid/ros/stage_params.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <xmlrpcpp/XmlRpcValue.h>

#include "interaction_lane_grid/core/common/errors.hpp"
#include "interaction_lane_grid/core/common/parse_number.hpp"
#include "interaction_lane_grid/core/map/local_map.hpp"
#include "interaction_lane_grid/core/perception/lidar_spec.hpp"
#include "interaction_lane_grid/ros/ego_footprint.hpp"

namespace interaction_lane_grid {
namespace ros_glue {

// ---------------------------------------------------------------- ParamSource (params.hpp)

using XmlRpc::XmlRpcValue;

bool ParamSource::find(const std::string& name, XmlRpcValue& out) const {
  // "aoi/horizon": member horizon of struct aoi. tree_ is only read (XmlRpcValue has no const member access).
  XmlRpcValue node = tree_;
  std::size_t a = 0;
  while (a <= name.size()) {
    const std::size_t b = std::min(name.find('/', a), name.size());
    const std::string key = name.substr(a, b - a);
    if (!key.empty()) {
      if (node.getType() != XmlRpcValue::TypeStruct || !node.hasMember(key)) return false;
      XmlRpcValue next = node[key];
      node = next;
    }
    a = b + 1;
  }
  out = node;
  return true;
}

bool ParamSource::fromXmlRpc(XmlRpcValue& x, XmlRpcValue& v) {
  v = x;
  return true;
}

bool ParamSource::fromXmlRpc(XmlRpcValue& x, double& v) {
  if (x.getType() == XmlRpcValue::TypeDouble) {
    v = static_cast<double>(x);
  } else if (x.getType() == XmlRpcValue::TypeInt) {
    v = static_cast<int>(x);
  } else {
    return false;
  }
  return true;
}

bool ParamSource::fromXmlRpc(XmlRpcValue& x, float& v) {
  double d = 0.0;
  if (!fromXmlRpc(x, d)) return false;
  v = static_cast<float>(d);
  return true;
}

bool ParamSource::fromXmlRpc(XmlRpcValue& x, int& v) {
  if (x.getType() == XmlRpcValue::TypeInt) {
    v = static_cast<int>(x);
  } else if (x.getType() == XmlRpcValue::TypeDouble) {
    const double d = static_cast<double>(x);
    v = static_cast<int>(std::fmod(d, 1.0) < 0.5 ? std::floor(d) : std::ceil(d));
  } else {
    return false;
  }
  return true;
}

bool ParamSource::fromXmlRpc(XmlRpcValue& x, bool& v) {
  if (x.getType() != XmlRpcValue::TypeBoolean) return false;
  v = static_cast<bool>(x);
  return true;
}

bool ParamSource::fromXmlRpc(XmlRpcValue& x, std::string& v) {
  if (x.getType() != XmlRpcValue::TypeString) return false;
  v = static_cast<std::string>(x);
  return true;
}

// ---------------------------------------------------------------- the loaders

GroundSegmentationNodeletParams loadGroundSegmentationParams(const ParamSource& pnh) {
  GroundSegmentationNodeletParams p;
  core::GroundStageParams& s = p.stage;
  p.base_frame = param(pnh, "base_frame", p.base_frame);
  requireNonEmpty(pnh, "base_frame", p.base_frame);
  s.use_tf = param(pnh, "use_tf", s.use_tf);
  p.tf_timeout_s = param(pnh, "tf_timeout", p.tf_timeout_s);
  requireInRange(pnh, "tf_timeout", p.tf_timeout_s, 0.0, 1.0);
  p.publish_labelled = param(pnh, "publish_labelled", p.publish_labelled);
  p.expected_rate_hz = param(pnh, "expected_rate", p.expected_rate_hz);
  p.max_stamp_skew_s = loadMaxStampSkew(pnh);
  s.deskew = param(pnh, "deskew", s.deskew);
  p.fixed_frame = param(pnh, "fixed_frame", p.fixed_frame);
  requireNonEmpty(pnh, "fixed_frame", p.fixed_frame);
  s.deskew_pose_step_s = param(pnh, "deskew_pose_step", s.deskew_pose_step_s);
  requireInRange(pnh, "deskew_pose_step", s.deskew_pose_step_s, 0.001, 0.1);
  s.deskew_core.max_time_span_s = param(pnh, "deskew_max_time_span", s.deskew_core.max_time_span_s);
  requireInRange(pnh, "deskew_max_time_span", s.deskew_core.max_time_span_s, 0.01, 2.0);
  s.deskew_core.time_step_s = param(pnh, "deskew_time_step", s.deskew_core.time_step_s);
  requireInRange(pnh, "deskew_time_step", s.deskew_core.time_step_s, 1e-5, 0.01);
  core::GroundSegmentationParams& c = s.core;
  c.sensor_x_m = param(pnh, "mount/x", c.sensor_x_m);
  c.sensor_y_m = param(pnh, "mount/y", c.sensor_y_m);
  c.sensor_height_m = param(pnh, "mount/height", c.sensor_height_m);
  c.sensor_roll_rad = param(pnh, "mount/roll", c.sensor_roll_rad);
  c.sensor_pitch_rad = param(pnh, "mount/pitch", c.sensor_pitch_rad);
  c.sensor_yaw_rad = param(pnh, "mount/yaw", c.sensor_yaw_rad);
  c.min_range_m = param(pnh, "min_range", c.min_range_m);
  c.max_range_m = param(pnh, "max_range", c.max_range_m);
  c.sectors = param(pnh, "sectors", c.sectors);
  c.ground_threshold_m = param(pnh, "ground_threshold", c.ground_threshold_m);
  c.max_slope = param(pnh, "max_slope", c.max_slope);
  c.pillar_step_m = param(pnh, "pillar_step", c.pillar_step_m);
  validateCore(pnh, c);
  return p;
}

namespace {

/// The field of view's beam table [rad]: ~beam_elevations_deg if set, else the table of ~sensor_model.
std::vector<double> loadBeamTable(const ParamSource& pnh) {
  const std::string model = param(pnh, "sensor_model", std::string("vlp32c"));
  const std::vector<double> deg = param(pnh, "beam_elevations_deg", std::vector<double>{});
  if (!deg.empty()) {
    std::vector<double> rad;
    for (std::size_t i = 0; i < deg.size(); ++i) {
      if (!(std::isfinite(deg[i]) && std::fabs(deg[i]) < 90.0)) {
        throw ParamError("parameter " + pnh.resolveName("beam_elevations_deg") + "[" + std::to_string(i) +
                         "] = " + std::to_string(deg[i]) + " must be finite in (-90, 90) deg");
      }
      rad.push_back(deg[i] * M_PI / 180.0);
    }
    return rad;
  }
  if (model == "vlp32c") return core::LidarSpec::vlp32c().elevations_rad;
  if (model == "vlp16") return core::LidarSpec::vlp16().elevations_rad;
  if (model == "hdl64e") return core::LidarSpec::hdl64e().elevations_rad;
  throw ParamError("parameter " + pnh.resolveName("sensor_model") + " = '" + model +
                   "' must be vlp32c, vlp16 or hdl64e (or set beam_elevations_deg)");
}

}  // namespace

FreeSpaceNodeletParams loadFreeSpaceParams(const ParamSource& pnh) {
  FreeSpaceNodeletParams p;
  p.fixed_frame = param(pnh, "fixed_frame", p.fixed_frame);
  requireNonEmpty(pnh, "fixed_frame", p.fixed_frame);
  p.tf_timeout_s = param(pnh, "tf_timeout", p.tf_timeout_s);
  requireInRange(pnh, "tf_timeout", p.tf_timeout_s, 0.0, 1.0);
  p.max_stamp_skew_s = loadMaxStampSkew(pnh);
  p.expected_rate_hz = param(pnh, "expected_rate", p.expected_rate_hz);
  core::FreeSpaceParams& c = p.stage.core;
  c.window_size_x_m = param(pnh, "window_size_x", c.window_size_x_m);
  c.window_size_y_m = param(pnh, "window_size_y", c.window_size_y_m);
  c.resolution_m = param(pnh, "resolution", c.resolution_m);
  const double step_deg = param(pnh, "azimuth_step_deg", c.azimuth_step_rad * 180.0 / M_PI);
  c.azimuth_step_rad = step_deg * M_PI / 180.0;
  c.min_obstacle_height_m = param(pnh, "min_obstacle_height", c.min_obstacle_height_m);
  c.max_obstacle_height_m = param(pnh, "max_obstacle_height", c.max_obstacle_height_m);
  c.fallback_sensor_height_m = param(pnh, "sensor_height", c.fallback_sensor_height_m);
  c.min_range_m = param(pnh, "min_range", c.min_range_m);
  c.max_range_m = param(pnh, "max_range", c.max_range_m);
  c.beam_elevations_rad = loadBeamTable(pnh);
  c.min_road_user_height_m = param(pnh, "min_road_user_height", c.min_road_user_height_m);
  requireInRange(pnh, "min_road_user_height", c.min_road_user_height_m, 0.0, 10.0);
  std::vector<double> blind = param(pnh, "blind_sectors_deg", std::vector<double>{});
  if (blind.size() % 2 != 0) {
    throw ParamError("parameter " + pnh.resolveName("blind_sectors_deg") +
                     " needs pairs [start, end, start, end, ...] in degrees");
  }
  for (std::size_t i = 0; i + 1 < blind.size(); i += 2) {
    c.blind_sectors.push_back({blind[i] * M_PI / 180.0, blind[i + 1] * M_PI / 180.0});
  }
  c.speckle_kernel_cells = param(pnh, "speckle_kernel", c.speckle_kernel_cells);
  c.temporal_fusion = param(pnh, "temporal_fusion", c.temporal_fusion);
  c.fusion_decay_time_s = param(pnh, "fusion_decay_time", c.fusion_decay_time_s);
  validateCore(pnh, c);
  p.stage.fov_follows_sweep = param(pnh, "fov_follows_sweep", p.stage.fov_follows_sweep);
  p.stage.sweep_pose_step_s = param(pnh, "sweep_pose_step", p.stage.sweep_pose_step_s);
  requireInRange(pnh, "sweep_pose_step", p.stage.sweep_pose_step_s, 0.001, 0.1);
  return p;
}

ObjectsNodeletParams loadObjectsParams(const ParamSource& pnh) {
  ObjectsNodeletParams p;
  p.fixed_frame = param(pnh, "fixed_frame", p.fixed_frame);
  p.base_frame = param(pnh, "base_frame", p.base_frame);
  requireNonEmpty(pnh, "fixed_frame", p.fixed_frame);
  requireNonEmpty(pnh, "base_frame", p.base_frame);
  p.tf_timeout_s = param(pnh, "tf_timeout", p.tf_timeout_s);
  requireInRange(pnh, "tf_timeout", p.tf_timeout_s, 0.0, 1.0);
  p.max_stamp_skew_s = loadMaxStampSkew(pnh);
  core::ClusteringParams& c = p.stage.clustering;
  c.cell_size = param(pnh, "cell_size", c.cell_size);
  c.min_height = param(pnh, "min_height", c.min_height);
  c.max_height = param(pnh, "max_height", c.max_height);
  c.max_range = param(pnh, "max_range", c.max_range);
  c.max_length = param(pnh, "max_length", c.max_length);
  c.max_width = param(pnh, "max_width", c.max_width);
  loadEgoFootprint(pnh, c);
  // Pedestrians and cyclists beside a pole or one another (issue 17); validateCore() names a bad value.
  c.vru_split = param(pnh, "vru_split", c.vru_split);
  c.vru_split_max_extent = param(pnh, "vru_split_max_extent", c.vru_split_max_extent);
  c.vru_split_cell = param(pnh, "vru_split_cell", c.vru_split_cell);
  c.vru_split_cell_per_m = param(pnh, "vru_split_cell_per_m", c.vru_split_cell_per_m);
  c.vru_split_min_height = param(pnh, "vru_split_min_height", c.vru_split_min_height);
  core::TrackingParams& t = p.stage.tracking;
  t.birth_hits = static_cast<uint32_t>(param(pnh, "birth_hits", static_cast<int>(t.birth_hits)));
  t.max_misses = static_cast<uint32_t>(param(pnh, "max_misses", static_cast<int>(t.max_misses)));
  t.moving_speed = param(pnh, "moving_speed", t.moving_speed);
  t.stopped_speed = param(pnh, "stopped_speed", t.stopped_speed);
  t.max_gate_distance = param(pnh, "max_gate_distance", t.max_gate_distance);
  t.vru_moving_speed = param(pnh, "vru_moving_speed", t.vru_moving_speed);
  t.vru_stopped_speed = param(pnh, "vru_stopped_speed", t.vru_stopped_speed);
  t.max_pedestrian_speed = param(pnh, "max_pedestrian_speed", t.max_pedestrian_speed);
  t.vru_merge_distance = param(pnh, "vru_merge_distance", t.vru_merge_distance);
  // Priors of a vehicle's unseen part [m], and the view that shows an axis whole [deg in the parameter].
  auto prior = [&](const char* name, double& v, double hi) {
    v = param(pnh, name, v);
    requireInRange(pnh, name, v, 0.5, hi);
  };
  prior("car_length", t.car_length, 30.0);
  prior("car_width", t.car_width, 5.0);
  prior("truck_length", t.truck_length, 30.0);
  prior("truck_width", t.truck_width, 5.0);
  // A van's priors, and the seen sizes that make a tall track a van (issue 15).
  prior("van_length", t.van_length, 30.0);
  prior("van_width", t.van_width, 5.0);
  prior("van_max_width", t.van_max_width, 5.0);
  prior("van_max_length", t.van_max_length, 30.0);
  const double closing_deg = param(pnh, "closing_view_angle_deg", t.closing_view_angle * 180.0 / M_PI);
  requireInRange(pnh, "closing_view_angle_deg", closing_deg, 0.1, 45.0);
  t.closing_view_angle = closing_deg * M_PI / 180.0;
  // Cross-range noise of a measured centre: the LiDAR's azimuth step [deg in the parameter].
  const double azimuth_deg = param(pnh, "azimuth_sigma_deg", t.azimuth_sigma * 180.0 / M_PI);
  requireInRange(pnh, "azimuth_sigma_deg", azimuth_deg, 0.0, 5.0);
  t.azimuth_sigma = azimuth_deg * M_PI / 180.0;
  const double gap = param(pnh, "max_time_gap", static_cast<double>(t.max_time_gap_ns) * 1e-9);
  t.max_time_gap_ns = static_cast<int64_t>(gap * 1e9);
  // Road users' own motion during the sweep (docs/deskew.md).
  core::RoadUserMotionParams& m = p.stage.road_user_motion;
  m.enabled = param(pnh, "road_user_motion", m.enabled);
  m.box_margin_m = param(pnh, "road_user_motion_margin", m.box_margin_m);
  requireInRange(pnh, "road_user_motion_margin", m.box_margin_m, 0.0, 2.0);
  validateCore(pnh, c);
  validateCore(pnh, t);
  return p;
}

int64_t laneIdParam(const ParamSource& pnh, const std::string& name) {
  XmlRpc::XmlRpcValue v;
  if (!pnh.get(name, v)) return 0;
  const std::string full = pnh.resolveName(name);
  switch (v.getType()) {
    case XmlRpc::XmlRpcValue::TypeInt:
      return static_cast<int>(v);
    case XmlRpc::XmlRpcValue::TypeDouble: {
      const double d = static_cast<double>(v);
      if (std::isfinite(d) && d == std::floor(d) && std::abs(d) < 9007199254740992.0) return static_cast<int64_t>(d);
      throw ParamError("parameter " + full + " = " + std::to_string(d) +
                       " is not an exact lane id (give large ids as a string)");
    }
    case XmlRpc::XmlRpcValue::TypeString: {
      const std::string text = static_cast<std::string>(v);
      const auto id = core::parseInt64(text);
      if (!id) throw ParamError("parameter " + full + " = '" + text + "' is not a lane id (64-bit integer)");
      return *id;
    }
    default:
      throw ParamError("parameter " + full + " must be a lane id (integer or string)");
  }
}

LaneMapServerNodeletParams loadLaneMapServerParams(const ParamSource& pnh, bool require_map_path) {
  LaneMapServerNodeletParams p;
  core::RouteStageParams& s = p.stage;
  p.map_path = param<std::string>(pnh, "map_path", "");
  if (require_map_path) requireNonEmpty(pnh, "map_path", p.map_path);
  p.origin_lat_deg = param(pnh, "origin_lat", p.origin_lat_deg);
  p.origin_lon_deg = param(pnh, "origin_lon", p.origin_lon_deg);
  if (std::isfinite(p.origin_lat_deg) != std::isfinite(p.origin_lon_deg)) {
    throw ParamError("parameters " + pnh.resolveName("origin_lat") + " and " + pnh.resolveName("origin_lon") +
                     " must be given together");
  }
  if (std::isfinite(p.origin_lat_deg)) {
    requireInRange(pnh, "origin_lat", p.origin_lat_deg, -90.0, 90.0);
    requireInRange(pnh, "origin_lon", p.origin_lon_deg, -180.0, 180.0);
  }
  p.frame = param<std::string>(pnh, "frame", p.frame);
  if (p.frame != "local" && p.frame != "utm" && p.frame != "mgrs") {
    throw ParamError("parameter " + pnh.resolveName("frame") + " = '" + p.frame + "' must be local, utm or mgrs");
  }
  p.utm_zone = param(pnh, "utm_zone", p.utm_zone);
  if (p.utm_zone < 0 || p.utm_zone > 60) {
    throw ParamError("parameter " + pnh.resolveName("utm_zone") + " = " + std::to_string(p.utm_zone) +
                     " must be in [0, 60]");
  }
  p.projection = param<std::string>(pnh, "projection", p.projection);
  if (p.projection != "auto" && p.projection != "latlon" && p.projection != "local_xy") {
    throw ParamError("parameter " + pnh.resolveName("projection") + " = '" + p.projection +
                     "' must be auto, latlon or local_xy");
  }
  p.centerline_step_m = param(pnh, "centerline_step", p.centerline_step_m);
  requireInRange(pnh, "centerline_step", p.centerline_step_m, 0.05, 10.0);
  s.goal_lane = laneIdParam(pnh, "goal_lanelet");
  p.route_update_rate_hz = param(pnh, "route_update_rate", p.route_update_rate_hz);
  requireInRange(pnh, "route_update_rate", p.route_update_rate_hz, 0.1, 100.0);
  p.map_frame = param(pnh, "map_frame", p.map_frame);
  requireNonEmpty(pnh, "map_frame", p.map_frame);
  p.base_frame = param(pnh, "base_frame", p.base_frame);
  requireNonEmpty(pnh, "base_frame", p.base_frame);
  // Routing: the routes the follower plans and those a mission planner hands over on ~route.
  core::RoutingOptions& ro = s.follower.routing;
  ro.lane_change_penalty = param(pnh, "lane_change_penalty", ro.lane_change_penalty);
  requireNonNegative(pnh, "lane_change_penalty", ro.lane_change_penalty);
  // Lane change against traffic (overtaking) [m]; < 0: never.
  const double oncoming = param(pnh, "oncoming_lane_change_penalty", -1.0);
  requireInRange(pnh, "oncoming_lane_change_penalty", oncoming, -1.0, 1e9);
  if (oncoming >= 0.0) ro.oncoming_lane_change_penalty = oncoming;
  // Ego yaw vs lane direction when matching the ego to a lane [deg in the parameter].
  const double heading_deg = param(pnh, "max_heading_error_deg", 60.0);
  requireInRange(pnh, "max_heading_error_deg", heading_deg, 1.0, 180.0);
  s.follower.ego.max_heading_error = heading_deg * M_PI / 180.0;
  // The ego keeps its lane while within this of it [m].
  s.follower.ego.hysteresis = param(pnh, "ego_lane_hysteresis", 1.0);
  requireInRange(pnh, "ego_lane_hysteresis", s.follower.ego.hysteresis, 0.0, core::kMaxEgoLaneHysteresis);
  p.marker_lane_ids = param(pnh, "marker_lane_ids", p.marker_lane_ids);
  core::AoiParams& a = s.aoi;
  a.horizon = param(pnh, "aoi/horizon", a.horizon);
  a.behind = param(pnh, "aoi/behind", a.behind);
  a.horizon_time = param(pnh, "aoi/horizon_time", a.horizon_time);
  a.lane_change_rear = param(pnh, "aoi/lane_change_rear", a.lane_change_rear);
  const double upstream = param(pnh, "aoi/interaction_upstream", -1.0);
  if (upstream >= 0.0) a.interaction_upstream = upstream;
  a.secondary_upstream = param(pnh, "aoi/secondary_upstream", a.secondary_upstream);
  a.include_forbidden_lane_changes = param(pnh, "aoi/include_forbidden_lane_changes", a.include_forbidden_lane_changes);
  a.lane_change_neighbours_primary = param(pnh, "aoi/lane_change_neighbours_primary", a.lane_change_neighbours_primary);
  a.cell_length = param(pnh, "aoi/cell_length", a.cell_length);
  a.cell_growth = param(pnh, "aoi/cell_growth", a.cell_growth);
  // VRU lanes (issue 17): their own horizon (speeds over the ego's time to the conflict) and cell length.
  a.vru = param(pnh, "aoi/vru", a.vru);
  a.pedestrian_speed_mps = param(pnh, "aoi/pedestrian_speed_mps", a.pedestrian_speed_mps);
  a.jogger_speed_mps = param(pnh, "aoi/jogger_speed_mps", a.jogger_speed_mps);
  a.cyclist_speed_mps = param(pnh, "aoi/cyclist_speed_mps", a.cyclist_speed_mps);
  a.vru_min_ego_speed_mps = param(pnh, "aoi/vru_min_ego_speed_mps", a.vru_min_ego_speed_mps);
  a.vru_max_time_s = param(pnh, "aoi/vru_max_time_s", a.vru_max_time_s);
  a.vru_min_upstream_m = param(pnh, "aoi/vru_min_upstream_m", a.vru_min_upstream_m);
  a.vru_cell_length_m = param(pnh, "aoi/vru_cell_length_m", a.vru_cell_length_m);
  a.max_heading_error = s.follower.ego.max_heading_error;
  try {
    a.validate();
  } catch (const core::InvalidArgument& e) {
    throw ParamError(std::string("parameter ") + pnh.resolveName("aoi") + ": " + e.what());
  }
  p.aoi_cell_borders = param(pnh, "aoi/cell_borders", p.aoi_cell_borders);
  p.sync_topic = param(pnh, "sync_topic", p.sync_topic);
  // The map around the ego for the characterizer (lane_map_local); 0: not published.
  p.local_map_radius_m = param(pnh, "local_map_radius", p.local_map_radius_m);
  p.local_map_recentre_margin_m = param(pnh, "local_map_recentre_margin", p.local_map_recentre_margin_m);
  if (p.local_map_radius_m != 0.0) {
    try {
      core::LocalMapParams{p.local_map_radius_m, p.local_map_recentre_margin_m}.validate();
    } catch (const core::InvalidArgument& e) {
      throw ParamError("parameters " + pnh.resolveName("local_map_radius") + " / " +
                       pnh.resolveName("local_map_recentre_margin") + " (0 radius: off): " + e.what());
    }
  }
  return p;
}

core::LaneMapOptions mapOptions(const LaneMapServerNodeletParams& p) {
  core::LaneMapOptions opt;
  if (std::isfinite(p.origin_lat_deg)) opt.origin = core::GeoOrigin{p.origin_lat_deg, p.origin_lon_deg};
  opt.frame = p.frame == "utm"    ? core::MapFrame::Utm
              : p.frame == "mgrs" ? core::MapFrame::Mgrs
                                  : core::MapFrame::LocalTangent;
  opt.utm_zone = p.utm_zone;
  opt.projection = p.projection == "latlon"     ? core::Projection::LatLon
                   : p.projection == "local_xy" ? core::Projection::LocalXY
                                                : core::Projection::Auto;
  opt.centerline_step = p.centerline_step_m;
  return opt;
}

GridCharacterizerNodeletParams loadGridCharacterizerParams(const ParamSource& pnh) {
  GridCharacterizerNodeletParams p;
  core::CharacterizerStageParams& s = p.stage;
  s.input_tolerance_s = param(pnh, "input_tolerance", s.input_tolerance_s);
  requireInRange(pnh, "input_tolerance", s.input_tolerance_s, 0.0, 10.0);
  s.require_objects = param(pnh, "require_objects", s.require_objects);
  p.marker_alpha = param(pnh, "marker_alpha", p.marker_alpha);
  p.grid_timeout_s = param(pnh, "grid_timeout", p.grid_timeout_s);
  requireInRange(pnh, "grid_timeout", p.grid_timeout_s, 0.0, 60.0);
  requireInRange(pnh, "marker_alpha", p.marker_alpha, 0.0, 1.0);
  p.max_stamp_skew_s = loadMaxStampSkew(pnh);
  p.max_input_wait_s = param(pnh, "max_input_wait", p.max_input_wait_s);
  requireInRange(pnh, "max_input_wait", p.max_input_wait_s, 0.0, 1.0);
  p.wait_for_same_scan = param(pnh, "wait_for_same_scan", p.wait_for_same_scan);
  core::CharacterizerParams& c = s.core;
  c.occupied_threshold = static_cast<int8_t>(param(pnh, "occupied_threshold", int{c.occupied_threshold}));
  c.free_threshold = static_cast<int8_t>(param(pnh, "free_threshold", int{c.free_threshold}));
  c.occupied_min_grid_cells = param(pnh, "occupied_min_grid_cells", c.occupied_min_grid_cells);
  c.occupied_min_area = param(pnh, "occupied_min_area", c.occupied_min_area);  // [m^2], validate() checks it
  c.free_fraction = param(pnh, "free_fraction", c.free_fraction);
  c.deceleration = param(pnh, "deceleration", c.deceleration);
  const std::string moving_source = param(pnh, "moving_source", std::string("flag"));
  if (moving_source == "flag") {
    c.moving_source = core::MovingSource::Flag;
  } else if (moving_source == "speed") {
    c.moving_source = core::MovingSource::Speed;
  } else {
    throw ParamError("parameter " + pnh.resolveName("moving_source") + " = '" + moving_source +
                     "' must be 'flag' (TrackedObject.moving) or 'speed' (speed > moving_speed)");
  }
  c.moving_speed = param(pnh, "moving_speed", c.moving_speed);
  // Pedestrians' and two-wheelers' own Safety numbers (issue 17); CharacterizerParams::validate() names a bad one.
  c.pedestrian.deceleration = param(pnh, "pedestrian_deceleration", c.pedestrian.deceleration);
  c.pedestrian.moving_speed = param(pnh, "pedestrian_moving_speed", c.pedestrian.moving_speed);
  c.two_wheeler.deceleration = param(pnh, "two_wheeler_deceleration", c.two_wheeler.deceleration);
  c.two_wheeler.moving_speed = param(pnh, "two_wheeler_moving_speed", c.two_wheeler.moving_speed);
  c.pedestrian_max_speed = param(pnh, "pedestrian_max_speed", c.pedestrian_max_speed);
  c.lane_match_margin = param(pnh, "lane_match_margin", c.lane_match_margin);
  c.lane_match_heading = param(pnh, "lane_match_heading", c.lane_match_heading);
  c.protect_with_primary_stopped = param(pnh, "protect_with_primary_stopped", c.protect_with_primary_stopped);
  c.blocker_min_stationary_s = param(pnh, "blocker_min_stationary", c.blocker_min_stationary_s);
  c.min_passing_width = param(pnh, "min_passing_width", c.min_passing_width);
  c.blocker_min_overlap_area = param(pnh, "blocker_min_overlap_area", c.blocker_min_overlap_area);
  requireInRange(pnh, "blocker_min_stationary", c.blocker_min_stationary_s, 0.0, 60.0);
  requireInRange(pnh, "min_passing_width", c.min_passing_width, 0.1, 5.0);
  requireInRange(pnh, "blocker_min_overlap_area", c.blocker_min_overlap_area, 0.01, 20.0);
  // The blocker hold (issue 16); CharacterizerParams::validate() names a bad one too.
  c.blocker_max_acceleration_mps2 = param(pnh, "blocker_max_acceleration", c.blocker_max_acceleration_mps2);
  c.blocker_moving_lag_s = param(pnh, "blocker_moving_lag", c.blocker_moving_lag_s);
  c.blocker_start_delay_s = param(pnh, "blocker_start_delay", c.blocker_start_delay_s);
  c.blocker_box_margin_m = param(pnh, "blocker_box_margin", c.blocker_box_margin_m);
  requireInRange(pnh, "blocker_max_acceleration", c.blocker_max_acceleration_mps2, 0.01, 15.0);
  requireInRange(pnh, "blocker_moving_lag", c.blocker_moving_lag_s, 0.0, 3.0);
  requireInRange(pnh, "blocker_start_delay", c.blocker_start_delay_s, 0.0, 10.0);
  requireInRange(pnh, "blocker_box_margin", c.blocker_box_margin_m, 0.0, 2.0);
  c.occupied_from_objects = param(pnh, "occupied_from_objects", c.occupied_from_objects);
  c.seen_margin = param(pnh, "seen_margin", c.seen_margin);
  requireInRange(pnh, "seen_margin", c.seen_margin, 0.0, 2.0);
  c.default_speed_limit = param(pnh, "default_speed_limit", c.default_speed_limit);
  // Hidden space tracked over frames (issue 16).
  core::HiddenSpaceParams& h = c.hidden_space;
  c.track_hidden_space = param(pnh, "track_hidden_space", c.track_hidden_space);
  auto ranged = [&](const char* name, double& v, double lo, double hi) {
    v = param(pnh, name, v);
    requireInRange(pnh, name, v, lo, hi);
  };
  ranged("hidden_speed_factor", h.speed_factor, 1.0, 3.0);
  ranged("hidden_bin_length", h.bin_length_m, 0.05, 5.0);
  ranged("hidden_max_frame_gap", h.max_frame_gap_s, 0.01, 60.0);
  ranged("hidden_max_ego_jump", h.max_ego_jump_m, 0.1, 1000.0);
  ranged("hidden_scan_duration", h.scan_duration_s, 0.0, 1.0);
  ranged("hidden_free_margin", h.free_margin_m, 0.0, 10.0);
  ranged("hidden_pedestrian_speed", h.pedestrian_speed_mps, 0.01, 15.0);  // issue 17: VRU lanes' own worst case
  ranged("hidden_cyclist_speed", h.cyclist_speed_mps, 0.01, 25.0);
  ranged("hidden_probe_length", h.probe_length_m, 0.0, 500.0);
  // Tracked road users' earliest arrival and the go / no-go per conflict (issue 16).
  core::ArrivalParams& arrival = c.arrival;
  ranged("arrival_max_acceleration", arrival.max_acceleration_mps2, 0.1, 15.0);
  ranged("arrival_position_margin", arrival.position_margin_m, 0.0, 10.0);
  ranged("arrival_ego_acceleration", arrival.ego_acceleration_mps2, 0.1, 5.0);
  ranged("arrival_ego_max_speed", arrival.ego_max_speed_mps, 0.5, 40.0);
  ranged("arrival_ego_rear_overhang", arrival.ego_rear_overhang_m, 0.0, 20.0);
  ranged("arrival_conflict_half_length", arrival.conflict_half_length_m, 0.0, 50.0);
  ranged("arrival_min_margin", arrival.min_margin_s, 0.0, 10.0);
  validateCore(pnh, c);
  return p;
}

}  // namespace ros_glue
}  // namespace interaction_lane_grid
