// Lane-map server: loads the HD map once, publishes it latched, keeps the ego's intended path up to date from tf
// (strategic level of the paper, section III-A) and publishes the area of interest around it (tactical level,
// section III-B) at every update.

#include <cmath>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include <diagnostic_updater/diagnostic_updater.h>
#include <geometry_msgs/PoseStamped.h>
#include <nav_msgs/Path.h>
#include <nodelet/nodelet.h>
#include <ros/ros.h>
#include <sensor_msgs/PointCloud2.h>
#include <std_msgs/Int64MultiArray.h>
#include <tf2/utils.h>
#include <tf2_geometry_msgs/tf2_geometry_msgs.h>
#include <visualization_msgs/Marker.h>
#include <visualization_msgs/MarkerArray.h>
#include <boost/make_shared.hpp>
#include <pluginlib/class_list_macros.hpp>

#include "interaction_lane_grid/AreaOfInterest.h"
#include "interaction_lane_grid/IntendedPath.h"
#include "interaction_lane_grid/LaneMap.h"
#include "interaction_lane_grid/core/case_study/map_source.hpp"
#include "interaction_lane_grid/core/common/errors.hpp"
#include "interaction_lane_grid/core/map/local_map.hpp"
#include "interaction_lane_grid/core/pipeline/stages.hpp"
#include "interaction_lane_grid/ros/aoi_conversions.hpp"
#include "interaction_lane_grid/ros/lane_map_conversions.hpp"
#include "interaction_lane_grid/ros/message_checks.hpp"
#include "interaction_lane_grid/ros/nodelet_common.hpp"
#include "interaction_lane_grid/ros/pipeline_hand_off.hpp"
#include "interaction_lane_grid/ros/stage_params.hpp"
#include "interaction_lane_grid/ros/stage_timeline.hpp"

namespace interaction_lane_grid {

class LaneMapServerNodelet : public nodelet::Nodelet {
 public:
  // Map loading, frames, rates, markers (ROS side); the route stage's goal, routing, ego matching and AOI
  // (ros/stage_params.hpp).
  using Params = ros_glue::LaneMapServerNodeletParams;

 private:
  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    try {
      params_ = ros_glue::loadLaneMapServerParams(pnh);
      stage_ = std::make_unique<core::RouteStage>(params_.stage);  // the ranges were checked by the loader
      if (params_.local_map_radius_m > 0.0) {
        window_.emplace(core::LocalMapParams{params_.local_map_radius_m, params_.local_map_recentre_margin_m});
      }
    } catch (const std::exception& e) {  // ParamError; InvalidArgument from the stage's validate()
      NODELET_ERROR("lane_map_server not started: %s", e.what());
      return;
    }
    map_pub_ = nh.advertise<LaneMap>("lane_map", 1, true);
    if (window_) local_pub_ = nh.advertise<LaneMap>("lane_map_local", 1, true);
    markers_pub_ = nh.advertise<visualization_msgs::MarkerArray>("lane_map_markers", 1, true);
    path_pub_ = nh.advertise<IntendedPath>("intended_path", 5);
    nav_path_pub_ = nh.advertise<nav_msgs::Path>("intended_path_centerline", 1, true);
    aoi_pub_ = nh.advertise<AreaOfInterest>("area_of_interest", 5);
    aoi_markers_pub_ = nh.advertise<visualization_msgs::MarkerArray>("area_of_interest_markers", 1);
    ego_marker_pub_ = nh.advertise<visualization_msgs::Marker>("ego_marker", 1);

    common_ = std::make_unique<ros_glue::NodeletCommon>(nh, pnh, getName(), "lane_map_server");
    loadMap();

    common_->diagnostics().add("lane map", this, &LaneMapServerNodelet::diagnoseMap);
    common_->diagnostics().add("intended path", this, &LaneMapServerNodelet::diagnosePath);

    goal_sub_ = nh.subscribe("goal", 1, &LaneMapServerNodelet::onGoal, this);
    route_sub_ = nh.subscribe("route", 1, &LaneMapServerNodelet::onRoute, this);
    // In one manager the cloud arrives as a shared pointer: following the scans costs only the header read.
    if (!params_.sync_topic.empty()) {
      sync_sub_ = nh.subscribe(params_.sync_topic, 2, &LaneMapServerNodelet::onSync, this);
    }
    timer_ = nh.createTimer(ros::Duration(1.0 / params_.route_update_rate_hz), &LaneMapServerNodelet::onTimer, this);
  }

