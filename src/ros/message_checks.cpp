#include "interaction_lane_grid/ros/message_checks.hpp"

#include <cctype>
#include <cmath>
#include <cstdio>
#include <type_traits>

#include "interaction_lane_grid/core/common/input_checks.hpp"
#include "interaction_lane_grid/ros/params.hpp"

namespace interaction_lane_grid {
namespace ros_glue {

namespace {

using Problem = std::optional<std::string>;

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.9g", v);
  return buf;
}

// A field's name is a string or a lambda that spells it, called only for the message of a problem found: the checks
// run on every message, and naming every vertex of a thousand-vertex polygon would build thousands of strings.
template <typename F>
std::string spell(const F& field) {
  if constexpr (std::is_invocable_v<const F&>) {
    return field();
  } else {
    return std::string(field);
  }
}

// A coordinate (finite, within the core's limit).
template <typename F>
Problem coordinate(double v, const F& field) {
  if (core::usableCoordinate(v)) return std::nullopt;
  return spell(field) + " = " + num(v) + " is not finite or beyond " + num(core::kMaxCoordinateM) + " m";
}

// A finite value in [lo, hi].
template <typename F>
Problem inRange(double v, double lo, double hi, const F& field) {
  if (v >= lo && v <= hi) return std::nullopt;
  return spell(field) + " = " + num(v) + " is not in [" + num(lo) + ", " + num(hi) + "]";
}

template <typename F>
Problem finite(double v, const F& field) {
  if (std::isfinite(v)) return std::nullopt;
  return spell(field) + " = " + num(v) + " is not finite";
}

template <typename P, typename F>
Problem point(const P& p, const F& field) {
  if (core::usableCoordinate(p.x) && core::usableCoordinate(p.y) && core::usableCoordinate(p.z)) return std::nullopt;
  if (auto e = coordinate(p.x, [&] { return spell(field) + ".x"; })) return e;
  if (auto e = coordinate(p.y, [&] { return spell(field) + ".y"; })) return e;
  return coordinate(p.z, [&] { return spell(field) + ".z"; });
}

template <typename Points, typename F>
Problem points(const Points& ps, const F& field) {
  if (ps.size() > core::kMaxPolygonVertices) {
    return spell(field) + ": " + std::to_string(ps.size()) + " points, more than " +
           std::to_string(core::kMaxPolygonVertices);
  }
  for (std::size_t i = 0; i < ps.size(); ++i) {
    if (auto e = point(ps[i], [&] { return spell(field) + "[" + std::to_string(i) + "]"; })) return e;
  }
  return std::nullopt;
}

std::string idx(const std::string& field, std::size_t i) { return field + "[" + std::to_string(i) + "]"; }

}  // namespace

double loadMaxStampSkew(const ParamSource& pnh) {
  const double v = param(pnh, "max_stamp_skew", kDefaultMaxStampSkewS);
  requireInRange(pnh, "max_stamp_skew", v, 0.0, 1e7);
  return v;
}

std::optional<std::string> checkStamp(const ros::Time& stamp, const ros::Time& now, double max_skew_s) {
  if (max_skew_s <= 0.0 || now.isZero()) return std::nullopt;
  const double d = secondsBetween(stamp, now);
  if (std::abs(d) <= max_skew_s) return std::nullopt;
  return "header.stamp " + num(stamp.toSec()) + " s is " + num(std::abs(d)) + " s " +
         (d > 0 ? "in the future" : "in the past") + " of the clock (" + num(now.toSec()) +
         " s; limit ~max_stamp_skew = " + num(max_skew_s) + " s)";
}

std::optional<std::string> checkPose(const geometry_msgs::Pose& pose, const std::string& field) {
  if (auto e = point(pose.position, field + ".position")) return e;
  const auto& q = pose.orientation;
  const double n = std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w);
  if (!(std::abs(n - 1.0) <= 1e-3)) {
    return field + ".orientation (" + num(q.x) + ", " + num(q.y) + ", " + num(q.z) + ", " + num(q.w) +
           ") is not a unit quaternion";
  }
  return std::nullopt;
}

std::optional<std::string> checkPolygon(const geometry_msgs::Polygon& polygon, const std::string& field) {
  return points(polygon.points, field + ".points");
}

