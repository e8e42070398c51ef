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
#include "interaction_lane_grid/core/pipeline/stages.hpp"
#include "interaction_lane_grid/ros/live_params.hpp"
#include "interaction_lane_grid/ros/message_checks.hpp"
#include "interaction_lane_grid/ros/nodelet_common.hpp"
#include "interaction_lane_grid/ros/object_conversions.hpp"
#include "interaction_lane_grid/ros/point_cloud.hpp"
#include "interaction_lane_grid/ros/stage_params.hpp"
#include "interaction_lane_grid/ros/stage_timeline.hpp"
#include "interaction_lane_grid/ros/tf_lookup.hpp"

namespace interaction_lane_grid {

class ObjectsNodelet : public nodelet::Nodelet {
 public:
  using Params = ros_glue::ObjectsNodeletParams;  // frames, tf, rates; the stage's clustering and tracking

 private:
  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    try {
      params_ = ros_glue::loadObjectsParams(pnh);
      stage_ = std::make_unique<core::ObjectsStage>(params_.stage);
    } catch (const std::exception& e) {
      NODELET_ERROR("objects not started: %s", e.what());
      return;
    }
    objects_pub_ = nh.advertise<TrackedObjectArray>("objects", 2);
    markers_pub_ = nh.advertise<visualization_msgs::MarkerArray>("objects_markers", 1);
    common_ = std::make_unique<ros_glue::NodeletCommon>(nh, pnh, getName(), "objects");
    common_->addFrameStats("objects", params_.expected_rate_hz);
    // The non-ground cloud with the moving road users' points at the stamp, for the free space (docs/deskew.md).
    compensated_pub_ = nh.advertise<sensor_msgs::PointCloud2>("points_nonground_compensated", 2);
    sub_ = nh.subscribe("points_nonground", 2, &ObjectsNodelet::onCloud, this);
    // Live tuning of the tracker's gates (dynamic_reconfigure), checked by the start-up loader; the tracks are kept.
    // The nodelet's callbacks share one single-threaded queue, so a reconfigure never runs during a cloud.
    live_ = std::make_unique<ros_glue::LiveParams>(
        pnh,
        std::vector<ros_glue::LiveParam>{
            {"max_gate_distance", ros_glue::LiveParam::Type::kDouble,
             "farthest a detection may be from a track's prediction [m]",
             [this] { return params_.stage.tracking.max_gate_distance; }},
            {"moving_speed", ros_glue::LiveParam::Type::kDouble, "a track starts moving above this speed [m/s]",
             [this] { return params_.stage.tracking.moving_speed; }},
            {"stopped_speed", ros_glue::LiveParam::Type::kDouble, "a moving track stops below this speed [m/s]",
             [this] { return params_.stage.tracking.stopped_speed; }},
            {"birth_hits", ros_glue::LiveParam::Type::kInt, "detections before a track is confirmed",
             [this] { return static_cast<double>(params_.stage.tracking.birth_hits); }},
            {"max_misses", ros_glue::LiveParam::Type::kInt, "missed scans before a track is deleted",
             [this] { return static_cast<double>(params_.stage.tracking.max_misses); }}},
        [this](const ros_glue::ParamSource& src) {
          Params p = ros_glue::loadObjectsParams(src);
          stage_->setParams(p.stage);
          params_ = p;
        });
  }

  void onCloud(const sensor_msgs::PointCloud2::ConstPtr& cloud) {
    const ros::WallTime start = ros::WallTime::now();
    ros_glue::StageTimer timer("objects", cloud->header.stamp);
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
    const auto in_base = common_->lookup(params_.base_frame, h.frame_id, h.stamp, params_.tf_timeout_s, &why);
    const auto in_fixed =
        in_base ? common_->lookup(params_.fixed_frame, h.frame_id, h.stamp, params_.tf_timeout_s, &why) : std::nullopt;
    if (!in_fixed) {
      NODELET_ERROR_THROTTLE(2.0, "cloud on %s dropped: %s", sub_.getTopic().c_str(), why.c_str());
      common_->stats().dropped("no transform");
      return;
    }
    core::SweepPose pose;
    pose.sensor_in_base = *in_base;
    pose.sensor_in_fixed = *in_fixed;
    const int64_t stamp_ns = static_cast<int64_t>(cloud->header.stamp.toNSec());
    // The compensated cloud goes out before the clustering: the free space, which takes it, then runs on another of
    // the manager's threads while this one clusters and tracks (the compensation needs only the previous scan's
    // tracks). The message holds the stage's compensated bytes, which the clustering goes on reading.
    sensor_msgs::PointCloud2::ConstPtr compensated;
    try {
      ros_glue::StageTimer t("objects.compensate and publish", cloud->header.stamp);
      stage_->compensate(*view, pose, stamp_ns);
      compensated = publishCompensated(cloud);
    } catch (const core::Error& e) {
      NODELET_ERROR_THROTTLE(2.0, "cloud on %s dropped: %s", sub_.getTopic().c_str(), e.what());
      common_->stats().dropped(e.what());
      return;
    }
    try {
      ros_glue::StageTimer t("objects.cluster and track", cloud->header.stamp);
      const core::TrackerReport rep = stage_->track(pose, stamp_ns);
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
    for (const auto& o : stage_->objects()) {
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

  // The received cloud itself when no point moved (zero-copy), else a new message that takes the stage's compensated
  // bytes (no copy: the stage's view of them stays valid while the message lives). Returns what was published.
  sensor_msgs::PointCloud2::ConstPtr publishCompensated(const sensor_msgs::PointCloud2::ConstPtr& cloud) {
    const core::PointCloudView& c = stage_->compensated();
    if (c.data == cloud->data.data()) {
      common_->addresses().log("published", compensated_pub_.getTopic(), cloud->header.stamp, cloud.get());
      compensated_pub_.publish(cloud);
      return cloud;
    }
    auto out = boost::make_shared<sensor_msgs::PointCloud2>();
    out->header = cloud->header;
    out->height = cloud->height;
    out->width = cloud->width;
    out->fields = cloud->fields;
    out->is_bigendian = cloud->is_bigendian;
    out->point_step = cloud->point_step;
    out->row_step = cloud->row_step;
    out->is_dense = cloud->is_dense;
    out->data = stage_->releaseCompensatedBytes();  // count * stride bytes: the cloud's size (makeView checked it)
    common_->addresses().log("published", compensated_pub_.getTopic(), out->header.stamp, out.get());
    compensated_pub_.publish(sensor_msgs::PointCloud2::ConstPtr(out));
    return out;
  }

  Params params_;
  std::unique_ptr<core::ObjectsStage> stage_;
  std::unique_ptr<ros_glue::LiveParams> live_;
  std::unique_ptr<ros_glue::NodeletCommon> common_;
  ros_glue::LogThrottle log_throttle_;  // per topic and problem: each different problem is reported
  ros::Publisher objects_pub_, markers_pub_, compensated_pub_;
  ros::Subscriber sub_;
};

}  // namespace interaction_lane_grid

PLUGINLIB_EXPORT_CLASS(interaction_lane_grid::ObjectsNodelet, nodelet::Nodelet)