  void loadMap() {
    const core::LaneMapOptions opt = ros_glue::mapOptions(params_);
    auto msg = boost::make_shared<LaneMap>();
    msg->header.stamp = ros::Time::now();
    msg->header.frame_id = params_.map_frame;
    msg->load_id = static_cast<uint64_t>(ros::WallTime::now().toNSec());
    load_id_ = msg->load_id;
    if (window_) window_->reset();
    try {
      map_ = std::make_shared<const core::LaneMap>(core::loadMapSource(params_.map_path, opt));
      ros_glue::toMsg(*map_, *msg);
      const core::LoadReport& r = map_->report();
      NODELET_INFO("lane map %s: %s; origin lat %.6f lon %.6f (%s); %zu error(s), %zu warning(s)",
                   params_.map_path.c_str(), msg->status_message.c_str(), r.origin.lat, r.origin.lon,
                   r.origin_source.c_str(), r.count(core::LoadIssue::Severity::Error),
                   r.count(core::LoadIssue::Severity::Warning));
      for (const std::string& i : msg->issues) NODELET_WARN("map %s: %s", params_.map_path.c_str(), i.c_str());
      if (map_->empty()) {
        map_error_ = "the map " + params_.map_path + " contains no usable lane";
        NODELET_ERROR("%s", map_error_.c_str());
      }
      markers_pub_.publish(boost::make_shared<visualization_msgs::MarkerArray>(
          ros_glue::mapMarkers(*map_, params_.map_frame, params_.marker_lane_ids)));
    } catch (const core::Error& e) {
      // An unusable map leaves the server running and saying why.
      map_.reset();
      map_error_ = e.what();
      msg->status = LaneMap::FAILED;
      msg->status_message = map_error_;
      msg->source = params_.map_path;
      NODELET_ERROR("cannot load the lane map: %s", e.what());
    }
    map_pub_.publish(msg);
  }