std::optional<std::string> checkOccupancyGrid(const nav_msgs::OccupancyGrid& grid) {
  const auto& info = grid.info;
  if (info.width > static_cast<uint32_t>(core::kMaxGridSideCells) ||
      info.height > static_cast<uint32_t>(core::kMaxGridSideCells) ||
      static_cast<double>(info.width) * info.height > core::kMaxGridCells) {
    return "info.width x info.height = " + std::to_string(info.width) + " x " + std::to_string(info.height) +
           " is beyond " + std::to_string(core::kMaxGridSideCells) + " cells a side or " + num(core::kMaxGridCells) +
           " cells";
  }
  const std::size_t cells = static_cast<std::size_t>(info.width) * info.height;
  if (grid.data.size() != cells) {
    return "data has " + std::to_string(grid.data.size()) +
           " cells but info.width x info.height = " + std::to_string(cells);
  }
  if (auto e = inRange(info.resolution, core::kMinGridResolutionM, core::kMaxGridResolutionM, "info.resolution"))
    return e;
  if (auto e = checkPose(info.origin, "info.origin")) return e;
  const auto& q = info.origin.orientation;
  // Unrotated: a rotation about z only of zero (the core's GridView is axis-aligned).
  if (std::abs(q.x) > 1e-6 || std::abs(q.y) > 1e-6 || std::abs(q.z) > 1e-6) {
    return "info.origin.orientation is rotated (only axis-aligned grids are supported)";
  }
  return std::nullopt;
}

std::optional<std::string> checkObjects(const TrackedObjectArray& objects) {
  for (std::size_t i = 0; i < objects.objects.size(); ++i) {
    const TrackedObject& o = objects.objects[i];
    const auto f = [&] { return idx("objects", i) + " (id " + std::to_string(o.id) + ")"; };
    if (auto e = checkPose(o.pose, f() + ".pose")) return e;
    if (auto e = inRange(o.dimensions.x, 0.0, core::kMaxObjectSizeM, [&] { return f() + ".dimensions.x"; })) return e;
    if (auto e = inRange(o.dimensions.y, 0.0, core::kMaxObjectSizeM, [&] { return f() + ".dimensions.y"; })) return e;
    if (auto e = inRange(o.dimensions.z, 0.0, core::kMaxObjectSizeM, [&] { return f() + ".dimensions.z"; })) return e;
    const double lim = core::kMaxObjectSpeedMps;
    if (auto e = inRange(o.velocity.x, -lim, lim, [&] { return f() + ".velocity.x"; })) return e;
    if (auto e = inRange(o.velocity.y, -lim, lim, [&] { return f() + ".velocity.y"; })) return e;
    if (auto e = inRange(o.velocity.z, -lim, lim, [&] { return f() + ".velocity.z"; })) return e;
    if (auto e = inRange(o.speed, 0.0, 2.0 * lim, [&] { return f() + ".speed"; })) return e;
    if (auto e = finite(o.yaw_rate, [&] { return f() + ".yaw_rate"; })) return e;
    if (auto e = finite(o.age, [&] { return f() + ".age"; })) return e;
    if (auto e = finite(o.quality, [&] { return f() + ".quality"; })) return e;
    for (std::size_t k = 0; k < o.covariance.size(); ++k) {
      if (auto e = finite(o.covariance[k], [&] { return idx(f() + ".covariance", k); })) return e;
    }
    if (auto e = inRange(o.seen_length, 0.0, core::kMaxObjectSizeM, [&] { return f() + ".seen_length"; })) return e;
    if (auto e = inRange(o.seen_width, 0.0, core::kMaxObjectSizeM, [&] { return f() + ".seen_width"; })) return e;
    const double off = core::kMaxObjectSizeM;
    if (auto e = inRange(o.seen_offset_x, -off, off, [&] { return f() + ".seen_offset_x"; })) return e;
    if (auto e = inRange(o.seen_offset_y, -off, off, [&] { return f() + ".seen_offset_y"; })) return e;
  }
  return std::nullopt;
}

