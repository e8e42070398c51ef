#pragma once

/// @file
/// The stages of the lane-grid pipeline, one per nodelet, with core types in and out: what each nodelet does with
/// its inputs once they are checked and its poses are looked up, and the parameters that shape it. The nodelets wrap
/// one stage each (message checks, tf, topics, diagnostics); core::Pipeline (pipeline.hpp) runs all five in order
/// for one scan, as offline_lane_grid does. Adding a parameter to a stage: a field in its Params here (or in the core
/// Params struct it holds) and one line in its loader (src/ros/stage_params.cpp), which the nodelet and the offline
/// tool share. Units: metres, radians, seconds, nanoseconds for stamps.

#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Geometry>

#include "interaction_lane_grid/core/aoi/area_of_interest.hpp"
#include "interaction_lane_grid/core/grid/lane_grid.hpp"
#include "interaction_lane_grid/core/map/route_follower.hpp"
#include "interaction_lane_grid/core/perception/clustering.hpp"
#include "interaction_lane_grid/core/perception/deskew.hpp"
#include "interaction_lane_grid/core/perception/free_space.hpp"
#include "interaction_lane_grid/core/perception/ground_segmentation.hpp"
#include "interaction_lane_grid/core/perception/point_cloud_view.hpp"
#include "interaction_lane_grid/core/perception/road_user_motion.hpp"
#include "interaction_lane_grid/core/perception/tracking.hpp"

namespace interaction_lane_grid {
namespace core {

// ---------------------------------------------------------------- ground segmentation (GroundSegmentation nodelet)

/// Parameters of the ground-segmentation stage.
struct GroundStageParams {
  bool use_tf = true;  ///< gravity and mounting from tf; false: core.sensorToBase() (the mount parameters)
  /// Motion compensation (core/perception/deskew.hpp) of clouds with a per-point time field, to their stamp, with the
  /// sensor's pose in the fixed frame sampled every deskew_pose_step_s over the sweep; the road users' own motion is
  /// compensated by the objects stage (ObjectsStageParams::road_user_motion, docs/deskew.md).
  bool deskew = true;
  double deskew_pose_step_s = 0.01;  ///< [s], [0.001, 0.1]
  DeskewParams deskew_core;          ///< max_time_span_s [s], (0, 2]; time_step_s [s], (0, 0.01]
  GroundSegmentationParams core;
  /// @throws InvalidArgument naming the bad field.
  void validate() const;
};

/// Splits a (deskewed) cloud into ground and non-ground points.
class GroundStage {
 public:
  /// @throws InvalidArgument for invalid params.
  explicit GroundStage(const GroundStageParams& params = {});
  const GroundStageParams& params() const { return params_; }
  /// The sensor's pose in the base frame: @p from_tf when use_tf (it must then be given), else the mount's.
  /// @throws InvalidArgument when use_tf and @p from_tf is null.
  Eigen::Isometry3d sensorToBase(const Eigen::Isometry3d* from_tf) const;
  /// One label per point of @p cloud (GroundLabel). @throws core::Error on bad input (GroundSegmenter::segment).
  const std::vector<uint8_t>& segment(const PointCloudView& cloud, const Eigen::Isometry3d& sensor_to_base);
  const std::vector<uint8_t>& labels() const { return labels_; }
  const GroundSegmentationStats& stats() const { return segmenter_.stats(); }
  Deskewer& deskewer() { return deskewer_; }

