#pragma once

// sensor_msgs/PointCloud2 <-> core point views, without copying the input buffer.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <sensor_msgs/PointCloud2.h>

#include "interaction_lane_grid/core/perception/point_cloud_view.hpp"

namespace interaction_lane_grid {
namespace ros_glue {

/// A view over the message's own buffer (the message must outlive it). std::nullopt with `error` set when the
/// layout is unusable: missing or non-float32 x/y/z, big-endian data, a point_step too small for the fields, or a
/// data size that does not match width * height * point_step. ring (uint16) and intensity (float32) are picked up
/// when present with those types, the per-point time as detectTimeField() finds it.
std::optional<core::PointCloudView> makeView(const sensor_msgs::PointCloud2& msg, std::string* error);

/// Sets @p view's time field from the first of the drivers' layouts that @p msg has, so that view.time(i) is seconds
/// after msg.header.stamp:
///  - `time`, float32 [s relative to the stamp] (velodyne_pointcloud: negative, stamp at the last packet; or positive,
///    stamp at the first packet with timestamp_first_packet);
///  - `t`, uint32 [ns after the stamp, the sweep start] (ouster_ros);
///  - `timestamp`, float64 [absolute s] (Hesai): the stamp is subtracted.
/// A field of one of these names with another type or count is not used. Returns what was read, for the
/// diagnostics: e.g. "'t': uint32 ns after the stamp (Ouster)", or "none" (with why when a field was unusable).
std::string detectTimeField(const sensor_msgs::PointCloud2& msg, core::PointCloudView& view);

/// A new unorganised cloud with the same header and fields, holding the points whose label equals `wanted`.
void selectPoints(const sensor_msgs::PointCloud2& in, const std::vector<uint8_t>& labels, uint8_t wanted,
                  sensor_msgs::PointCloud2& out);

/// The same points with an extra uint8 field `label` appended to each record.
void labelledCloud(const sensor_msgs::PointCloud2& in, const std::vector<uint8_t>& labels,
                   sensor_msgs::PointCloud2& out);

}  // namespace ros_glue
}  // namespace interaction_lane_grid
