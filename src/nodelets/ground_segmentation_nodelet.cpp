// Ground segmentation: where the LiDAR cloud enters the stack. Deskews it once for every consumer (each point moved
// into the sensor frame at the stamp with the sensor's motion over the sweep from tf), then splits it into ground and
// non-ground clouds (same header and fields, deskewed x y z), with gravity from tf (cloud frame -> base frame).
// Operational level of the paper, section III-C.

#include <algorithm>
#include <chrono>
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

class GroundSegmentationNodelet : public nodelet::Nodelet {
 public:
  // Frames, tf timeout, rates (ROS side) and the stage's: use_tf, deskew, the segmenter (ros/stage_params.hpp).
  using Params = ros_glue::GroundSegmentationNodeletParams;

 private:
  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    try {
      params_ = ros_glue::loadGroundSegmentationParams(pnh);
      stage_ = std::make_unique<core::GroundStage>(params_.stage);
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
    // Live tuning (dynamic_reconfigure), checked by the start-up loader. The nodelet's callbacks share one
    // single-threaded queue, so a reconfigure never runs during a cloud.
    live_ = std::make_unique<ros_glue::LiveParams>(
        pnh,
        std::vector<ros_glue::LiveParam>{
            {"ground_threshold", ros_glue::LiveParam::Type::kDouble,
             "height above the local ground that is still ground [m]",
             [this] { return params_.stage.core.ground_threshold_m; }},
            {"max_slope", ros_glue::LiveParam::Type::kDouble, "steepest ground [rise / run]",
             [this] { return params_.stage.core.max_slope; }}},
        [this](const ros_glue::ParamSource& src) {
          Params p = ros_glue::loadGroundSegmentationParams(src);
          auto stage = std::make_unique<core::GroundStage>(p.stage);
          params_ = p;
          stage_ = std::move(stage);
        });
  }

  void onCloud(const sensor_msgs::PointCloud2::ConstPtr& cloud) {
    const ros::WallTime start = ros::WallTime::now();
    ros_glue::StageTimer timer("ground", cloud->header.stamp);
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
    // Deskewed once here: free space and objects receive the deskewed clouds and use the pose at the stamp. Into a
    // member reused from scan to scan (its buffer stays allocated): only the selected points are published.
    const sensor_msgs::PointCloud2* input = cloud.get();
    std::optional<core::PointCloudView> deskewed_view;
    if (params_.stage.deskew) {
      ros_glue::StageTimer deskew_timer("ground.deskew", cloud->header.stamp);
      if (!deskew(*cloud, deskewed_)) return;
      if (deskew_.status == ros_glue::DeskewOutcome::Status::kDeskewed) {
        input = &deskewed_;
        deskewed_view = ros_glue::makeView(*input, &why);
      }
    }
    const core::PointCloudView& points = deskewed_view ? *deskewed_view : *view;
    std::optional<Eigen::Isometry3d> from_tf;
    if (params_.stage.use_tf) {
      from_tf =
          common_->lookup(params_.base_frame, cloud->header.frame_id, cloud->header.stamp, params_.tf_timeout_s, &why);
      if (!from_tf) {
        NODELET_ERROR_THROTTLE(2.0, "cloud on %s dropped: %s", sub_.getTopic().c_str(), why.c_str());
        common_->stats().dropped("no transform");
        return;
      }
    }
    ros_glue::StageTimer segment_timer("ground.segment", cloud->header.stamp);
    try {
      stage_->segment(points, stage_->sensorToBase(from_tf ? &*from_tf : nullptr));
    } catch (const core::Error& e) {
      NODELET_ERROR_THROTTLE(2.0, "cloud on %s dropped: %s", sub_.getTopic().c_str(), e.what());
      common_->stats().dropped(e.what());
      return;
    }
    if (view->count == 0) NODELET_WARN_THROTTLE(5.0, "empty cloud on %s", sub_.getTopic().c_str());
    const auto& st = stage_->stats();
    if (st.non_finite > 0) {
      NODELET_WARN_THROTTLE(10.0, "%zu of %zu points on %s have NaN/inf coordinates and are left out", st.non_finite,
                            view->count, sub_.getTopic().c_str());
    }
    segment_timer.stop();
    ros_glue::StageTimer select_timer("ground.select and publish", cloud->header.stamp);
    // The non-ground cloud first: the Objects nodelet starts on it (its compensated cloud goes on to the free space)
    // while this one selects the ground points.
    const std::vector<uint8_t>& labels = stage_->labels();
    auto nonground = boost::make_shared<sensor_msgs::PointCloud2>();
    ros_glue::selectPoints(*input, labels, static_cast<uint8_t>(core::GroundLabel::kNonGround), *nonground);
    common_->addresses().log("published", nonground_pub_.getTopic(), nonground->header.stamp, nonground.get());
    nonground_pub_.publish(sensor_msgs::PointCloud2::ConstPtr(nonground));
    auto ground = boost::make_shared<sensor_msgs::PointCloud2>();
    ros_glue::selectPoints(*input, labels, static_cast<uint8_t>(core::GroundLabel::kGround), *ground);
    common_->addresses().log("published", ground_pub_.getTopic(), ground->header.stamp, ground.get());
    ground_pub_.publish(sensor_msgs::PointCloud2::ConstPtr(ground));
    if (params_.publish_labelled && labelled_pub_.getNumSubscribers() > 0) {
      auto labelled = boost::make_shared<sensor_msgs::PointCloud2>();
      ros_glue::labelledCloud(*input, labels, *labelled);
      labelled_pub_.publish(sensor_msgs::PointCloud2::ConstPtr(labelled));
    }
    common_->stats().processed((ros::WallTime::now() - start).toSec() * 1e3);
    common_->diagnostics().update();
  }