std::optional<std::string> checkAreaOfInterest(const AreaOfInterest& aoi) {
  if (auto e = checkPose(aoi.ego_pose, "ego_pose")) return e;
  if (auto e = finite(aoi.ego_s, "ego_s")) return e;
  if (auto e = finite(aoi.horizon, "horizon")) return e;
  if (auto e = finite(aoi.path_length_ahead, "path_length_ahead")) return e;
  if (aoi.path_s_begin.size() != aoi.path_lanes.size() || aoi.path_s_end.size() != aoi.path_lanes.size()) {
    return "path_s_begin / path_s_end have " + std::to_string(aoi.path_s_begin.size()) + " / " +
           std::to_string(aoi.path_s_end.size()) + " entries for " + std::to_string(aoi.path_lanes.size()) +
           " path_lanes";
  }
  for (std::size_t i = 0; i < aoi.path_lanes.size(); ++i) {
    if (auto e = finite(aoi.path_s_begin[i], [&] { return idx("path_s_begin", i); })) return e;
    if (auto e = finite(aoi.path_s_end[i], [&] { return idx("path_s_end", i); })) return e;
  }
  // The transitions are optional (empty: an older sender), but one per path lane when sent.
  for (const auto& [name, n] : {std::pair<const char*, std::size_t>{"path_via", aoi.path_via.size()},
                                {"path_behind", aoi.path_behind.size()}}) {
    if (n != 0 && n != aoi.path_lanes.size()) {
      return std::string(name) + " has " + std::to_string(n) + " entries for " + std::to_string(aoi.path_lanes.size()) +
             " path_lanes";
    }
  }
  for (std::size_t i = 0; i < aoi.path_via.size(); ++i) {
    if (aoi.path_via[i] > 6) {
      return idx("path_via", i) + " is " + std::to_string(aoi.path_via[i]) + ", not a transition (0..6)";
    }
  }
  for (std::size_t li = 0; li < aoi.lanes.size(); ++li) {
    const AoiLane& l = aoi.lanes[li];
    const auto f = [&] { return idx("lanes", li) + " (lane " + std::to_string(l.lane) + ")"; };
    for (double v : {l.interaction_s, l.interaction_other_s, l.interaction_distance, l.s_begin, l.s_end}) {
      if (auto e = finite(v, [&] { return f() + " station or distance"; })) return e;
    }
    for (std::size_t ci = 0; ci < l.cells.size(); ++ci) {
      const AoiCell& c = l.cells[ci];
      const auto fc = [&] { return f() + "." + idx("cells", ci); };
      for (double v : {c.s_begin, c.s_end, c.distance}) {
        if (auto e = finite(v, [&] { return fc() + " station or distance"; })) return e;
      }
      if (auto e = point(c.center, [&] { return fc() + ".center"; })) return e;
      if (auto e = points(c.polygon, [&] { return fc() + ".polygon"; })) return e;
    }
  }
  return std::nullopt;
}

std::optional<std::string> checkLaneMap(const LaneMap& map) {
  // A local map's disc (lane_map_local, issue 20): radius 0 for the whole map, finite like every other field.
  if (auto e = inRange(map.local_radius, 0.0, 2.0 * core::kMaxCoordinateM, "local_radius")) return e;
  if (auto e = point(map.local_centre, "local_centre")) return e;
  for (std::size_t li = 0; li < map.lanes.size(); ++li) {
    const Lane& l = map.lanes[li];
    const auto f = [&] { return idx("lanes", li) + " (lane " + std::to_string(l.id) + ")"; };
    if (auto e = inRange(l.length, 0.0, 2.0 * core::kMaxCoordinateM, [&] { return f() + ".length"; })) return e;
    if (auto e = inRange(l.speed_limit, 0.0, 1000.0, [&] { return f() + ".speed_limit"; })) return e;
    if (auto e = points(l.left_bound, [&] { return f() + ".left_bound"; })) return e;
    if (auto e = points(l.right_bound, [&] { return f() + ".right_bound"; })) return e;
    if (auto e = points(l.centerline, [&] { return f() + ".centerline"; })) return e;
    if (auto e = inRange(l.centerline_step, 0.01, 10.0, [&] { return f() + ".centerline_step"; })) return e;
    for (std::size_t k = 0; k < l.width.size(); ++k) {
      if (auto e = inRange(l.width[k], 0.0, core::kMaxObjectSizeM, [&] { return idx(f() + ".width", k); })) return e;
    }
    for (std::size_t k = 0; k < l.conflicts.size(); ++k) {
      const LaneConflict& c = l.conflicts[k];
      for (double v : {c.area, c.s_begin, c.s_end, c.other_s_begin, c.other_s_end}) {
        if (auto e = finite(v, [&] { return idx(f() + ".conflicts", k); })) return e;
      }
    }
  }
  return std::nullopt;
}

bool LogThrottle::allow(const std::string& topic, const std::string& problem) {
  std::string key = topic + ':';
  for (char c : problem) {
    if (!(std::isdigit(static_cast<unsigned char>(c)) || c == '.' || c == '-' || c == '+')) key += c;
  }
  const auto now = std::chrono::steady_clock::now();
  std::lock_guard<std::mutex> lock(mutex_);
  if (last_.size() > 256) last_.clear();  // bounded: keys come from message contents
  const auto it = last_.find(key);
  if (it != last_.end() && now - it->second < period_) return false;
  last_[key] = now;
  return true;
}

}  // namespace ros_glue
}  // namespace interaction_lane_grid
