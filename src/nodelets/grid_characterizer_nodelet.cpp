// Grid characterizer: on every occupancy grid, characterizes the latest area of interest's cells Free, Occupied,
// Protected, Safety, Hidden or Unknown (sections III-C, IV of the paper) and publishes the LaneGrid. The grid is
// paired with the objects and the field of view of its own scan (equal stamps, waiting briefly for the late one);
// objects from another stamp are moved along their velocity to the grid's stamp.

#include <cmath>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <diagnostic_updater/diagnostic_updater.h>
#include <geometry_msgs/PolygonStamped.h>
#include <nav_msgs/OccupancyGrid.h>
#include <nodelet/nodelet.h>
#include <ros/ros.h>
#include <tf2/utils.h>
#include <tf2_eigen/tf2_eigen.h>
#include <visualization_msgs/MarkerArray.h>
#include <boost/make_shared.hpp>
#include <pluginlib/class_list_macros.hpp>

#include "interaction_lane_grid/AreaOfInterest.h"
#include "interaction_lane_grid/LaneGrid.h"
#include "interaction_lane_grid/LaneMap.h"
#include "interaction_lane_grid/TrackedObjectArray.h"
#include "interaction_lane_grid/core/common/errors.hpp"
#include "interaction_lane_grid/core/grid/scan_assembler.hpp"
#include "interaction_lane_grid/core/pipeline/stages.hpp"
#include "interaction_lane_grid/ros/aoi_conversions.hpp"
#include "interaction_lane_grid/ros/lane_grid_conversions.hpp"
#include "interaction_lane_grid/ros/lane_map_conversions.hpp"
#include "interaction_lane_grid/ros/live_params.hpp"
#include "interaction_lane_grid/ros/message_checks.hpp"
#include "interaction_lane_grid/ros/nodelet_common.hpp"
#include "interaction_lane_grid/ros/object_conversions.hpp"
#include "interaction_lane_grid/ros/stage_params.hpp"
#include "interaction_lane_grid/ros/stage_timeline.hpp"
#include "interaction_lane_grid/ros/tf_lookup.hpp"

namespace interaction_lane_grid {

class GridCharacterizerNodelet : public nodelet::Nodelet {
 public:
  // Markers, timeouts, waiting for the scan's inputs (ROS side); the stage's input tolerance, require_objects and
  // the characterizer's parameters (ros/stage_params.hpp).
  using Params = ros_glue::GridCharacterizerNodeletParams;

