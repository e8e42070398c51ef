#include "interaction_lane_grid/core/pipeline/pipeline.hpp"

#include <utility>

#include "interaction_lane_grid/core/common/errors.hpp"

namespace interaction_lane_grid {
namespace core {

void PipelineParams::validate() const {
  ground.validate();
  free_space.validate();
  objects.validate();
  route.validate();
  characterizer.validate();
}

namespace {
std::shared_ptr<const LaneMap> checked(std::shared_ptr<const LaneMap> map) {
  if (!map) throw InvalidArgument("Pipeline: no lane map");
  return map;
}
}  // namespace

Pipeline::Pipeline(const PipelineParams& params, std::shared_ptr<const LaneMap> map, const HandOff* hand_off)
    : params_(params),
      map_(checked(std::move(map))),
      hand_off_(hand_off != nullptr ? hand_off : &identity_),
      characterizer_map_(hand_off_->map(map_)),
      ground_(params.ground),
      free_space_(params.free_space),
      objects_(params.objects),
      route_(params.route),
      characterizer_(params.characterizer) {}

const ScanResult& Pipeline::run(const ScanInput& scan) {
  // Ground segmentation (the GroundSegmentation nodelet), on the cloud as given (deskewed by the caller when
  // GroundStageParams::deskew: that needs the sensor's poses over the sweep).
  const Eigen::Isometry3d sensor_to_base = ground_.sensorToBase(&scan.sensor_in_base);
  const std::vector<uint8_t>& labels = ground_.segment(scan.cloud, sensor_to_base);
  const PointCloudView ground =
      selectPoints(scan.cloud, labels, static_cast<uint8_t>(GroundLabel::kGround), ground_bytes_);
  const PointCloudView nonground =
      selectPoints(scan.cloud, labels, static_cast<uint8_t>(GroundLabel::kNonGround), nonground_bytes_);
  // Objects (Objects), then free space (FreeSpace) on the same scan's ground cloud and the objects stage's non-ground
  // cloud with the moving road users' points at the stamp (ObjectsStage::compensated(), the Objects nodelet's
  // points_nonground_compensated).
  SweepPose pose;
  pose.sensor_in_base = scan.sensor_in_base;
  pose.sensor_in_fixed = scan.sensor_in_fixed;
  objects_.update(nonground, pose, scan.stamp_ns);
  // The free space's field of view follows the sweep of a deskewed cloud: the sensor's poses at the times the
  // stage asks for (its ground cloud's span), looked up by the caller as the FreeSpace nodelet looks them up in tf.
  sweep_.clear();
  if (params_.ground.deskew && scan.sweep_poses) {
    const std::vector<double> times = free_space_.sweepPoseTimes(ground);
    if (!times.empty() && !scan.sweep_poses(times, sweep_)) sweep_.clear();
  }
  free_space_.update(objects_.compensated(), ground, scan.sensor_in_fixed, scan.stamp_ns, sweep_);
  // Intended path and AOI at the scan's ego pose (LaneMapServer with ~sync_topic on the cloud).
  // Seconds as ros::Time::toSec() gives them (the nodelet's ego speed is from those).
  const double stamp_s =
      static_cast<double>(scan.stamp_ns / 1000000000) + 1e-9 * static_cast<double>(scan.stamp_ns % 1000000000);
  result_.route = route_.update(*map_, scan.ego_xy, scan.ego_yaw, stamp_s);
  result_.aoi = hand_off_->areaOfInterest(route_.areaOfInterest(*map_));
  // The characterizer (GridCharacterizer) on the scan's grid, field of view and objects.
  GridView grid = free_space_.gridView();
  grid.resolution = hand_off_->resolution(grid.resolution);
  const Ring2 fov = hand_off_->ring(free_space_.estimator().fieldOfView());
  result_.lane_grid = characterizer_.characterize(*characterizer_map_, result_.aoi, grid, fov,
                                                  hand_off_->objects(objects_.objects()), scan.stamp_ns);
  return result_;
}

}  // namespace core
}  // namespace interaction_lane_grid