  void onGoal(const geometry_msgs::PoseStamped::ConstPtr& goal) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!map_ || map_->empty()) {
      NODELET_WARN_THROTTLE(5.0, "goal ignored: no lane map (%s)", map_error_.c_str());
      return;
    }
    geometry_msgs::PoseStamped g;
    try {
      g = goal->header.frame_id.empty() || goal->header.frame_id == params_.map_frame
              ? *goal
              : common_->tf().transform(*goal, params_.map_frame, ros::Duration(0.2));
    } catch (const std::runtime_error& e) {  // tf2's exceptions, and ros::Time's on an out-of-range stamp
      NODELET_WARN_THROTTLE(2.0, "goal ignored: cannot transform it from '%s' to '%s': %s",
                            goal->header.frame_id.c_str(), params_.map_frame.c_str(), e.what());
      return;
    }
    const core::Point2 p(g.pose.position.x, g.pose.position.y);
    if (!p.allFinite()) {
      NODELET_WARN_THROTTLE(2.0, "goal ignored: its position is not finite");
      return;
    }
    auto m = map_->matchPose(p, tf2::getYaw(g.pose.orientation), M_PI / 2);
    if (!m) {
      const auto lanes = map_->lanesContaining(p);
      if (lanes.empty()) {
        NODELET_WARN("goal (%.1f, %.1f) is on no vehicle lane; ignored", p.x(), p.y());
        return;
      }
      m = core::LaneMap::Match{lanes.front(), 0.0, 0.0, 0.0};
    }
    stage_->setGoal(m->lane);
    NODELET_INFO("new goal: lane %lld", static_cast<long long>(m->lane));
  }

  // A route from a mission planner: lane ids in driving order, checked for connectivity. A broken route is refused
  // with the break named; the current goal and route stay.
  void onRoute(const std_msgs::Int64MultiArray::ConstPtr& msg) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!map_ || map_->empty()) {
      NODELET_WARN_THROTTLE(2.0, "route ignored: no lane map loaded");
      return;
    }
    const std::vector<core::LaneId> lanes(msg->data.begin(), msg->data.end());
    core::RouteFailure why;
    auto route = stage_->routeFromLanes(*map_, lanes, &why);
    if (!route) {
      NODELET_ERROR_THROTTLE(1.0, "route on %s refused: %s", route_sub_.getTopic().c_str(), why.reason.c_str());
      return;
    }
    const std::size_t n = route->steps.size();
    // The ego may be anywhere along it: the next update drops the passed steps.
    stage_->setRoute(std::move(*route));
    route_fresh_ = true;
    NODELET_INFO("new route of %zu lanes to lane %lld", n, static_cast<long long>(*stage_->follower().goal()));
  }

  void onTimer(const ros::TimerEvent&) {
    // With a sync topic the AOI follows the scans; the timer keeps the path (and the AOI until scans arrive).
    const bool scans_active = !params_.sync_topic.empty() && (ros::WallTime::now() - last_sync_).toSec() < 1.0;
    update(ros::Time(0), !scans_active);
  }

  void onSync(const sensor_msgs::PointCloud2::ConstPtr& cloud) {
    last_sync_ = ros::WallTime::now();
    ros_glue::StageTimer timer("aoi", cloud->header.stamp);
    common_->addresses().log("received", sync_sub_.getTopic(), cloud->header.stamp, cloud.get());
    if (const auto bad = ros_glue::checkStamp(cloud->header.stamp, ros::Time::now(), ros_glue::kDefaultMaxStampSkewS)) {
      NODELET_ERROR_THROTTLE(2.0, "scan on %s ignored for the AOI: %s", sync_sub_.getTopic().c_str(), bad->c_str());
      return;
    }
    update(cloud->header.stamp, true);
  }

  void update(const ros::Time& at, bool with_aoi) {
    std::lock_guard<std::mutex> lock(mutex_);
    auto out = boost::make_shared<IntendedPath>();
    out->header.frame_id = params_.map_frame;
    out->header.stamp = ros::Time::now();
    out->goal_lane = stage_->follower().goal().value_or(0);
    updatePath(*out, at);
    path_status_ = out->status;
    path_message_ = out->status_message;
    // Without a pose there is no AOI to give; the characterizer reports the AOI as missing.
    if (with_aoi && out->status != IntendedPath::NO_EGO_POSE) publishAoi(*out);
    path_pub_.publish(out);
    common_->diagnostics().update();
  }

  void updatePath(IntendedPath& out, const ros::Time& at) {
    if (!map_ || map_->empty()) {
      out.status = IntendedPath::NO_MAP;
      out.status_message = "no lane map: " + map_error_;
      return;
    }
    // At a scan's stamp when following scans (the pose may arrive a little later), else the latest.
    std::string why;
    const auto found =
        common_->lookupStamped(params_.map_frame, params_.base_frame, at, at.isZero() ? 0.0 : 0.05, &why);
    if (!found) {
      out.status = IntendedPath::NO_EGO_POSE;
      out.status_message = why;
      NODELET_WARN_THROTTLE(5.0, "%s", out.status_message.c_str());
      return;
    }
    const geometry_msgs::TransformStamped& tf = *found;
    out.header.stamp = tf.header.stamp;
    out.ego_pose.position.x = tf.transform.translation.x;
    out.ego_pose.position.y = tf.transform.translation.y;
    out.ego_pose.position.z = tf.transform.translation.z;
    out.ego_pose.orientation = tf.transform.rotation;
    core::Point2 ego;
    double yaw = 0.0;
    ros_glue::egoPose(tf, ego, yaw);
    publishEgo(out.header.stamp);
    // The ego's speed and lane (route lanes first, with hysteresis), the passed steps dropped, re-planned when it
    // left the route: the route stage, as offline_lane_grid's pipeline runs it.
    const bool had_route = stage_->follower().route().has_value();
    const core::RouteFollower::Result r = stage_->update(*map_, ego, yaw, tf.header.stamp.toSec());
    switch (r.status) {
      case core::RouteFollower::Status::NoGoal:
        out.status = IntendedPath::NO_GOAL;
        out.status_message = "no goal: set ~goal_lanelet or publish a goal pose";
        return;
      case core::RouteFollower::Status::EgoOffMap:
        out.status = IntendedPath::EGO_OFF_MAP;
        out.status_message = r.message;
        NODELET_WARN_THROTTLE(5.0, "%s", out.status_message.c_str());
        return;
      case core::RouteFollower::Status::NoRoute:
        out.status = IntendedPath::NO_ROUTE;
        out.status_message = r.message;
        NODELET_WARN_THROTTLE(5.0, "no route: %s", r.message.c_str());
        return;
      case core::RouteFollower::Status::Ok:
        break;
    }
    if (r.replanned && had_route) NODELET_INFO_THROTTLE(2.0, "ego left the route; re-planned");
    if (r.replanned || route_fresh_) {
      route_fresh_ = false;
      publishCenterline(out.header);
    }
    ros_glue::toMsg(*stage_->follower().route(), out);
    out.goal_lane = *stage_->follower().goal();
    out.status = IntendedPath::OK;
    out.status_message = r.message;
  }

  void publishAoi(const IntendedPath& path) {
    auto msg = boost::make_shared<AreaOfInterest>();
    msg->header = path.header;
    if (!map_ || map_->empty()) {
      msg->status = AreaOfInterest::NO_MAP;
      msg->status_message = path.status_message;
      aoi_pub_.publish(msg);
      return;
    }
    // Without a route the AOI still covers the lanes ahead of the ego (best effort, status NO_ROUTE).
    const core::AreaOfInterest aoi = stage_->areaOfInterest(*map_);
    // The local map first, so that it is on its way before an AOI that needs it (the old one still holds this AOI:
    // see LocalMapParams::recentre_margin_m).
    if (window_) updateLocalMap(aoi, path);
    ros_glue::toMsg(aoi, *msg);
    aoi_status_ = aoi.message;
    aoi_pub_.publish(msg);
    if (aoi_markers_pub_.getNumSubscribers() > 0) {
      aoi_markers_pub_.publish(boost::make_shared<visualization_msgs::MarkerArray>(
          ros_glue::aoiMarkers(*map_, aoi, path.header, params_.aoi_cell_borders)));
    }
  }

  // Re-cut lane_map_local around the ego when the AOI nears its edge (issue 20: a consumer gets the map around the
  // ego, not a city).
  void updateLocalMap(const core::AreaOfInterest& aoi, const IntendedPath& path) {
    if (!window_->needsRecentre(*map_, aoi)) return;
    const core::Point2 ego(path.ego_pose.position.x, path.ego_pose.position.y);
    if (window_->centre() && (ego - *window_->centre()).norm() < 0.5 * params_.local_map_recentre_margin_m) {
      // Cut around (nearly) this place and still not enough: the AOI is wider than the window. Re-cutting every
      // frame would not help; the window still holds the AOI's lanes unless it is far too small.
      NODELET_WARN_THROTTLE(10.0,
                            "the area of interest reaches beyond local_map_radius - local_map_recentre_margin "
                            "(%.0f - %.0f m) from the ego: raise ~local_map_radius",
                            params_.local_map_radius_m, params_.local_map_recentre_margin_m);
      return;
    }
    const ros::WallTime t0 = ros::WallTime::now();
    std::shared_ptr<const core::LaneMap> local = window_->recentre(*map_, ego);
    auto msg = boost::make_shared<LaneMap>();
    ros_glue::toMsg(*local, *msg);
    msg->header.stamp = path.header.stamp;
    msg->header.frame_id = params_.map_frame;
    msg->load_id = load_id_;
    msg->local_radius = params_.local_map_radius_m;
    msg->local_centre.x = ego.x();
    msg->local_centre.y = ego.y();
    // The load report stays on lane_map (it may be long); this message says what it is.
    msg->issues.clear();
    msg->skipped_lanelets.clear();
    msg->status_message = "local map: " + std::to_string(local->size()) + " of " + std::to_string(map_->size()) +
                          " lanes (the load report is on lane_map)";
    local_pub_.publish(msg);
    const core::LocalMapStats& s = window_->lastStats();
    NODELET_INFO(
        "lane_map_local %zu: %zu of %zu lanes (%zu within %.0f m of (%.1f, %.1f), %zu related), cut in %.1f ms",
        window_->recentres(), local->size(), map_->size(), s.core_lanes, params_.local_map_radius_m, ego.x(), ego.y(),
        s.ring_lanes, (ros::WallTime::now() - t0).toSec() * 1e3);
  }

  // The ego drawn in blue (the paper's figures), a ZOE-sized box on base_link.
  void publishEgo(const ros::Time& stamp) {
    if (ego_marker_pub_.getNumSubscribers() == 0) return;
    auto m = boost::make_shared<visualization_msgs::Marker>();
    m->header.frame_id = params_.base_frame;
    m->header.stamp = stamp;
    m->ns = "ego";
    m->type = visualization_msgs::Marker::CUBE;
    m->action = visualization_msgs::Marker::ADD;
    m->pose.position.x = 1.3;  // base_link is the rear axle; the ZOE is 4.1 m long
    m->pose.position.z = 0.8;
    m->pose.orientation.w = 1.0;
    m->scale.x = 4.1;
    m->scale.y = 1.8;
    m->scale.z = 1.6;
    m->color.r = 0.1f;
    m->color.g = 0.3f;
    m->color.b = 1.0f;
    m->color.a = 1.0f;
    m->frame_locked = true;
    ego_marker_pub_.publish(m);
  }

  void publishCenterline(const std_msgs::Header& header) {
    auto path = boost::make_shared<nav_msgs::Path>();
    ros_glue::routeToPath(*map_, *stage_->follower().route(), header, *path);
    nav_path_pub_.publish(path);
  }

  void diagnoseMap(diagnostic_updater::DiagnosticStatusWrapper& s) {
    if (!map_ || map_->empty()) {
      s.summary(diagnostic_msgs::DiagnosticStatus::ERROR, "no usable map: " + map_error_);
      return;
    }
    const auto& r = map_->report();
    s.summary(
        r.lanelets_skipped.empty() ? diagnostic_msgs::DiagnosticStatus::OK : diagnostic_msgs::DiagnosticStatus::WARN,
        std::to_string(map_->size()) + " lanes");
    s.add("source", r.source);
    s.add("lanelets skipped", r.lanelets_skipped.size());
    s.add("load errors", r.count(core::LoadIssue::Severity::Error));
    s.add("load warnings", r.count(core::LoadIssue::Severity::Warning));
    if (window_) {
      s.add("local map cuts", window_->recentres());
      s.add("local map lanes", window_->lastStats().core_lanes + window_->lastStats().ring_lanes);
    }
  }

  void diagnosePath(diagnostic_updater::DiagnosticStatusWrapper& s) {
    s.summary(path_status_ == IntendedPath::OK ? diagnostic_msgs::DiagnosticStatus::OK
                                               : diagnostic_msgs::DiagnosticStatus::WARN,
              path_message_);
    s.add("area of interest", aoi_status_);
  }

  Params params_;
  std::mutex mutex_;
  std::shared_ptr<const core::LaneMap> map_;
  std::string map_error_;
  std::unique_ptr<core::RouteStage> stage_;     // goal, route, the ego's lane and speed, the AOI
  std::optional<core::LocalMapWindow> window_;  // lane_map_local; none with ~local_map_radius 0
  uint64_t load_id_ = 0;
  bool route_fresh_ = false;  // a route just arrived on ~route and its centerline is not published yet
  uint8_t path_status_ = IntendedPath::NO_MAP;
  std::string aoi_status_ = "none yet";
  std::string path_message_ = "starting";
  std::unique_ptr<ros_glue::NodeletCommon> common_;
  ros::Publisher map_pub_, local_pub_, markers_pub_, path_pub_, nav_path_pub_, aoi_pub_, aoi_markers_pub_,
      ego_marker_pub_;
  ros::Subscriber goal_sub_, route_sub_, sync_sub_;
  ros::WallTime last_sync_;
  ros::Timer timer_;
};

}  // namespace interaction_lane_grid

PLUGINLIB_EXPORT_CLASS(interaction_lane_grid::LaneMapServerNodelet, nodelet::Nodelet)