 private:
  // Pairs each grid with its own scan's area of interest, objects and field of view (inputs kAoi, kObjects, kFov).
  using Assembler = core::ScanAssembler<nav_msgs::OccupancyGrid::ConstPtr, AreaOfInterest::ConstPtr,
                                        TrackedObjectArray::ConstPtr, geometry_msgs::PolygonStamped::ConstPtr>;
  static constexpr std::size_t kAoi = 0, kObjects = 1, kFov = 2;

  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    try {
      params_ = ros_glue::loadGridCharacterizerParams(pnh);
      stage_ = std::make_unique<core::CharacterizerStage>(params_.stage);
      core::ScanAssemblerParams ap;
      ap.max_wait_ns = static_cast<int64_t>(params_.max_input_wait_s * 1e9);
      assembler_ = std::make_unique<Assembler>(ap);
    } catch (const std::exception& e) {
      NODELET_ERROR("grid_characterizer not started: %s", e.what());
      return;
    }
    grid_pub_ = nh.advertise<LaneGrid>("lane_grid", 5);
    markers_pub_ = nh.advertise<visualization_msgs::MarkerArray>("lane_grid_markers", 1);
    common_ = std::make_unique<ros_glue::NodeletCommon>(nh, pnh, getName(), "grid_characterizer");
    common_->diagnostics().add("lane grid", this, &GridCharacterizerNodelet::diagnose);
    map_sub_ = nh.subscribe("lane_map", 1, &GridCharacterizerNodelet::onMap, this);
    aoi_sub_ = nh.subscribe("area_of_interest", 2, &GridCharacterizerNodelet::onAoi, this);
    fov_sub_ = nh.subscribe("field_of_view", 2, &GridCharacterizerNodelet::onFov, this);
    objects_sub_ = nh.subscribe("objects", 2, &GridCharacterizerNodelet::onObjects, this);
    grid_sub_ = nh.subscribe("occupancy_grid", 2, &GridCharacterizerNodelet::onGrid, this);
    // Live tuning (dynamic_reconfigure), checked by the start-up loader; the hidden space restarts as on a new map.
    // The nodelet's callbacks and timers share one single-threaded queue, so a reconfigure never runs during a grid.
    live_ = std::make_unique<ros_glue::LiveParams>(
        pnh,
        std::vector<ros_glue::LiveParam>{
            {"occupied_threshold", ros_glue::LiveParam::Type::kInt,
             "grid values >= this are occupied evidence (0..100)",
             [this] { return static_cast<double>(params_.stage.core.occupied_threshold); }},
            {"free_threshold", ros_glue::LiveParam::Type::kInt, "grid values <= this are free evidence (0..100)",
             [this] { return static_cast<double>(params_.stage.core.free_threshold); }},
            {"occupied_min_grid_cells", ros_glue::LiveParam::Type::kDouble,
             "occupied area that makes a cell Occupied [grid cells]",
             [this] { return params_.stage.core.occupied_min_grid_cells; }},
            {"free_fraction", ros_glue::LiveParam::Type::kDouble, "free share that makes a cell Free",
             [this] { return params_.stage.core.free_fraction; }},
            {"deceleration", ros_glue::LiveParam::Type::kDouble,
             "road users' braking deceleration for the Safety area [m/s^2]",
             [this] { return params_.stage.core.deceleration; }},
            {"moving_speed", ros_glue::LiveParam::Type::kDouble,
             "speed above which a road user moves (moving_source speed) [m/s]",
             [this] { return params_.stage.core.moving_speed; }}},
        [this](const ros_glue::ParamSource& src) {
          Params p = ros_glue::loadGridCharacterizerParams(src);
          auto stage = std::make_unique<core::CharacterizerStage>(p.stage);
          params_.stage = p.stage;  // the stage's parameters only: the timers and the assembler keep theirs
          stage_ = std::move(stage);
        });
    if (params_.grid_timeout_s > 0.0) {
      // Wall time: with simulated time a dead player stops /clock too, and a ROS-time timer would never fire.
      // Checked six times per timeout, so the status comes at most 1/6 of a timeout late.
      watchdog_ = nh.createWallTimer(ros::WallDuration(params_.grid_timeout_s / 6.0),
                                     &GridCharacterizerNodelet::onWatchdog, this);
    }
    if (params_.max_input_wait_s > 0.0) {
      // Releases grids whose scan's objects never came; a quarter of the wait keeps the overshoot small.
      wait_timer_ = nh.createWallTimer(ros::WallDuration(params_.max_input_wait_s / 4.0),
                                       &GridCharacterizerNodelet::onWaitTimer, this);
    }
  }

