// Ground segmentation: splits each Velodyne cloud into ground and non-ground clouds (same header and fields),
// with gravity from tf (cloud frame -> base frame). Operational level of the paper, section III-C.

#include <memory>
#include <string>
#include <vector>

#include <diagnostic_updater/diagnostic_updater.h>
#include <nodelet/nodelet.h>
#include <ros/ros.h>
#include <sensor_msgs/PointCloud2.h>
#include <tf2_eigen/tf2_eigen.h>
#include <boost/make_shared.hpp>
#include <pluginlib/class_list_macros.hpp>

#include "interaction_lane_grid/core/errors.hpp"
#include "interaction_lane_grid/core/ground_segmentation.hpp"
#include "interaction_lane_grid/ros/message_checks.hpp"
#include "interaction_lane_grid/ros/nodelet_common.hpp"
#include "interaction_lane_grid/ros/params.hpp"
#include "interaction_lane_grid/ros/point_cloud.hpp"
#include "interaction_lane_grid/ros/tf_lookup.hpp"

namespace interaction_lane_grid {

class GroundSegmentationNodelet : public nodelet::Nodelet {
 public:
  struct Params {
    std::string base_frame = "base_link";
    bool use_tf = true;              // gravity and mounting from tf; false: the mount parameters below
    double tf_timeout_s = 0.05;      // wait for the cloud's transform [s]
    bool publish_labelled = false;   // also ~points_labelled (fields + uint8 label: 0 invalid, 1 ground, 2 other)
    double expected_rate_hz = 10.0;  // for diagnostics
    double max_stamp_skew_s = ros_glue::kDefaultMaxStampSkewS;  // clouds stamped further from the clock: dropped [s]
    core::GroundSegmentationParams core;
  };

 private:
  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    try {
      params_ = loadParams(pnh);
      segmenter_ = std::make_unique<core::GroundSegmenter>(params_.core);
    } catch (const std::exception& e) {
      NODELET_ERROR("ground_segmentation not started: %s", e.what());
      return;
    }
    ground_pub_ = nh.advertise<sensor_msgs::PointCloud2>("points_ground", 2);
    nonground_pub_ = nh.advertise<sensor_msgs::PointCloud2>("points_nonground", 2);
    if (params_.publish_labelled) labelled_pub_ = nh.advertise<sensor_msgs::PointCloud2>("points_labelled", 2);
    common_ = std::make_unique<ros_glue::NodeletCommon>(nh, pnh, getName(), "ground_segmentation");
    common_->addFrameStats("ground segmentation", params_.expected_rate_hz);
    sub_ = nh.subscribe("velodyne_points", 2, &GroundSegmentationNodelet::onCloud, this);
  }

