// Free space: from the ground and non-ground clouds of one scan, the occupancy grid around the ego in the fixed
// frame (0 free, 100 occupied, -1 unknown), the free-space polygon and the field of view (section III-C).

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <diagnostic_updater/diagnostic_updater.h>
#include <geometry_msgs/PolygonStamped.h>
#include <nav_msgs/OccupancyGrid.h>
#include <nodelet/nodelet.h>
#include <ros/ros.h>
#include <sensor_msgs/PointCloud2.h>
#include <tf2_eigen/tf2_eigen.h>
#include <boost/make_shared.hpp>
#include <pluginlib/class_list_macros.hpp>

#include "interaction_lane_grid/core/common/errors.hpp"
#include "interaction_lane_grid/core/pipeline/stages.hpp"
#include "interaction_lane_grid/ros/deskew_cloud.hpp"
#include "interaction_lane_grid/ros/live_params.hpp"
#include "interaction_lane_grid/ros/message_checks.hpp"
#include "interaction_lane_grid/ros/nodelet_common.hpp"
#include "interaction_lane_grid/ros/point_cloud.hpp"
#include "interaction_lane_grid/ros/stage_params.hpp"
#include "interaction_lane_grid/ros/stage_timeline.hpp"
#include "interaction_lane_grid/ros/tf_lookup.hpp"

namespace interaction_lane_grid {

class FreeSpaceNodelet : public nodelet::Nodelet {
 public:
  using Params = ros_glue::FreeSpaceNodeletParams;  // ros/stage_params.hpp

 private:
  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    try {
      params_ = ros_glue::loadFreeSpaceParams(pnh);
      stage_ = std::make_unique<core::FreeSpaceStage>(params_.stage);
    } catch (const std::exception& e) {
      NODELET_ERROR("free_space not started: %s", e.what());
      return;
    }
    grid_pub_ = nh.advertise<nav_msgs::OccupancyGrid>("occupancy_grid", 2);
    free_pub_ = nh.advertise<geometry_msgs::PolygonStamped>("free_space", 2);
    fov_pub_ = nh.advertise<geometry_msgs::PolygonStamped>("field_of_view", 2);
    common_ = std::make_unique<ros_glue::NodeletCommon>(nh, pnh, getName(), "free_space");
    common_->addFrameStats("free space", params_.expected_rate_hz);
    ground_sub_ = nh.subscribe("points_ground", 2, &FreeSpaceNodelet::onGround, this);
    obstacle_sub_ = nh.subscribe("points_nonground", 2, &FreeSpaceNodelet::onObstacles, this);
    // Live tuning (dynamic_reconfigure), checked by the start-up loader; the temporal fusion restarts. The
    // nodelet's callbacks share one single-threaded queue, so a reconfigure never runs during a scan.
    live_ = std::make_unique<ros_glue::LiveParams>(
        pnh,
        std::vector<ros_glue::LiveParam>{
            {"min_obstacle_height", ros_glue::LiveParam::Type::kDouble, "lowest obstacle point above the ground [m]",
             [this] { return params_.stage.core.min_obstacle_height_m; }},
            {"max_obstacle_height", ros_glue::LiveParam::Type::kDouble, "highest obstacle point above the ground [m]",
             [this] { return params_.stage.core.max_obstacle_height_m; }}},
        [this](const ros_glue::ParamSource& src) {
          Params p = ros_glue::loadFreeSpaceParams(src);
          auto stage = std::make_unique<core::FreeSpaceStage>(p.stage);
          params_ = p;
          stage_ = std::move(stage);
        });
  }