  void onMap(const LaneMap::ConstPtr& msg) {
    if (msg->status == LaneMap::FAILED) {
      NODELET_WARN("lane map from %s is unusable: %s", msg->source.c_str(), msg->status_message.c_str());
      return;
    }
    if (const auto bad = ros_glue::checkLaneMap(*msg)) {
      NODELET_ERROR("lane map %s on %s rejected (the previous one is kept): %s", msg->source.c_str(),
                    map_sub_.getTopic().c_str(), bad->c_str());
      return;
    }
    try {
      auto m = std::make_shared<const core::LaneMap>(ros_glue::fromMsg(*msg));
      std::lock_guard<std::mutex> lock(mutex_);
      // A local map cut from the same load around another place (lane_map_local) is the same map where the AOI is:
      // the hidden space keeps its state. Any other map restarts it.
      const bool same_load = map_ && msg->load_id != 0 && msg->load_id == map_load_id_ && msg->source == map_source_;
      map_ = std::move(m);
      map_load_id_ = msg->load_id;
      map_source_ = msg->source;
      if (!same_load) stage_->mapChanged();
      if (msg->local_radius > 0.0) {
        NODELET_INFO_THROTTLE(30.0, "lane map %s around (%.1f, %.1f): %zu lanes", msg->source.c_str(),
                              msg->local_centre.x, msg->local_centre.y, map_->size());
      } else {
        NODELET_INFO("lane map %s: %zu lanes", msg->source.c_str(), map_->size());
      }
    } catch (const std::exception& e) {
      NODELET_ERROR("lane map %s rejected (the previous one is kept): %s", msg->source.c_str(), e.what());
    }
  }
  void onAoi(const AreaOfInterest::ConstPtr& msg) {
    ros_glue::StageTimer("characterizer.aoi in", msg->header.stamp).stop();
    if (!usable(*msg, aoi_sub_, ros_glue::checkAreaOfInterest(*msg))) return;
    std::lock_guard<std::mutex> lock(mutex_);
    last_aoi_wall_ = ros::WallTime::now();
    aoi_msg_ = msg;  // the latest, for the watchdog's frame
    remember(recent_aoi_stamps_, msg->header.stamp);
    process(assembler_->add<kAoi>(static_cast<int64_t>(msg->header.stamp.toNSec()), msg, wallNs()));
  }
  void onFov(const geometry_msgs::PolygonStamped::ConstPtr& msg) {
    ros_glue::StageTimer("characterizer.fov in", msg->header.stamp).stop();
    if (!usable(*msg, fov_sub_, ros_glue::checkPolygon(msg->polygon, "polygon"))) return;
    std::lock_guard<std::mutex> lock(mutex_);
    last_fov_wall_ = ros::WallTime::now();
    process(assembler_->add<kFov>(static_cast<int64_t>(msg->header.stamp.toNSec()), msg, wallNs()));
  }
  void onObjects(const TrackedObjectArray::ConstPtr& msg) {
    ros_glue::StageTimer("characterizer.objects in", msg->header.stamp).stop();
    if (!usable(*msg, objects_sub_, ros_glue::checkObjects(*msg))) return;
    std::lock_guard<std::mutex> lock(mutex_);
    last_objects_wall_ = ros::WallTime::now();
    process(assembler_->add<kObjects>(static_cast<int64_t>(msg->header.stamp.toNSec()), msg, wallNs()));
  }

  // A message whose stamp or content is bad is dropped (the latest good one stays); says why, naming the topic.
  template <typename M>
  bool usable(const M& msg, const ros::Subscriber& sub, std::optional<std::string> bad) {
    if (!bad) bad = ros_glue::checkStamp(msg.header.stamp, ros::Time::now(), params_.max_stamp_skew_s);
    if (!bad) return true;
    if (log_throttle_.allow(sub.getTopic(), *bad)) {
      NODELET_ERROR("message on %s dropped: %s", sub.getTopic().c_str(), bad->c_str());
    }
    std::lock_guard<std::mutex> lock(mutex_);
    ++rejected_inputs_;
    return false;
  }

  // Latest input not older (or newer) than the tolerance around the grid's stamp.
  template <typename M>
  bool fresh(const M& msg, const ros::Time& stamp, double* age) const {
    if (!msg) return false;
    *age = ros_glue::secondsBetween(stamp, msg->header.stamp);
    return std::abs(*age) <= params_.stage.input_tolerance_s;
  }

  void onGrid(const nav_msgs::OccupancyGrid::ConstPtr& grid) {
    ros_glue::StageTimer("characterizer.grid in", grid->header.stamp).stop();
    common_->addresses().log("received", grid_sub_.getTopic(), grid->header.stamp, grid.get());
    // Bad grids are dropped with a reason; nothing already received is lost.
    auto bad = ros_glue::checkOccupancyGrid(*grid);
    if (!bad) bad = ros_glue::checkStamp(grid->header.stamp, ros::Time::now(), params_.max_stamp_skew_s);
    std::lock_guard<std::mutex> lock(mutex_);
    last_grid_wall_ = ros::WallTime::now();
    if (bad) {
      if (log_throttle_.allow(grid_sub_.getTopic(), *bad)) {
        NODELET_ERROR("occupancy grid on %s dropped: %s", grid_sub_.getTopic().c_str(), bad->c_str());
      }
      ++dropped_;
      return;
    }
    if (grid->header.stamp < last_grid_stamp_) {
      // Time went back (a bag looping): inputs of the old timeline must not pair with the new one.
      NODELET_WARN("time went back on %s: pending inputs cleared", grid_sub_.getTopic().c_str());
      process(assembler_->flush(wallNs()));
      assembler_->clear();
    }
    last_grid_stamp_ = grid->header.stamp;
    remember(recent_grid_stamps_, grid->header.stamp);
    // Wait only for inputs that someone produces now, so that a stack without objects is not slowed down; for the
    // AOI only when the lane-map server follows the scans (its stamps are the scans'), not on its own timer. A
    // connected publisher that has sent nothing yet is waited for in the first kStartupWaitS after the first grid:
    // at start-up the stages' first scans race each other (the free space and the objects run side by side), and
    // the first grid often comes before the first objects; later only a live one is, so that a publisher that
    // never sends does not hold every grid.
    const ros::WallTime now = ros::WallTime::now();
    if (first_grid_wall_.isZero()) first_grid_wall_ = now;
    auto alive = [&](const ros::Subscriber& sub, const ros::WallTime& last) {
      if (!params_.wait_for_same_scan || sub.getNumPublishers() == 0) return false;
      if (last.isZero()) return (now - first_grid_wall_).toSec() < kStartupWaitS;
      return (now - last).toSec() < 2.0;
    };
    bool aoi_follows_scans = false;
    for (const auto& a : recent_aoi_stamps_)
      for (const auto& g : recent_grid_stamps_) aoi_follows_scans = aoi_follows_scans || a == g;
    assembler_->expect({alive(aoi_sub_, last_aoi_wall_) && aoi_follows_scans, alive(objects_sub_, last_objects_wall_),
                        alive(fov_sub_, last_fov_wall_)});
    process(assembler_->addGrid(static_cast<int64_t>(grid->header.stamp.toNSec()), grid, wallNs()));
  }