  static Params loadParams(const ros::NodeHandle& pnh) {
    Params p;
    p.base_frame = ros_glue::param(pnh, "base_frame", p.base_frame);
    ros_glue::requireNonEmpty(pnh, "base_frame", p.base_frame);
    p.use_tf = ros_glue::param(pnh, "use_tf", p.use_tf);
    p.tf_timeout_s = ros_glue::param(pnh, "tf_timeout", p.tf_timeout_s);
    ros_glue::requireInRange(pnh, "tf_timeout", p.tf_timeout_s, 0.0, 1.0);
    p.publish_labelled = ros_glue::param(pnh, "publish_labelled", p.publish_labelled);
    p.expected_rate_hz = ros_glue::param(pnh, "expected_rate", p.expected_rate_hz);
    p.max_stamp_skew_s = ros_glue::loadMaxStampSkew(pnh);
    core::GroundSegmentationParams& c = p.core;
    c.sensor_x_m = ros_glue::param(pnh, "mount/x", c.sensor_x_m);
    c.sensor_y_m = ros_glue::param(pnh, "mount/y", c.sensor_y_m);
    c.sensor_height_m = ros_glue::param(pnh, "mount/height", c.sensor_height_m);
    c.sensor_roll_rad = ros_glue::param(pnh, "mount/roll", c.sensor_roll_rad);
    c.sensor_pitch_rad = ros_glue::param(pnh, "mount/pitch", c.sensor_pitch_rad);
    c.sensor_yaw_rad = ros_glue::param(pnh, "mount/yaw", c.sensor_yaw_rad);
    c.min_range_m = ros_glue::param(pnh, "min_range", c.min_range_m);
    c.max_range_m = ros_glue::param(pnh, "max_range", c.max_range_m);
    c.sectors = ros_glue::param(pnh, "sectors", c.sectors);
    c.ground_threshold_m = ros_glue::param(pnh, "ground_threshold", c.ground_threshold_m);
    c.max_slope = ros_glue::param(pnh, "max_slope", c.max_slope);
    c.pillar_step_m = ros_glue::param(pnh, "pillar_step", c.pillar_step_m);
    ros_glue::validateCore(pnh, c);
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
    if (const auto back = common_->wentBack(cloud->header.stamp)) {
      NODELET_WARN("cloud on %s went back in time (%.3f s); continuing (bag loop?)", sub_.getTopic().c_str(), *back);
    }
    Eigen::Isometry3d sensor_to_base = params_.core.sensorToBase();
    if (params_.use_tf) {
      const auto T = ros_glue::lookupIsometry(common_->tf(), params_.base_frame, cloud->header.frame_id,
                                              cloud->header.stamp, params_.tf_timeout_s, &why);
      if (!T) {
        NODELET_ERROR_THROTTLE(2.0, "cloud on %s dropped: %s", sub_.getTopic().c_str(), why.c_str());
        common_->stats().dropped("no transform");
        return;
      }
      sensor_to_base = *T;
    }
    try {
      segmenter_->segment(*view, sensor_to_base, labels_);
    } catch (const core::Error& e) {
      NODELET_ERROR_THROTTLE(2.0, "cloud on %s dropped: %s", sub_.getTopic().c_str(), e.what());
      common_->stats().dropped(e.what());
      return;
    }
    if (view->count == 0) NODELET_WARN_THROTTLE(5.0, "empty cloud on %s", sub_.getTopic().c_str());
    const auto& st = segmenter_->stats();
    if (st.non_finite > 0) {
      NODELET_WARN_THROTTLE(10.0, "%zu of %zu points on %s have NaN/inf coordinates and are left out", st.non_finite,
                            view->count, sub_.getTopic().c_str());
    }
    auto ground = boost::make_shared<sensor_msgs::PointCloud2>();
    auto nonground = boost::make_shared<sensor_msgs::PointCloud2>();
    ros_glue::selectPoints(*cloud, labels_, static_cast<uint8_t>(core::GroundLabel::kGround), *ground);
    ros_glue::selectPoints(*cloud, labels_, static_cast<uint8_t>(core::GroundLabel::kNonGround), *nonground);
    common_->addresses().log("published", ground_pub_.getTopic(), ground->header.stamp, ground.get());
    common_->addresses().log("published", nonground_pub_.getTopic(), nonground->header.stamp, nonground.get());
    ground_pub_.publish(sensor_msgs::PointCloud2::ConstPtr(ground));
    nonground_pub_.publish(sensor_msgs::PointCloud2::ConstPtr(nonground));
    if (params_.publish_labelled && labelled_pub_.getNumSubscribers() > 0) {
      auto labelled = boost::make_shared<sensor_msgs::PointCloud2>();
      ros_glue::labelledCloud(*cloud, labels_, *labelled);
      labelled_pub_.publish(sensor_msgs::PointCloud2::ConstPtr(labelled));
    }
    common_->stats().processed((ros::WallTime::now() - start).toSec() * 1e3);
    common_->diagnostics().update();
  }

  Params params_;
  std::unique_ptr<core::GroundSegmenter> segmenter_;
  std::vector<uint8_t> labels_;
  std::unique_ptr<ros_glue::NodeletCommon> common_;
  ros_glue::LogThrottle log_throttle_;  // per topic and problem: each different problem is reported
  ros::Publisher ground_pub_, nonground_pub_, labelled_pub_;
  ros::Subscriber sub_;
};

}  // namespace interaction_lane_grid

PLUGINLIB_EXPORT_CLASS(interaction_lane_grid::GroundSegmentationNodelet, nodelet::Nodelet)
