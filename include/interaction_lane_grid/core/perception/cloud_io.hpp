#pragma once

/// @file
/// Point cloud files for tests, benchmarks and offline tools: PCD (v0.7 / v0.6, DATA ascii or binary) and the KITTI
/// odometry Velodyne layout (.bin: float32 x, y, z, intensity per point). The result owns its points and hands out a
/// PointCloudView, the type the core's LiDAR code consumes.
/// Units: metres (coordinates as stored), seconds (time).

#include <cstddef>
#include <cstdint>
#include <string>
#include <type_traits>
#include <vector>

#include "interaction_lane_grid/core/perception/point_cloud_view.hpp"

namespace interaction_lane_grid {
namespace core {

/// One point read from a file; fields absent from the file are 0.
struct CloudPoint {
  float x = 0.0f;          ///< [m]
  float y = 0.0f;          ///< [m]
  float z = 0.0f;          ///< [m]
  float intensity = 0.0f;  ///< As stored (converted to float).
  std::uint16_t ring = 0;  ///< Beam index (PCD field "ring" or "channel").
  float time = 0.0f;       ///< PCD float field "time" [s from scan start].
};

static_assert(std::is_standard_layout<CloudPoint>::value, "CloudPoint offsets are taken with offsetof");

/// A cloud read from a file.
struct LoadedCloud {
  std::vector<CloudPoint> points;
  std::size_t width = 0;   ///< PCD WIDTH (KITTI: the point count).
  std::size_t height = 1;  ///< PCD HEIGHT (> 1: organised).
  bool has_intensity = false;
  bool has_ring = false;
  bool has_time = false;

  /// View over points; ring / time / intensity offsets are set only for fields the file had.
  PointCloudView view() const;
};

/// Reads a PCD file: header VERSION (optional), FIELDS, SIZE, TYPE, COUNT (optional, default 1), WIDTH, HEIGHT,
/// VIEWPOINT (ignored), POINTS, DATA ascii | binary. Fields x, y, z are required (any numeric type); intensity
/// ("intensity" or "i"), ring ("ring" or "channel", integer) and time ("time") are read when present, any other
/// field is skipped. NaN coordinates are kept (organised clouds mark misses with them).
/// Throws Error naming @p path when the file is missing, unreadable, truncated, binary_compressed, or its header is
/// malformed or lacks x, y or z.
LoadedCloud readPcd(const std::string& path);

/// Reads a KITTI Velodyne scan (.bin: consecutive little-endian float32 x, y, z, intensity). Throws Error naming
/// @p path when the file is missing, unreadable, or its size is not a multiple of 16 bytes.
LoadedCloud readKittiBin(const std::string& path);

/// readPcd() for a ".pcd" name, readKittiBin() for ".bin"; otherwise throws Error naming @p path.
LoadedCloud readCloud(const std::string& path);

}  // namespace core
}  // namespace interaction_lane_grid