  void onWaitTimer(const ros::WallTimerEvent&) {
    std::lock_guard<std::mutex> lock(mutex_);
    process(assembler_->expire(wallNs()));
  }

  static void remember(std::deque<ros::Time>& d, const ros::Time& t) {
    d.push_back(t);
    if (d.size() > 10) d.pop_front();
  }

  static int64_t wallNs() { return static_cast<int64_t>(ros::WallTime::now().toNSec()); }

  // Caller holds mutex_.
  void process(const std::vector<Assembler::Scan>& scans) {
    for (const auto& s : scans) characterize(s);
  }

  void characterize(const Assembler::Scan& scan) {
    const ros::WallTime start = ros::WallTime::now();
    const nav_msgs::OccupancyGrid::ConstPtr& grid = scan.grid;
    ros_glue::StageTimer timer("characterizer", grid->header.stamp);
    const auto& aoi_in = std::get<kAoi>(scan.inputs);
    const auto& objects_in = std::get<kObjects>(scan.inputs);
    const auto& fov_in = std::get<kFov>(scan.inputs);
    const AreaOfInterest::ConstPtr aoi_msg = aoi_in.value.value_or(nullptr);
    const TrackedObjectArray::ConstPtr objects_msg = objects_in.value.value_or(nullptr);
    const geometry_msgs::PolygonStamped::ConstPtr fov_msg = fov_in.value.value_or(nullptr);
    auto out = boost::make_shared<LaneGrid>();
    out->input_wait = static_cast<double>(scan.waited_ns) * 1e-9;
    out->aoi_same_scan = aoi_in.exact;
    out->objects_same_scan = objects_in.exact;
    out->fov_same_scan = fov_in.exact;
    if (scan.waited_ns > 0) ++waited_;
    if (objects_msg && !objects_in.exact) ++other_scan_objects_;
    out->header.stamp = grid->header.stamp;
    out->header.frame_id = grid->header.frame_id;
    const ros::Time stamp = grid->header.stamp;
    double aoi_age = 0.0, fov_age = 0.0, obj_age = 0.0;
    std::vector<std::string> missing;
    const bool have_aoi = fresh(aoi_msg, stamp, &aoi_age);
    const bool have_fov = fresh(fov_msg, stamp, &fov_age);
    const bool have_objects = fresh(objects_msg, stamp, &obj_age);
    if (!map_) missing.push_back("lane_map");
    if (!have_aoi) missing.push_back("area_of_interest");
    if (!have_fov) missing.push_back("field_of_view");
    if (!have_objects) missing.push_back("objects");
    out->aoi_age = aoi_age;
    out->fov_age = fov_age;
    out->objects_age = obj_age;
    out->missing = missing;
    if (!map_ || !have_aoi || (params_.stage.require_objects && !have_objects)) {
      out->status = LaneGrid::NO_OUTPUT;
      out->status_message = "missing: " + join(missing);
      NODELET_WARN_THROTTLE(5.0, "lane grid not computed, %s", out->status_message.c_str());
      publish(out, start);
      return;
    }
    const std::string frame = grid->header.frame_id;
    core::Ring2 fov;
    if (have_fov && !toFrame(*fov_msg, frame, fov)) {
      out->missing.push_back("tf(field_of_view)");
    }
    std::vector<core::TrackedObject> objects;
    if (have_objects) {
      objects = ros_glue::fromMsg(*objects_msg);
      if (!objectsToFrame(objects_msg->header, frame, objects)) {
        objects.clear();
        out->missing.push_back("tf(objects)");
      }
      // Another scan's (or another detector's) objects: where they are at the grid's stamp, at constant velocity.
      if (!objects_in.exact) core::predictObjects(objects, obj_age);
    }
    if (aoi_msg->header.frame_id != frame) {
      NODELET_ERROR_THROTTLE(2.0, "area of interest in frame '%s' but grid in '%s': both must be the map frame",
                             aoi_msg->header.frame_id.c_str(), frame.c_str());
      out->status = LaneGrid::NO_OUTPUT;
      out->status_message = "AOI and grid frames differ";
      publish(out, start);
      return;
    }
    core::GridView view;
    view.data = grid->data.data();
    view.width = static_cast<int>(grid->info.width);
    view.height = static_cast<int>(grid->info.height);
    view.resolution = grid->info.resolution;
    view.origin = core::Point2(grid->info.origin.position.x, grid->info.origin.position.y);
    const core::AreaOfInterest aoi = ros_glue::fromMsg(*aoi_msg);
    try {
      const core::LaneGridResult r =
          stage_->characterize(*map_, aoi, view, fov, objects, static_cast<int64_t>(stamp.toNSec()));
      ros_glue::toMsg(r, aoi, *out);
    } catch (const core::Error& e) {
      NODELET_ERROR_THROTTLE(2.0, "characterization of the grid on %s failed, frame dropped: %s",
                             grid_sub_.getTopic().c_str(), e.what());
      ++dropped_;
      return;
    }
    const bool covers_path = core::CharacterizerStage::coversPath(aoi);
    out->status = out->missing.empty() && covers_path ? LaneGrid::OK : LaneGrid::DEGRADED;
    out->status_message = out->missing.empty() ? "ok" : "degraded, missing: " + join(out->missing);
    if (!covers_path) {
      // A best-effort AOI (no route, the ego off it, ...): the grid does not cover the intended path.
      out->status_message = (out->missing.empty() ? std::string("degraded") : out->status_message) +
                            ", area of interest " + core::toString(aoi.status) + ": " + aoi.message;
    }
    if (out->status != LaneGrid::OK) NODELET_WARN_THROTTLE(5.0, "lane grid %s", out->status_message.c_str());
    publish(out, start);
  }

