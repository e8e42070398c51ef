#pragma once

// sensor_msgs/PointCloud2 <-> core point views, without copying the input buffer.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <sensor_msgs/PointCloud2.h>

#include "interaction_lane_grid/core/point_cloud_view.hpp"

namespace interaction_lane_grid {
namespace ros_glue {

/// A view over the message's own buffer (the message must outlive it). std::nullopt with `error` set when the
/// layout is unusable: missing or non-float32 x/y/z, big-endian data, a point_step too small for the fields, or a
/// data size that does not match width * height * point_step. ring (uint16) and time / intensity (float32) are
/// picked up when present with those types.
std::optional<core::PointCloudView> makeView(const sensor_msgs::PointCloud2& msg, std::string* error);

/// A new unorganised cloud with the same header and fields, holding the points whose label equals `wanted`.
void selectPoints(const sensor_msgs::PointCloud2& in, const std::vector<uint8_t>& labels, uint8_t wanted,
                  sensor_msgs::PointCloud2& out);

/// The same points with an extra uint8 field `label` appended to each record.
void labelledCloud(const sensor_msgs::PointCloud2& in, const std::vector<uint8_t>& labels,
                   sensor_msgs::PointCloud2& out);

}  // namespace ros_glue
}  // namespace interaction_lane_grid
