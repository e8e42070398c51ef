#pragma once

#include <stdexcept>
#include <string>

namespace interaction_lane_grid {
namespace core {

/// Root of every exception thrown by the core library. Callers at a ROS boundary catch this one type.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& what) : std::runtime_error(what) {}
};

/// A function was called with an argument outside its documented domain (negative step, empty polyline, ...).
class InvalidArgument : public Error {
 public:
  explicit InvalidArgument(const std::string& what) : Error(what) {}
};

/// A map file cannot be used at all (missing, unreadable, not XML, no usable coordinates).
class MapLoadError : public Error {
 public:
  explicit MapLoadError(const std::string& what) : Error(what) {}
};

/// A geometric operation failed (GEOS exception, degenerate input that cannot be repaired).
class GeometryError : public Error {
 public:
  explicit GeometryError(const std::string& what) : Error(what) {}
};

/// A configuration file (scenario, parameters) is malformed; the message names the field.
class ConfigError : public Error {
 public:
  explicit ConfigError(const std::string& what) : Error(what) {}
};

}  // namespace core
}  // namespace interaction_lane_grid