  // No grid for a while (no scans, no transform, the front end down): say so rather than stay silent.
  void onWatchdog(const ros::WallTimerEvent&) {
    std::lock_guard<std::mutex> lock(mutex_);
    const ros::WallTime now = ros::WallTime::now();
    if (last_grid_wall_.isZero() || (now - last_grid_wall_).toSec() < params_.grid_timeout_s) return;
    auto out = boost::make_shared<LaneGrid>();
    out->header.stamp = ros::Time::now();  // with simulated time, frozen at the last /clock
    out->header.frame_id = aoi_msg_ ? aoi_msg_->header.frame_id : std::string();
    out->status = LaneGrid::NO_OUTPUT;
    out->missing = {"occupancy_grid"};
    out->status_message = "missing: occupancy_grid (none for " + std::to_string((now - last_grid_wall_).toSec()) +
                          " s wall time on " + grid_sub_.getTopic() + ")";
    NODELET_WARN_THROTTLE(2.0, "lane grid: %s", out->status_message.c_str());
    publish(out, ros::WallTime::now());
  }

  void publish(const boost::shared_ptr<LaneGrid>& out, const ros::WallTime& start) {
    last_status_ = out->status_message;
    last_ms_ = (ros::WallTime::now() - start).toSec() * 1e3;
    ++published_;
    grid_pub_.publish(out);
    if (markers_pub_.getNumSubscribers() > 0) {
      markers_pub_.publish(
          boost::make_shared<visualization_msgs::MarkerArray>(ros_glue::laneGridMarkers(*out, params_.marker_alpha)));
    }
    common_->diagnostics().update();
  }

