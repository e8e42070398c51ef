#include "interaction_lane_grid/core/pipeline/stages.hpp"

#include <string>
#include <utility>

#include "interaction_lane_grid/core/common/errors.hpp"

namespace interaction_lane_grid {
namespace core {

void GroundStageParams::validate() const {
  if (!(deskew_pose_step_s >= 0.001 && deskew_pose_step_s <= 0.1)) {
    throw InvalidArgument("GroundStageParams.deskew_pose_step_s = " + std::to_string(deskew_pose_step_s) +
                          " must be in [0.001, 0.1] s");
  }
  deskew_core.validate();
  core.validate();
}

GroundStage::GroundStage(const GroundStageParams& params)
    : params_((params.validate(), params)), segmenter_(params.core), deskewer_(params.deskew_core) {}

Eigen::Isometry3d GroundStage::sensorToBase(const Eigen::Isometry3d* from_tf) const {
  if (!params_.use_tf) return params_.core.sensorToBase();
  if (from_tf == nullptr) throw InvalidArgument("GroundStage::sensorToBase: use_tf is set but no transform was given");
  return *from_tf;
}

const std::vector<uint8_t>& GroundStage::segment(const PointCloudView& cloud, const Eigen::Isometry3d& sensor_to_base) {
  segmenter_.segment(cloud, sensor_to_base, labels_);
  return labels_;
}

void FreeSpaceStageParams::validate() const {
  core.validate();
  if (!(sweep_pose_step_s >= 0.001 && sweep_pose_step_s <= 0.1)) {
    throw InvalidArgument("FreeSpaceStageParams.sweep_pose_step_s must be in [0.001, 0.1] s, got " +
                          std::to_string(sweep_pose_step_s));
  }
}

FreeSpaceStage::FreeSpaceStage(const FreeSpaceStageParams& params) : params_(params), estimator_(params.core) {
  params_.validate();
}

std::vector<double> FreeSpaceStage::sweepPoseTimes(const PointCloudView& ground) const {
  if (!params_.fov_follows_sweep || !ground.hasTime() || ground.count == 0) return {};
  const PointTimeSpan span = measurePointTimes(ground);
  if (span.timed == 0 || checkPointTimes(span, DeskewParams())) return {};
  return poseKnotTimes(span, params_.sweep_pose_step_s);
}

GridView FreeSpaceStage::gridView() const {
  const LocalOccupancyGrid& g = estimator_.grid();
  GridView v;
  v.data = g.cells.data();
  v.width = static_cast<int>(g.width);
  v.height = static_cast<int>(g.height);
  v.resolution = g.resolution_m;
  v.origin = Point2(g.origin_x_m, g.origin_y_m);
  return v;
}

ObjectsStage::ObjectsStage(const ObjectsStageParams& params)
    : params_((params.validate(), params)), clusterer_(params.clustering), tracker_(params.tracking) {}

void ObjectsStage::setParams(const ObjectsStageParams& params) {
  params.validate();
  Clusterer clusterer(params.clustering);
  tracker_.setParams(params.tracking);
  clusterer_ = std::move(clusterer);
  params_ = params;
}

const PointCloudView& ObjectsStage::compensate(const PointCloudView& nonground, const SweepPose& pose,
                                               int64_t stamp_ns) {
  // The tracks of the previous scan, predicted to this stamp, move their road users' points to it; the tracker resets
  // on a step back in time or a gap (then nothing is compensated).
  compensated_ = nonground;
  motion_stats_ = RoadUserMotionStats();
  const int64_t dt_ns = stamp_ns - last_stamp_ns_;
  if (has_stamp_ && dt_ns >= 0 && dt_ns <= params_.tracking.max_time_gap_ns) {
    predicted_ = tracker_.objects();
    predictObjects(predicted_, 1e-9 * static_cast<double>(dt_ns));
    compensated_ = compensateRoadUserMotion(nonground, predicted_, pose.sensor_in_fixed, params_.road_user_motion,
                                            compensated_bytes_, &motion_stats_);
  }
  return compensated_;
}

TrackerReport ObjectsStage::track(const SweepPose& pose, int64_t stamp_ns) {
  const ClusteringResult& r = clusterer_.cluster(compensated_, pose);
  const TrackerReport report = tracker_.update(stamp_ns, r.objects);
  has_stamp_ = true;
  last_stamp_ns_ = stamp_ns;
  return report;
}

RouteStage::RouteStage(const RouteStageParams& params)
    : params_((params.validate(), params)), follower_(params.follower) {
  if (params_.goal_lane != 0) follower_.setGoal(params_.goal_lane);
}

std::optional<Route> RouteStage::routeFromLanes(const LaneMap& map, const std::vector<LaneId>& lanes,
                                                RouteFailure* why) const {
  return core::routeFromLanes(map, lanes, params_.follower.routing, 0.0, why);
}

RouteFollower::Result RouteStage::update(const LaneMap& map, const Point2& ego, double yaw, double stamp_s) {
  // Ego speed from successive poses: the AOI's optional time horizon and its VRU horizons use it.
  if (have_ego_ && stamp_s > ego_stamp_s_ + 1e-3) {
    ego_speed_ = (ego - ego_xy_).norm() / (stamp_s - ego_stamp_s_);
  } else if (have_ego_ && stamp_s < ego_stamp_s_) {
    ego_speed_ = 0.0;  // time went backwards (bag loop)
  }
  have_ego_ = true;
  ego_xy_ = ego;
  ego_yaw_ = yaw;
  ego_stamp_s_ = stamp_s;
  return follower_.update(map, ego, yaw);
}

AreaOfInterest RouteStage::areaOfInterest(const LaneMap& map) const {
  static const Route kNoRoute;
  const auto& route = follower_.route();
  const auto& lane = follower_.egoLane();
  return computeAreaOfInterest(map, route ? *route : kNoRoute, ego_xy_, ego_yaw_, ego_speed_, params_.aoi,
                               lane ? &*lane : nullptr);
}

CharacterizerStage::CharacterizerStage(const CharacterizerStageParams& params)
    : params_(params), characterizer_(params.core) {}

}  // namespace core
}  // namespace interaction_lane_grid