 private:
  GroundStageParams params_;
  GroundSegmenter segmenter_;
  Deskewer deskewer_;
  std::vector<uint8_t> labels_;
};

// ---------------------------------------------------------------- free space (FreeSpace nodelet)

/// Parameters of the free-space stage.
struct FreeSpaceStageParams {
  FreeSpaceParams core;
  /// The field of view follows the sweep (FreeSpaceEstimator::update with the sensor's poses over the sweep,
  /// docs/field_of_view.md): for deskewed clouds only (GroundStageParams::deskew; a raw cloud's rays all start at
  /// the stamp pose).
  bool fov_follows_sweep = true;
  double sweep_pose_step_s = 0.01;  ///< The sweep's poses at most this far apart [s], [0.001, 0.1] (as deskew's).
  /// @throws InvalidArgument naming the bad field.
  void validate() const;
};

/// The occupancy grid, free-space polygon and field of view of one scan's ground / non-ground clouds.
class FreeSpaceStage {
 public:
  explicit FreeSpaceStage(const FreeSpaceStageParams& params = {});
  const FreeSpaceStageParams& params() const { return params_; }
  /// The times [s after the stamp] at which update() wants the sensor's pose for @p ground (poseKnotTimes of its
  /// points' span, sweep_pose_step_s apart); empty when the FOV does not follow the sweep (off, no time field,
  /// unusable times): then update() takes no poses.
  std::vector<double> sweepPoseTimes(const PointCloudView& ground) const;
  /// @p sweep: the sensor's poses at sweepPoseTimes(ground) (empty: the FOV about the stamp pose).
  /// @throws core::Error on bad input (FreeSpaceEstimator::update).
  void update(const PointCloudView& obstacles, const PointCloudView& ground, const Eigen::Isometry3d& sensor_in_fixed,
              int64_t stamp_ns, const std::vector<PoseKnot>& sweep = {}) {
    estimator_.update(obstacles, ground, sensor_in_fixed, stamp_ns, sweep);
  }
  /// Time went back (a bag looping): the temporal state restarts.
  void reset() { estimator_.reset(); }
  const FreeSpaceEstimator& estimator() const { return estimator_; }
  /// The grid as the characterizer reads it (cells, size, resolution, origin; valid until the next update()).
  GridView gridView() const;

 private:
  FreeSpaceStageParams params_;
  FreeSpaceEstimator estimator_;
};

// ---------------------------------------------------------------- objects (Objects nodelet)

/// Parameters of the objects stage.
struct ObjectsStageParams {
  ClusteringParams clustering;
  TrackingParams tracking;
  /// Road users' own motion during the sweep (road_user_motion.hpp): the points of moving tracks are moved to the
  /// stamp before clustering, and the free space takes the compensated cloud (compensated()).
  RoadUserMotionParams road_user_motion;
  /// @throws InvalidArgument naming the bad field.
  void validate() const {
    clustering.validate();
    tracking.validate();
    road_user_motion.validate();
  }
};

/// Clusters one scan's non-ground points into road users and tracks them. With a per-point time field the points
/// of the road users that moved at the previous scan are first moved back to the stamp with their tracks' velocity
/// (predicted to this stamp): the cloud the free space takes (compensated()).
class ObjectsStage {
 public:
  explicit ObjectsStage(const ObjectsStageParams& params = {});
  const ObjectsStageParams& params() const { return params_; }
  /// New parameters from the next update() on, the tracks kept (live tuning). @throws InvalidArgument if invalid.
  void setParams(const ObjectsStageParams& params);
  /// compensate() then track(). @throws core::Error on bad input.
  TrackerReport update(const PointCloudView& nonground, const SweepPose& pose, int64_t stamp_ns) {
    compensate(nonground, pose, stamp_ns);
    return track(pose, stamp_ns);
  }
  /// The first half of update(): the moving road users' points of @p nonground moved to the stamp (compensated()).
  /// It needs only the previous scan's tracks, so the free space can take the result while track() runs.
  /// @throws core::Error on bad input.
  const PointCloudView& compensate(const PointCloudView& nonground, const SweepPose& pose, int64_t stamp_ns);
  /// The second half: clusters compensated() and tracks the clusters. @throws core::Error on bad input.
  TrackerReport track(const SweepPose& pose, int64_t stamp_ns);
  /// Moves the compensated copy out (empty when no point moved, compensated() then views the input), for a
  /// message that must outlive the next compensate(): compensated() goes on viewing the same bytes, now the caller's,
  /// which must keep them, unchanged, until track() has run.
  std::vector<uint8_t> releaseCompensatedBytes() {
    std::vector<uint8_t> out;
    if (compensated_.data == compensated_bytes_.data() && !compensated_bytes_.empty()) out.swap(compensated_bytes_);
    return out;
  }
  const std::vector<TrackedObject>& objects() const { return tracker_.objects(); }
  /// The last update()'s non-ground cloud with the moving road users' points at the stamp: a view of this stage's
  /// copy when a point moved, else the update's input itself (valid while that is).
  const PointCloudView& compensated() const { return compensated_; }
  const RoadUserMotionStats& motionStats() const { return motion_stats_; }