  // Both clouds of one scan carry the scan's stamp: process when the pair is complete.
  void onGround(const sensor_msgs::PointCloud2::ConstPtr& c) {
    ros_glue::StageTimer("free_space.ground in", c->header.stamp).stop();
    common_->addresses().log("received", ground_sub_.getTopic(), c->header.stamp, c.get());
    if (badStamp(*c, ground_sub_.getTopic())) return;
    ground_ = c;
    tryProcess();
  }
  void onObstacles(const sensor_msgs::PointCloud2::ConstPtr& c) {
    ros_glue::StageTimer("free_space.obstacles in", c->header.stamp).stop();
    common_->addresses().log("received", obstacle_sub_.getTopic(), c->header.stamp, c.get());
    if (badStamp(*c, obstacle_sub_.getTopic())) return;
    obstacles_ = c;
    tryProcess();
  }
  // A cloud stamped far from the clock is dropped on arrival, naming its own topic: its pair may never come (the
  // non-ground cloud passes the Objects nodelet first, which drops such a cloud itself).
  bool badStamp(const sensor_msgs::PointCloud2& c, const std::string& topic) {
    const auto bad = ros_glue::checkStamp(c.header.stamp, ros::Time::now(), params_.max_stamp_skew_s);
    if (!bad) return false;
    if (log_throttle_.allow(topic, *bad)) NODELET_ERROR("cloud on %s dropped: %s", topic.c_str(), bad->c_str());
    common_->stats().received();
    common_->stats().dropped("stamp far from the clock");
    return true;
  }

  void tryProcess() {
    if (!ground_ || !obstacles_ || ground_->header.stamp != obstacles_->header.stamp) return;
    const sensor_msgs::PointCloud2::ConstPtr ground = ground_, obstacles = obstacles_;
    ground_.reset();
    obstacles_.reset();
    process(*ground, *obstacles);
  }

