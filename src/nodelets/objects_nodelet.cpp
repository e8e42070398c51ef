// Objects: clusters the non-ground cloud into road users and tracks them (constant-velocity Kalman filters);
// publishes a TrackedObjectArray in the fixed frame, the contract the characterizer shares with any detector.

#include <cmath>
#include <memory>
#include <string>

#include <diagnostic_updater/diagnostic_updater.h>
#include <nodelet/nodelet.h>
#include <ros/ros.h>
#include <sensor_msgs/PointCloud2.h>
#include <tf2_eigen/tf2_eigen.h>
#include <visualization_msgs/MarkerArray.h>
#include <boost/make_shared.hpp>
#include <pluginlib/class_list_macros.hpp>

#include "interaction_lane_grid/TrackedObjectArray.h"
#include "interaction_lane_grid/core/common/errors.hpp"
#include "interaction_lane_grid/core/perception/clustering.hpp"
#include "interaction_lane_grid/core/perception/tracking.hpp"
#include "interaction_lane_grid/ros/ego_footprint.hpp"
#include "interaction_lane_grid/ros/message_checks.hpp"
#include "interaction_lane_grid/ros/nodelet_common.hpp"
#include "interaction_lane_grid/ros/object_conversions.hpp"
#include "interaction_lane_grid/ros/params.hpp"
#include "interaction_lane_grid/ros/point_cloud.hpp"
#include "interaction_lane_grid/ros/tf_lookup.hpp"

namespace interaction_lane_grid {

class ObjectsNodelet : public nodelet::Nodelet {
 public:
  struct Params {
    std::string fixed_frame = "map";
    std::string base_frame = "base_link";
    double tf_timeout_s = 0.05;
    double expected_rate_hz = 10.0;
    double max_stamp_skew_s = ros_glue::kDefaultMaxStampSkewS;  // clouds stamped further from the clock: dropped [s]
    core::ClusteringParams clustering;
    core::TrackingParams tracking;
  };

 private:
  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    try {
      params_ = loadParams(pnh);
      clusterer_ = std::make_unique<core::Clusterer>(params_.clustering);
      tracker_ = std::make_unique<core::Tracker>(params_.tracking);
    } catch (const std::exception& e) {
      NODELET_ERROR("objects not started: %s", e.what());
      return;
    }
    objects_pub_ = nh.advertise<TrackedObjectArray>("objects", 2);
    markers_pub_ = nh.advertise<visualization_msgs::MarkerArray>("objects_markers", 1);
    common_ = std::make_unique<ros_glue::NodeletCommon>(nh, pnh, getName(), "objects");
    common_->addFrameStats("objects", params_.expected_rate_hz);
    sub_ = nh.subscribe("points_nonground", 2, &ObjectsNodelet::onCloud, this);
  }

  static Params loadParams(const ros::NodeHandle& pnh) {
    Params p;
    p.fixed_frame = ros_glue::param(pnh, "fixed_frame", p.fixed_frame);
    p.base_frame = ros_glue::param(pnh, "base_frame", p.base_frame);
    ros_glue::requireNonEmpty(pnh, "fixed_frame", p.fixed_frame);
    ros_glue::requireNonEmpty(pnh, "base_frame", p.base_frame);
    p.tf_timeout_s = ros_glue::param(pnh, "tf_timeout", p.tf_timeout_s);
    ros_glue::requireInRange(pnh, "tf_timeout", p.tf_timeout_s, 0.0, 1.0);
    p.max_stamp_skew_s = ros_glue::loadMaxStampSkew(pnh);
    core::ClusteringParams& c = p.clustering;
    c.cell_size = ros_glue::param(pnh, "cell_size", c.cell_size);
    c.min_height = ros_glue::param(pnh, "min_height", c.min_height);
    c.max_height = ros_glue::param(pnh, "max_height", c.max_height);
    c.max_range = ros_glue::param(pnh, "max_range", c.max_range);
    c.max_length = ros_glue::param(pnh, "max_length", c.max_length);
    c.max_width = ros_glue::param(pnh, "max_width", c.max_width);
    ros_glue::loadEgoFootprint(pnh, c);
    // Pedestrians and cyclists beside a pole or one another (issue 17); validateCore() names a bad value.
    c.vru_split = ros_glue::param(pnh, "vru_split", c.vru_split);
    c.vru_split_max_extent = ros_glue::param(pnh, "vru_split_max_extent", c.vru_split_max_extent);
    c.vru_split_cell = ros_glue::param(pnh, "vru_split_cell", c.vru_split_cell);
    c.vru_split_cell_per_m = ros_glue::param(pnh, "vru_split_cell_per_m", c.vru_split_cell_per_m);
    c.vru_split_min_height = ros_glue::param(pnh, "vru_split_min_height", c.vru_split_min_height);
    core::TrackingParams& t = p.tracking;
    t.birth_hits = static_cast<uint32_t>(ros_glue::param(pnh, "birth_hits", static_cast<int>(t.birth_hits)));
    t.max_misses = static_cast<uint32_t>(ros_glue::param(pnh, "max_misses", static_cast<int>(t.max_misses)));
    t.moving_speed = ros_glue::param(pnh, "moving_speed", t.moving_speed);
    t.stopped_speed = ros_glue::param(pnh, "stopped_speed", t.stopped_speed);
    t.max_gate_distance = ros_glue::param(pnh, "max_gate_distance", t.max_gate_distance);
    t.vru_moving_speed = ros_glue::param(pnh, "vru_moving_speed", t.vru_moving_speed);
    t.vru_stopped_speed = ros_glue::param(pnh, "vru_stopped_speed", t.vru_stopped_speed);
    t.max_pedestrian_speed = ros_glue::param(pnh, "max_pedestrian_speed", t.max_pedestrian_speed);
    t.vru_merge_distance = ros_glue::param(pnh, "vru_merge_distance", t.vru_merge_distance);
    // Priors of a vehicle's unseen part [m], and the view that shows an axis whole [deg in the parameter].
    t.car_length = ros_glue::param(pnh, "car_length", t.car_length);
    t.car_width = ros_glue::param(pnh, "car_width", t.car_width);
    t.truck_length = ros_glue::param(pnh, "truck_length", t.truck_length);
    t.truck_width = ros_glue::param(pnh, "truck_width", t.truck_width);
    ros_glue::requireInRange(pnh, "car_length", t.car_length, 0.5, 30.0);
    ros_glue::requireInRange(pnh, "car_width", t.car_width, 0.5, 5.0);
    ros_glue::requireInRange(pnh, "truck_length", t.truck_length, 0.5, 30.0);
    ros_glue::requireInRange(pnh, "truck_width", t.truck_width, 0.5, 5.0);
    const double closing_deg = ros_glue::param(pnh, "closing_view_angle_deg", t.closing_view_angle * 180.0 / M_PI);
    ros_glue::requireInRange(pnh, "closing_view_angle_deg", closing_deg, 0.1, 45.0);
    t.closing_view_angle = closing_deg * M_PI / 180.0;
    const double gap = ros_glue::param(pnh, "max_time_gap", static_cast<double>(t.max_time_gap_ns) * 1e-9);
    t.max_time_gap_ns = static_cast<int64_t>(gap * 1e9);
    ros_glue::validateCore(pnh, c);
    ros_glue::validateCore(pnh, t);
    return p;
  }

