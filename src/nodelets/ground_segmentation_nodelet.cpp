// Ground segmentation: where the LiDAR cloud enters the stack. Deskews it once for every consumer (each point moved
// into the sensor frame at the stamp with the sensor's motion over the sweep from tf), then splits it into ground and
// non-ground clouds (same header and fields, deskewed x y z), with gravity from tf (cloud frame -> base frame).
// Operational level of the paper, section III-C.

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <diagnostic_updater/diagnostic_updater.h>
#include <nodelet/nodelet.h>
#include <ros/ros.h>
#include <sensor_msgs/PointCloud2.h>
#include <tf2_eigen/tf2_eigen.h>
#include <boost/make_shared.hpp>
#include <pluginlib/class_list_macros.hpp>

#include "interaction_lane_grid/core/perception/deskew.hpp"
#include "interaction_lane_grid/core/common/errors.hpp"
#include "interaction_lane_grid/core/perception/ground_segmentation.hpp"
#include "interaction_lane_grid/ros/deskew_cloud.hpp"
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
    // Motion compensation (core/perception/deskew.hpp): clouds with a per-point time field are deskewed to their stamp with the
    // sensor's pose in fixed_frame from tf, sampled every deskew_pose_step_s over the sweep.
    // Off by default: deskewing corrects only the sensor's own motion, so traffic moving with the ego is placed
    // where it was when swept (docs/deskew.md, measured regressions); on once road users' motion is compensated.
    bool deskew = false;
    std::string fixed_frame = "map";   // odom or map: the frame the sensor's motion is taken in
    double deskew_pose_step_s = 0.01;  // [s], [0.001, 0.1]: spacing of the tf samples over the sweep
    core::DeskewParams deskew_core;    // max_time_span_s [s], (0, 2]; time_step_s [s], (0, 0.01]
    core::GroundSegmentationParams core;
  };

 private:
  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    try {
      params_ = loadParams(pnh);
      segmenter_ = std::make_unique<core::GroundSegmenter>(params_.core);
      deskewer_ = std::make_unique<core::Deskewer>(params_.deskew_core);
    } catch (const std::exception& e) {
      NODELET_ERROR("ground_segmentation not started: %s", e.what());
      return;
    }
    ground_pub_ = nh.advertise<sensor_msgs::PointCloud2>("points_ground", 2);
    nonground_pub_ = nh.advertise<sensor_msgs::PointCloud2>("points_nonground", 2);
    if (params_.publish_labelled) labelled_pub_ = nh.advertise<sensor_msgs::PointCloud2>("points_labelled", 2);
    common_ = std::make_unique<ros_glue::NodeletCommon>(nh, pnh, getName(), "ground_segmentation");
    common_->addFrameStats("ground segmentation", params_.expected_rate_hz);
    common_->diagnostics().add("deskew", this, &GroundSegmentationNodelet::diagnoseDeskew);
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
    p.deskew = ros_glue::param(pnh, "deskew", p.deskew);
    p.fixed_frame = ros_glue::param(pnh, "fixed_frame", p.fixed_frame);
    ros_glue::requireNonEmpty(pnh, "fixed_frame", p.fixed_frame);
    p.deskew_pose_step_s = ros_glue::param(pnh, "deskew_pose_step", p.deskew_pose_step_s);
    ros_glue::requireInRange(pnh, "deskew_pose_step", p.deskew_pose_step_s, 0.001, 0.1);
    p.deskew_core.max_time_span_s = ros_glue::param(pnh, "deskew_max_time_span", p.deskew_core.max_time_span_s);
    ros_glue::requireInRange(pnh, "deskew_max_time_span", p.deskew_core.max_time_span_s, 0.01, 2.0);
    p.deskew_core.time_step_s = ros_glue::param(pnh, "deskew_time_step", p.deskew_core.time_step_s);
    ros_glue::requireInRange(pnh, "deskew_time_step", p.deskew_core.time_step_s, 1e-5, 0.01);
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
    // Deskewed once here: free space and objects receive the deskewed clouds and use the pose at the stamp.
    sensor_msgs::PointCloud2::ConstPtr input = cloud;
    std::optional<core::PointCloudView> deskewed_view;
    if (params_.deskew) {
      auto deskewed = boost::make_shared<sensor_msgs::PointCloud2>();
      if (!deskew(*cloud, *deskewed)) return;
      if (deskew_.status == ros_glue::DeskewOutcome::Status::kDeskewed) {
        input = deskewed;
        deskewed_view = ros_glue::makeView(*input, &why);
      }
    }
    const core::PointCloudView& points = deskewed_view ? *deskewed_view : *view;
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
      segmenter_->segment(points, sensor_to_base, labels_);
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
    ros_glue::selectPoints(*input, labels_, static_cast<uint8_t>(core::GroundLabel::kGround), *ground);
    ros_glue::selectPoints(*input, labels_, static_cast<uint8_t>(core::GroundLabel::kNonGround), *nonground);
    common_->addresses().log("published", ground_pub_.getTopic(), ground->header.stamp, ground.get());
    common_->addresses().log("published", nonground_pub_.getTopic(), nonground->header.stamp, nonground.get());
    ground_pub_.publish(sensor_msgs::PointCloud2::ConstPtr(ground));
    nonground_pub_.publish(sensor_msgs::PointCloud2::ConstPtr(nonground));
    if (params_.publish_labelled && labelled_pub_.getNumSubscribers() > 0) {
      auto labelled = boost::make_shared<sensor_msgs::PointCloud2>();
      ros_glue::labelledCloud(*input, labels_, *labelled);
      labelled_pub_.publish(sensor_msgs::PointCloud2::ConstPtr(labelled));
    }
    common_->stats().processed((ros::WallTime::now() - start).toSec() * 1e3);
    common_->diagnostics().update();
  }

  /// Deskews @p cloud into @p out (see deskew_.status); false when the frame must be dropped (logged, counted).
  bool deskew(const sensor_msgs::PointCloud2& cloud, sensor_msgs::PointCloud2& out) {
    using Status = ros_glue::DeskewOutcome::Status;
    // The sweep's last pose may arrive just after the cloud (a start-stamped cloud needs stamp + 0.1 s): wait for it.
    auto wait = [&](const ros::Time& latest) {
      common_->tf().canTransform(params_.fixed_frame, cloud.header.frame_id, latest,
                                 ros::Duration(params_.tf_timeout_s));
    };
    deskew_ = ros_glue::deskewCloud(cloud, common_->tf(), params_.fixed_frame, params_.deskew_pose_step_s, *deskewer_,
                                    out, wait);
    const std::string& topic = sub_.getTopic();
    switch (deskew_.status) {
      case Status::kDeskewed:
        ++deskewed_frames_;
        return true;
      case Status::kNoTimeField:
        ++untimed_frames_;
        if (!warned_untimed_) {
          warned_untimed_ = true;
          NODELET_WARN(
              "cloud on %s has no per-point time field (time float32 s, t uint32 ns or timestamp float64 s; "
              "found %s): processed without deskew, obstacles are smeared by the ego's motion over the sweep",
              topic.c_str(), deskew_.time_field.c_str());
        }
        return true;
      case Status::kBadTimes:
        NODELET_ERROR_THROTTLE(2.0, "cloud on %s dropped: %s (time field %s)", topic.c_str(), deskew_.message.c_str(),
                               deskew_.time_field.c_str());
        ++rejected_frames_;
        common_->stats().dropped("bad point times");
        return false;
      case Status::kNoTransform:
        NODELET_ERROR_THROTTLE(2.0, "cloud on %s dropped: %s", topic.c_str(), deskew_.message.c_str());
        ++rejected_frames_;
        common_->stats().dropped("no transform for deskew");
        return false;
      case Status::kBadLayout:
        break;  // makeView() of the caller has reported it already
    }
    return false;
  }

  void diagnoseDeskew(diagnostic_updater::DiagnosticStatusWrapper& s) {
    using Status = ros_glue::DeskewOutcome::Status;
    s.add("enabled", params_.deskew);
    s.add("fixed frame", params_.fixed_frame);
    s.add("time field", deskew_.time_field.empty() ? std::string("no cloud yet") : deskew_.time_field);
    s.add("frames deskewed", deskewed_frames_);
    s.add("frames without time field", untimed_frames_);
    s.add("frames rejected", rejected_frames_);
    if (!params_.deskew) {
      s.summary(diagnostic_msgs::DiagnosticStatus::OK, "deskew off (~deskew false)");
      return;
    }
    if (deskewed_frames_ + untimed_frames_ + rejected_frames_ == 0) {
      s.summary(diagnostic_msgs::DiagnosticStatus::OK, "no cloud yet");
    } else if (deskew_.status == Status::kDeskewed) {
      s.add("stamp convention", core::toString(deskew_.convention));
      s.addf("point times [s]", "%.4f .. %.4f", deskew_.span.min_s, deskew_.span.max_s);
      s.addf("sensor travel over the sweep [m]", "%.3f", deskew_.max_travel_m);
      s.addf("poses extrapolated past tf [s]", "%.3f", deskew_.extrapolated_s);
      s.summary(diagnostic_msgs::DiagnosticStatus::OK,
                "deskewed: " + deskew_.time_field + ", " + core::toString(deskew_.convention));
    } else if (deskew_.status == Status::kNoTimeField) {
      s.summary(diagnostic_msgs::DiagnosticStatus::WARN, "no per-point time field: not deskewed");
    } else {
      s.summary(diagnostic_msgs::DiagnosticStatus::ERROR, "last cloud rejected: " + deskew_.message);
    }
  }

  Params params_;
  std::unique_ptr<core::GroundSegmenter> segmenter_;
  std::unique_ptr<core::Deskewer> deskewer_;
  ros_glue::DeskewOutcome deskew_;  // of the last cloud
  std::size_t deskewed_frames_ = 0, untimed_frames_ = 0, rejected_frames_ = 0;
  bool warned_untimed_ = false;
  std::vector<uint8_t> labels_;
  std::unique_ptr<ros_glue::NodeletCommon> common_;
  ros_glue::LogThrottle log_throttle_;  // per topic and problem: each different problem is reported
  ros::Publisher ground_pub_, nonground_pub_, labelled_pub_;
  ros::Subscriber sub_;
};

}  // namespace interaction_lane_grid

PLUGINLIB_EXPORT_CLASS(interaction_lane_grid::GroundSegmentationNodelet, nodelet::Nodelet)
