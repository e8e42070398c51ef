#pragma once

/// @file
/// The whole lane-grid pipeline for one scan: ground segmentation -> free space and objects -> route and area of
/// interest at the scan's ego pose -> characterizer, the stages of stages.hpp in the order the nodelets run them
/// (docs/architecture.md). offline_lane_grid runs it scan by scan; the nodelets wrap its stages one each.

#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include <Eigen/Geometry>

#include "interaction_lane_grid/core/pipeline/stages.hpp"

namespace interaction_lane_grid {
namespace core {

/// Every stage's parameters.
struct PipelineParams {
  GroundStageParams ground;
  FreeSpaceStageParams free_space;
  ObjectsStageParams objects;
  RouteStageParams route;
  CharacterizerStageParams characterizer;
  /// @throws InvalidArgument naming the bad field.
  void validate() const;
};

/// What the hand-over between two stages does to the data. In one process the stages hand core types over as they
/// are (this base class); between nodelets they travel as messages, some of whose fields are float32 (the field of
/// view's and the AOI cells' vertices, the grid's resolution, lane widths, object speeds): a process that must give
/// the nodelets' results bit for bit hands over through the same message conversions
/// (ros_glue::MessageHandOff, src/ros/pipeline_hand_off.cpp).
class HandOff {
 public:
  virtual ~HandOff() = default;
  /// The lane map as the characterizer receives it (once per map).
  virtual std::shared_ptr<const LaneMap> map(const std::shared_ptr<const LaneMap>& m) const { return m; }
  /// The area of interest as the characterizer receives it.
  virtual AreaOfInterest areaOfInterest(const AreaOfInterest& aoi) const { return aoi; }
  /// The tracked objects as the characterizer receives them.
  virtual std::vector<TrackedObject> objects(const std::vector<TrackedObject>& o) const { return o; }
  /// A polygon (the field of view) as the characterizer receives it.
  virtual Ring2 ring(const Ring2& r) const { return r; }
  /// The occupancy grid's resolution as the characterizer receives it [m].
  virtual double resolution(double r) const { return r; }
};

/// One scan: the (deskewed) cloud in the sensor frame and the poses at its stamp [ns].
struct ScanInput {
  PointCloudView cloud;
  int64_t stamp_ns = 0;
  Eigen::Isometry3d sensor_in_base = Eigen::Isometry3d::Identity();  ///< used when GroundStageParams::use_tf
  Eigen::Isometry3d sensor_in_fixed = Eigen::Isometry3d::Identity();
  /// The ego (base frame) in the fixed frame [m] and its heading [rad], as the lane-map server takes them from tf
  /// (ros_glue::egoPose: the yaw from the quaternion, which the rotation matrix may give a last bit apart).
  Point2 ego_xy{0.0, 0.0};
  double ego_yaw = 0.0;
  /// The sensor's poses in the fixed frame at the given times [s after the stamp] (the free space's field of view
  /// along the sweep, FreeSpaceStage::sweepPoseTimes; the FreeSpace nodelet looks them up in tf the same way);
  /// false when they are not known. Unset: the field of view about the stamp pose.
  std::function<bool(const std::vector<double>& times_s, std::vector<PoseKnot>& knots)> sweep_poses;
};

/// What Pipeline::run() made of one scan (valid until the next run()).
struct ScanResult {
  RouteFollower::Result route;  ///< the route stage's status at this scan
  AreaOfInterest aoi;           ///< as the characterizer received it (HandOff::areaOfInterest)
  LaneGridResult lane_grid;
};

/// The five stages in order, for one scan at a time. Not thread-safe.
class Pipeline {
 public:
  /// @p map: the lane map the route stage follows; the characterizer gets @p hand_off's copy of it.
  /// @p hand_off: null for core types as they are (HandOff); else it must outlive the pipeline.
  /// @throws InvalidArgument for invalid params or a null map.
  Pipeline(const PipelineParams& params, std::shared_ptr<const LaneMap> map, const HandOff* hand_off = nullptr);

  /// Runs every stage on @p scan. @throws core::Error on bad input (the scan is then dropped: the stages already
  /// run keep their state, as the nodelets' do when a later one drops the frame).
  const ScanResult& run(const ScanInput& scan);

  const PipelineParams& params() const { return params_; }
  GroundStage& ground() { return ground_; }
  FreeSpaceStage& freeSpace() { return free_space_; }
  ObjectsStage& objects() { return objects_; }
  RouteStage& route() { return route_; }
  CharacterizerStage& characterizer() { return characterizer_; }
  const LaneMap& map() const { return *map_; }

 private:
  PipelineParams params_;
  std::shared_ptr<const LaneMap> map_;
  HandOff identity_;
  const HandOff* hand_off_;
  std::shared_ptr<const LaneMap> characterizer_map_;
  GroundStage ground_;
  FreeSpaceStage free_space_;
  ObjectsStage objects_;
  RouteStage route_;
  CharacterizerStage characterizer_;
  std::vector<uint8_t> ground_bytes_, nonground_bytes_;
  std::vector<PoseKnot> sweep_;
  ScanResult result_;
};

}  // namespace core
}  // namespace interaction_lane_grid