  void onCloud(const sensor_msgs::PointCloud2::ConstPtr& cloud) {
    const ros::WallTime start = ros::WallTime::now();
    common_->stats().received();
    common_->addresses().log("received", sub_.getTopic(), cloud->header.stamp, cloud.get());
    if (const auto bad = ros_glue::checkStamp(cloud->header.stamp, ros::Time::now(), params_.max_stamp_skew_s)) {
      if (log_throttle_.allow(sub_.getTopic(), *bad)) {
        NODELET_ERROR("cloud on %s dropped: %s", sub_.getTopic().c_str(), bad->c_str());
      }
      common_->stats().dropped("stamp far from the clock");
      return;
    }
    std::string why;
    const auto view = ros_glue::makeView(*cloud, &why);
    if (!view) {
      if (log_throttle_.allow(sub_.getTopic(), why)) {
        NODELET_ERROR("cloud on %s dropped: %s", sub_.getTopic().c_str(), why.c_str());
      }
      common_->stats().dropped("bad field layout: " + why);
      return;
    }
    const auto& h = cloud->header;
    const auto in_base =
        ros_glue::lookupIsometry(common_->tf(), params_.base_frame, h.frame_id, h.stamp, params_.tf_timeout_s, &why);
    const auto in_fixed = in_base ? ros_glue::lookupIsometry(common_->tf(), params_.fixed_frame, h.frame_id, h.stamp,
                                                             params_.tf_timeout_s, &why)
                                  : std::nullopt;
    if (!in_fixed) {
      NODELET_ERROR_THROTTLE(2.0, "cloud on %s dropped: %s", sub_.getTopic().c_str(), why.c_str());
      common_->stats().dropped("no transform");
      return;
    }
    core::SweepPose pose;
    pose.sensor_in_base = *in_base;
    pose.sensor_in_fixed = *in_fixed;
    try {
      const core::ClusteringResult& r = clusterer_->cluster(*view, pose);
      const core::TrackerReport rep = tracker_->update(static_cast<int64_t>(cloud->header.stamp.toNSec()), r.objects);
      if (rep.status == core::TrackerStatus::ResetTimeBackwards || rep.status == core::TrackerStatus::ResetTimeGap) {
        NODELET_WARN("tracks reset (%s): %zu cleared", core::toString(rep.status), rep.cleared_tracks);
      }
    } catch (const core::Error& e) {
      NODELET_ERROR_THROTTLE(2.0, "cloud on %s dropped: %s", sub_.getTopic().c_str(), e.what());
      common_->stats().dropped(e.what());
      return;
    }
    auto out = boost::make_shared<TrackedObjectArray>();
    out->header.stamp = cloud->header.stamp;
    out->header.frame_id = params_.fixed_frame;
    out->source = "lidar_tracker";
    for (const auto& o : tracker_->objects()) {
      TrackedObject m;
      ros_glue::toMsg(o, m);
      out->objects.push_back(m);
    }
    if (markers_pub_.getNumSubscribers() > 0) {
      markers_pub_.publish(boost::make_shared<visualization_msgs::MarkerArray>(ros_glue::objectMarkers(*out)));
    }
    objects_pub_.publish(TrackedObjectArray::ConstPtr(out));
    common_->stats().processed((ros::WallTime::now() - start).toSec() * 1e3);
    common_->diagnostics().update();
  }

  Params params_;
  std::unique_ptr<core::Clusterer> clusterer_;
  std::unique_ptr<core::Tracker> tracker_;
  std::unique_ptr<ros_glue::NodeletCommon> common_;
  ros_glue::LogThrottle log_throttle_;  // per topic and problem: each different problem is reported
  ros::Publisher objects_pub_, markers_pub_;
  ros::Subscriber sub_;
};

}  // namespace interaction_lane_grid

PLUGINLIB_EXPORT_CLASS(interaction_lane_grid::ObjectsNodelet, nodelet::Nodelet)