  void process(const sensor_msgs::PointCloud2& ground, const sensor_msgs::PointCloud2& obstacles) {
    const ros::WallTime start = ros::WallTime::now();
    ros_glue::StageTimer timer("free_space", ground.header.stamp);
    common_->stats().received();
    if (const auto bad = ros_glue::checkStamp(ground.header.stamp, ros::Time::now(), params_.max_stamp_skew_s)) {
      if (log_throttle_.allow(ground_sub_.getTopic(), *bad)) {
        NODELET_ERROR("clouds on %s / %s dropped: %s", ground_sub_.getTopic().c_str(), obstacle_sub_.getTopic().c_str(),
                      bad->c_str());
      }
      common_->stats().dropped("stamp far from the clock");
      return;
    }
    std::string why;
    const auto gv = ros_glue::makeView(ground, &why);
    const auto ov = gv ? ros_glue::makeView(obstacles, &why) : std::nullopt;
    if (!gv || !ov) {
      if (log_throttle_.allow(ground_sub_.getTopic(), why)) {
        NODELET_ERROR("clouds on %s / %s dropped: %s", ground_sub_.getTopic().c_str(), obstacle_sub_.getTopic().c_str(),
                      why.c_str());
      }
      common_->stats().dropped("bad field layout: " + why);
      return;
    }
    if (ground.header.frame_id != obstacles.header.frame_id) {
      NODELET_ERROR_THROTTLE(2.0, "ground cloud in '%s' but non-ground cloud in '%s': dropped",
                             ground.header.frame_id.c_str(), obstacles.header.frame_id.c_str());
      common_->stats().dropped("frames differ");
      return;
    }
    if (const auto back = common_->wentBack(ground.header.stamp)) {
      NODELET_WARN("clouds went back in time by %.3f s (bag loop?): temporal state reset", *back);
      stage_->reset();
    }
    const auto T =
        common_->lookup(params_.fixed_frame, ground.header.frame_id, ground.header.stamp, params_.tf_timeout_s, &why);
    if (!T) {
      NODELET_ERROR_THROTTLE(2.0, "scan dropped: %s", why.c_str());
      common_->stats().dropped("no transform");
      return;
    }
    const Eigen::Isometry3d& sensor_in_map = *T;
    ros_glue::StageTimer update_timer("free_space.update", ground.header.stamp);
    try {
      // The field of view follows the sweep of a deskewed cloud: the sensor's poses over its ground points' times,
      // looked up as the deskew and offline_lane_grid do (else the FOV about the stamp pose).
      sweep_.clear();
      const std::vector<double> times = stage_->sweepPoseTimes(*gv);
      if (!times.empty()) {
        if (const auto no = ros_glue::lookupSweepPoses(*common_->tfAt(ground.header.stamp), params_.fixed_frame,
                                                       ground.header.frame_id, ground.header.stamp, times, sweep_)) {
          NODELET_WARN_THROTTLE(2.0, "field of view about the stamp pose only: %s", no->c_str());
          sweep_.clear();
        }
      }
      stage_->update(*ov, *gv, sensor_in_map, static_cast<int64_t>(ground.header.stamp.toNSec()), sweep_);
    } catch (const core::Error& e) {
      NODELET_ERROR_THROTTLE(2.0, "scan dropped: %s", e.what());
      common_->stats().dropped(e.what());
      return;
    }
    update_timer.stop();
    ros_glue::StageTimer publish_timer("free_space.grid, polygons and publish", ground.header.stamp);
    const core::FieldOfViewLimits& fov = stage_->estimator().stats().fov;
    NODELET_INFO_ONCE("field of view: sensor %.2f m above the local ground, near limit %.2f m, far limit %.1f m",
                      fov.sensor_height_m, stage_->estimator().nearLimit(), fov.far_m);
    const core::LocalOccupancyGrid& g = stage_->estimator().grid();
    auto grid = boost::make_shared<nav_msgs::OccupancyGrid>();
    grid->header.stamp = ground.header.stamp;
    grid->header.frame_id = params_.fixed_frame;
    grid->info.map_load_time = ground.header.stamp;
    grid->info.resolution = static_cast<float>(g.resolution_m);
    grid->info.width = g.width;
    grid->info.height = g.height;
    grid->info.origin.position.x = g.origin_x_m;
    grid->info.origin.position.y = g.origin_y_m;
    grid->info.origin.orientation.w = 1.0;
    grid->data.assign(g.cells.begin(), g.cells.end());
    // The polygons first: the grid triggers the characterizer, which takes the latest field of view (after a gap
    // the previous one is too old, and a grid arriving first would be characterized without one).
    free_pub_.publish(polygon(stage_->estimator().freeSpacePolygon(), ground.header.stamp));
    // One ring, even-odd: the near disc and the blind sectors are outside it (FreeSpaceEstimator::fieldOfView()).
    fov_pub_.publish(polygon(stage_->estimator().fieldOfView(), ground.header.stamp));
    common_->addresses().log("published", grid_pub_.getTopic(), grid->header.stamp, grid.get());
    grid_pub_.publish(nav_msgs::OccupancyGrid::ConstPtr(grid));
    common_->stats().processed((ros::WallTime::now() - start).toSec() * 1e3);
    common_->diagnostics().update();
  }

  geometry_msgs::PolygonStamped::ConstPtr polygon(const core::Ring2& ring, const ros::Time& stamp) const {
    auto p = boost::make_shared<geometry_msgs::PolygonStamped>();
    p->header.stamp = stamp;
    p->header.frame_id = params_.fixed_frame;
    p->polygon.points.reserve(ring.size());
    for (const auto& v : ring) {
      geometry_msgs::Point32 q;
      q.x = static_cast<float>(v.x());
      q.y = static_cast<float>(v.y());
      p->polygon.points.push_back(q);
    }
    return p;
  }

  Params params_;
  std::unique_ptr<core::FreeSpaceStage> stage_;
  std::vector<core::PoseKnot> sweep_;
  std::unique_ptr<ros_glue::LiveParams> live_;
  sensor_msgs::PointCloud2::ConstPtr ground_, obstacles_;
  std::unique_ptr<ros_glue::NodeletCommon> common_;
  ros_glue::LogThrottle log_throttle_;  // per topic and problem: each different problem is reported
  ros::Publisher grid_pub_, free_pub_, fov_pub_;
  ros::Subscriber ground_sub_, obstacle_sub_;
};

}  // namespace interaction_lane_grid

PLUGINLIB_EXPORT_CLASS(interaction_lane_grid::FreeSpaceNodelet, nodelet::Nodelet)
