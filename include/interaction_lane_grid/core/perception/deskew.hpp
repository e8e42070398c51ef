#pragma once

/// @file
/// Motion compensation ("deskewing") of one LiDAR sweep: a rotating sensor fires its points over ~0.1 s while the car
/// moves (2 m at 20 m/s), so the raw points of one cloud are in as many sensor frames as there are firing times.
/// Deskewing moves every point into the one sensor frame at the cloud's stamp, so that every consumer (ground
/// segmentation, free space, objects) can use the single pose at the stamp:
///     p_stamp = T(0)^-1 * T(t) * p_t
/// with T(t) the sensor pose in a fixed frame (odom or map) at time t after the stamp, interpolated between pose
/// knots (linear translation, slerp rotation) that the caller samples from its odometry (tf) over the sweep.
///
/// Point times are seconds after the stamp (PointCloudView::time()): negative when the driver stamps the cloud at
/// the sweep's end (ROS 1 velodyne_pointcloud: stamp of the last packet), positive when it stamps the start
/// (velodyne with timestamp_first_packet, Ouster, the simulator), either when times are absolute (Hesai).
/// Units: metres, seconds.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "interaction_lane_grid/core/perception/point_cloud_view.hpp"

namespace interaction_lane_grid {
namespace core {

/// Parameters of Deskewer.
struct DeskewParams {
  /// Point times spanning more than this are not one sweep (a driver bug, a wrong field or unit): the cloud is
  /// rejected [s], in (0, 2]. 0.5 s holds one revolution of any spinning LiDAR at >= 2 Hz with margin.
  double max_time_span_s = 0.5;
  /// Points fired within one step share one interpolated pose [s], in (0, 0.01]. 2e-4 s: 4 mm of travel at 20 m/s,
  /// 1 cm of arc at 100 m for a 0.5 rad/s turn.
  double time_step_s = 2e-4;

  /// @throws InvalidArgument naming the first field out of its domain.
  void validate() const;
};

/// The range of point times of one cloud, over the points with finite coordinates.
struct PointTimeSpan {
  double min_s = 0.0;     ///< earliest finite time after the stamp [s]
  double max_s = 0.0;     ///< latest [s]
  std::size_t timed = 0;  ///< points with finite coordinates and a finite time
  std::size_t bad = 0;    ///< points with finite coordinates and a NaN or infinite time
  double span() const { return max_s - min_s; }
};

/// Measures the point times of @p cloud. @throws InvalidArgument when the cloud has no time field.
PointTimeSpan measurePointTimes(const PointCloudView& cloud);

/// Why a cloud's times cannot be used (a NaN time on a valid point, a span over params.max_time_span_s, times further
/// than max_time_span_s from the stamp), or nothing when they can.
std::optional<std::string> checkPointTimes(const PointTimeSpan& span, const DeskewParams& params);

/// Where the stamp lies in the sweep, read from the times (tolerance 1 ms).
enum class StampConvention : uint8_t {
  kSweepStart,  ///< times in [0, span]: stamp at the first point (velodyne timestamp_first_packet, Ouster)
  kSweepEnd,    ///< times in [-span, 0]: stamp at the last point (ROS 1 velodyne_pointcloud default)
  kInside,      ///< the stamp falls inside the sweep
  kOutside,     ///< the whole sweep is before or after the stamp by more than the tolerance
};
StampConvention stampConvention(const PointTimeSpan& span);
const char* toString(StampConvention convention);

/// Sensor pose in the fixed frame at t_s seconds after the stamp.
struct PoseKnot {
  double t_s = 0.0;
  Eigen::Isometry3d sensor_in_fixed = Eigen::Isometry3d::Identity();
};

/// The times [s after the stamp] at which the caller should sample the sensor pose for @p span: from
/// min(span.min_s, 0) to max(span.max_s, 0), both ends and 0 included, at most @p max_step_s apart.
/// @throws InvalidArgument unless max_step_s > 0.
std::vector<double> poseKnotTimes(const PointTimeSpan& span, double max_step_s);

/// Deskews clouds; keeps its pose table between calls (no allocation once warm). Not thread-safe.
class Deskewer {
 public:
  /// @throws InvalidArgument if @p params is invalid.
  explicit Deskewer(const DeskewParams& params = DeskewParams());
  const DeskewParams& params() const { return params_; }

  /// Moves every point of @p cloud with finite coordinates into the sensor frame at the stamp and writes its x, y, z
  /// into @p out at the view's offsets. @p out holds cloud.count records of cloud.stride bytes with the same layout
  /// (a copy of the cloud, or cloud.data itself); its other bytes are not touched, and points with non-finite
  /// coordinates stay non-finite. @p span is measurePointTimes(cloud) and must pass checkPointTimes(). @p knots: sorted
  /// by time, strictly increasing, covering [min(span.min_s, 0), max(span.max_s, 0)] (1 ms tolerance; one knot: a
  /// static sensor), e.g. at poseKnotTimes().
  /// @throws InvalidArgument on a cloud without time field, unusable times, or knots that are not finite, not
  /// increasing or do not cover the times.
  void deskew(const PointCloudView& cloud, const PointTimeSpan& span, const std::vector<PoseKnot>& knots, uint8_t* out);

  /// Largest displacement of the sensor between the stamp and any point time of the last deskew() [m]: how far the
  /// uncorrected cloud would have been off at most (for the diagnostics).
  double lastMaxTravel() const { return max_travel_m_; }

 private:
  DeskewParams params_;
  std::vector<Eigen::Matrix4f> table_;     // T(0)^-1 T(t) per time step (bottom row 0: SSE columns)
  std::vector<Eigen::Quaterniond> rel_q_;  // per knot: T(0)^-1 T(t_k), rotation ...
  std::vector<Eigen::Vector3d> rel_p_;     // ... and translation
  double max_travel_m_ = 0.0;
};

/// Sensor pose at @p t_s interpolated between @p knots (sorted, strictly increasing): linear translation, slerp
/// rotation; clamped to the first / last knot outside them. @throws InvalidArgument on an empty knot list.
Eigen::Isometry3d interpolatePose(const std::vector<PoseKnot>& knots, double t_s);

}  // namespace core
}  // namespace interaction_lane_grid