  /// Deskews @p cloud into @p out (see deskew_.status); false when the frame must be dropped (logged, counted).
  bool deskew(const sensor_msgs::PointCloud2& cloud, sensor_msgs::PointCloud2& out) {
    using Status = ros_glue::DeskewOutcome::Status;
    // The sweep's last pose may arrive just after the cloud (a start-stamped cloud needs stamp + 0.1 s): wait for it,
    // in wall time. tf2's own timeout runs on the ROS clock: with simulated time it could run out while the pose
    // waited in the tf callback queue of a busy manager (the pose was then extrapolated, and the same bag gave
    // LaneGrids a few bits apart from run to run).
    // Woken by the tf feed's next message (not a 1 ms poll: the pose usually comes within microseconds).
    // In the buffer of the cloud's timeline (the pre-jump transforms for a cloud in flight across a bag loop). When
    // tf jumps back during the deskew, once more in the transforms kept from before the jump.
    const ros_glue::TfFeed& feed = common_->tfFeed();
    const uint64_t timeline = feed.timeline();
    std::shared_ptr<const tf2_ros::Buffer> tf = common_->tfAt(cloud.header.stamp);
    auto wait = [&](const ros::Time& latest) {
      ros_glue::StageTimer wait_timer("ground.deskew.wait for the sweep's last pose", cloud.header.stamp);
      using Clock = std::chrono::steady_clock;
      const Clock::time_point until = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                                         std::chrono::duration<double>(params_.tf_timeout_s));
      while (ros::ok()) {
        const uint64_t seen = feed.version();
        if (tf->canTransform(params_.fixed_frame, cloud.header.frame_id, latest)) return;
        if (feed.timeline() != timeline) return;  // tf jumped back: the buffer waited on was cleared (retried below)
        const Clock::time_point now = Clock::now();
        if (now >= until) return;
        feed.waitForNewer(seen, std::min(until, now + std::chrono::milliseconds(10)));  // ros::ok() at least at 100 Hz
      }
    };
    deskew_ = ros_glue::deskewCloud(cloud, *tf, params_.fixed_frame, params_.stage.deskew_pose_step_s,
                                    stage_->deskewer(), out, wait);
    if (deskew_.status == Status::kNoTransform && feed.timeline() != timeline) {
      tf = common_->tfAt(cloud.header.stamp);
      deskew_ = ros_glue::deskewCloud(cloud, *tf, params_.fixed_frame, params_.stage.deskew_pose_step_s,
                                      stage_->deskewer(), out);
      if (deskew_.status == Status::kNoTransform) {
        deskew_.message =
            "in flight when tf jumped back in time (bag loop?), and the transforms kept from before the "
            "jump lack it: " +
            deskew_.message;
      }
    }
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
    s.add("enabled", params_.stage.deskew);
    s.add("fixed frame", params_.fixed_frame);
    s.add("time field", deskew_.time_field.empty() ? std::string("no cloud yet") : deskew_.time_field);
    s.add("frames deskewed", deskewed_frames_);
    s.add("frames without time field", untimed_frames_);
    s.add("frames rejected", rejected_frames_);
    if (!params_.stage.deskew) {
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
  std::unique_ptr<core::GroundStage> stage_;
  std::unique_ptr<ros_glue::LiveParams> live_;
  ros_glue::DeskewOutcome deskew_;     // of the last cloud
  sensor_msgs::PointCloud2 deskewed_;  // the last cloud deskewed (onCloud's scratch)
  std::size_t deskewed_frames_ = 0, untimed_frames_ = 0, rejected_frames_ = 0;
  bool warned_untimed_ = false;
  std::unique_ptr<ros_glue::NodeletCommon> common_;
  ros_glue::LogThrottle log_throttle_;  // per topic and problem: each different problem is reported
  ros::Publisher ground_pub_, nonground_pub_, labelled_pub_;
  ros::Subscriber sub_;
};

}  // namespace interaction_lane_grid

PLUGINLIB_EXPORT_CLASS(interaction_lane_grid::GroundSegmentationNodelet, nodelet::Nodelet)