  static std::string join(const std::vector<std::string>& v) {
    std::string s;
    for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
    return s;
  }

  bool lookup(const std::string& target, const std_msgs::Header& h, Eigen::Isometry3d* T) {
    // No frame: take it as the target frame (detectors that leave it empty).
    std::string why;
    const auto found = common_->lookup(target, h.frame_id.empty() ? target : h.frame_id, h.stamp, 0.05, &why);
    if (!found) {
      NODELET_WARN_THROTTLE(2.0, "%s", why.c_str());
      return false;
    }
    *T = *found;
    return true;
  }

  bool toFrame(const geometry_msgs::PolygonStamped& poly, const std::string& frame, core::Ring2& out) {
    Eigen::Isometry3d T;
    if (!lookup(frame, poly.header, &T)) return false;
    out.clear();
    for (const auto& p : poly.polygon.points) {
      const Eigen::Vector3d q = T * Eigen::Vector3d(p.x, p.y, p.z);
      out.emplace_back(q.x(), q.y());
    }
    return true;
  }

  bool objectsToFrame(const std_msgs::Header& h, const std::string& frame, std::vector<core::TrackedObject>& objects) {
    Eigen::Isometry3d T;
    if (!lookup(frame, h, &T)) return false;
    if (T.isApprox(Eigen::Isometry3d::Identity())) return true;
    const double dyaw = std::atan2(T.rotation()(1, 0), T.rotation()(0, 0));
    for (auto& o : objects) {
      const Eigen::Vector3d c = T * Eigen::Vector3d(o.box.centre.x(), o.box.centre.y(), o.z_bottom);
      o.box.centre = core::Point2(c.x(), c.y());
      o.box.yaw += dyaw;
      o.velocity = T.rotation().topLeftCorner<2, 2>() * o.velocity;
    }
    return true;
  }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& s) {
    s.summary(last_status_ == "ok" ? diagnostic_msgs::DiagnosticStatus::OK : diagnostic_msgs::DiagnosticStatus::WARN,
              last_status_);
    s.add("published", published_);
    s.add("dropped grids", dropped_);
    s.add("rejected inputs", rejected_inputs_);
    s.add("grids that waited for their scan's inputs", waited_);
    s.add("grids with another scan's objects (predicted)", other_scan_objects_);
    s.add("last processing time [ms]", last_ms_);
  }

  Params params_;
  std::unique_ptr<core::CharacterizerStage> stage_;
  std::unique_ptr<ros_glue::LiveParams> live_;
  std::mutex mutex_;
  std::shared_ptr<const core::LaneMap> map_;
  uint64_t map_load_id_ = 0;  // LaneMap::load_id of map_
  std::string map_source_;
  AreaOfInterest::ConstPtr aoi_msg_;
  std::unique_ptr<Assembler> assembler_;
  ros::WallTime last_aoi_wall_, last_objects_wall_, last_fov_wall_;  // wall time each input last arrived
  ros::WallTime first_grid_wall_;                                    // wall time of the first grid
  static constexpr double kStartupWaitS = 2.0;  // [s] of wall time: inputs never seen yet are waited for
  std::deque<ros::Time> recent_aoi_stamps_, recent_grid_stamps_;  // does the AOI follow the scans?
  ros::Time last_grid_stamp_;
  ros::WallTimer wait_timer_;
  std::string last_status_ = "no grid yet";
  ros::WallTime last_grid_wall_;  // wall time the last grid arrived
  ros::WallTimer watchdog_;
  double last_ms_ = 0.0;
  uint64_t published_ = 0, dropped_ = 0, rejected_inputs_ = 0, waited_ = 0, other_scan_objects_ = 0;
  std::unique_ptr<ros_glue::NodeletCommon> common_;
  ros_glue::LogThrottle log_throttle_;  // per topic and problem: each different problem is reported
  ros::Publisher grid_pub_, markers_pub_;
  ros::Subscriber map_sub_, aoi_sub_, fov_sub_, objects_sub_, grid_sub_;
};

}  // namespace interaction_lane_grid

PLUGINLIB_EXPORT_CLASS(interaction_lane_grid::GridCharacterizerNodelet, nodelet::Nodelet)