 private:
  ObjectsStageParams params_;
  Clusterer clusterer_;
  Tracker tracker_;
  PointCloudView compensated_;
  RoadUserMotionStats motion_stats_;
  std::vector<TrackedObject> predicted_;
  std::vector<uint8_t> compensated_bytes_;
  bool has_stamp_ = false;
  int64_t last_stamp_ns_ = 0;
};

// ---------------------------------------------------------------- route and area of interest (LaneMapServer nodelet)

/// Parameters of the route stage: route following (routing, matching the ego to a lane) and the area of interest.
struct RouteStageParams {
  LaneId goal_lane = 0;  ///< 0: no goal until setGoal() / setRoute()
  RouteFollowerParams follower;
  AoiParams aoi;
  /// @throws InvalidArgument naming the bad field.
  void validate() const {
    follower.validate();
    aoi.validate();
  }
};

/// The ego's route to its goal, followed pose by pose, and the area of interest around it.
class RouteStage {
 public:
  explicit RouteStage(const RouteStageParams& params = {});
  const RouteStageParams& params() const { return params_; }
  void setGoal(LaneId lane) { follower_.setGoal(lane); }
  void setRoute(Route route) { follower_.setRoute(std::move(route)); }
  /// A mission planner's route (lane ids in driving order) checked for connectivity with this stage's routing.
  std::optional<Route> routeFromLanes(const LaneMap& map, const std::vector<LaneId>& lanes, RouteFailure* why) const;
  /// The ego at @p ego [m] with heading @p yaw [rad] at @p stamp_s [s]: its speed from the previous pose (for the
  /// AOI's time horizon), its lane, the passed route steps dropped, re-planned when it left the route.
  RouteFollower::Result update(const LaneMap& map, const Point2& ego, double yaw, double stamp_s);
  /// The area of interest at the last update()'s pose (without a route: the lanes ahead, status NO_ROUTE).
  AreaOfInterest areaOfInterest(const LaneMap& map) const;
  const RouteFollower& follower() const { return follower_; }
  double egoSpeed() const { return ego_speed_; }

 private:
  RouteStageParams params_;
  RouteFollower follower_;
  bool have_ego_ = false;
  Point2 ego_xy_{0.0, 0.0};
  double ego_yaw_ = 0.0, ego_stamp_s_ = 0.0, ego_speed_ = 0.0;
};

// ---------------------------------------------------------------- characterizer (GridCharacterizer nodelet)

/// Parameters of the characterizer stage.
struct CharacterizerStageParams {
  double input_tolerance_s = 0.25;  ///< inputs older than this relative to the grid's stamp are missing [s]
  bool require_objects = false;     ///< without objects the grid is still characterized (status DEGRADED)
  CharacterizerParams core;
  /// @throws InvalidArgument naming the bad field.
  void validate() const { core.validate(); }
};

/// Characterizes the AOI's cells from one scan's grid, field of view and objects.
class CharacterizerStage {
 public:
  explicit CharacterizerStage(const CharacterizerStageParams& params = {});
  const CharacterizerStageParams& params() const { return params_; }
  /// @throws core::Error on bad input (LaneGridCharacterizer::characterize).
  LaneGridResult characterize(const LaneMap& map, const AreaOfInterest& aoi, const GridView& grid, const Ring2& fov,
                              const std::vector<TrackedObject>& objects, int64_t stamp_ns) {
    return characterizer_.characterize(map, aoi, grid, fov, objects, stamp_ns);
  }
  /// A new map: the hidden space restarts.
  void mapChanged() { characterizer_.mapChanged(); }
  const LaneGridCharacterizer& characterizer() const { return characterizer_; }
  /// Whether a LaneGrid made on `aoi` covers the intended path, so that it may be OK: the AOI is Ok, or the path
  /// stops before the horizon because the route does (the goal is near). Otherwise the AOI is best effort (no
  /// route, the ego off the route or off the map, a route lane not in the map, a degenerate lane) and the LaneGrid
  /// is DEGRADED: the one rule of the nodelet and of offline_lane_grid.
  static bool coversPath(const AreaOfInterest& aoi) {
    return aoi.status == AoiStatus::Ok || aoi.status == AoiStatus::RouteShorterThanHorizon;
  }

 private:
  CharacterizerStageParams params_;
  LaneGridCharacterizer characterizer_;
};

}  // namespace core
}  // namespace interaction_lane_grid
