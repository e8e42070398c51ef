#include "interaction_lane_grid/ros/lane_map_conversions.hpp"

#include <algorithm>
#include <cmath>

#include "interaction_lane_grid/core/common/errors.hpp"

namespace interaction_lane_grid {
namespace ros_glue {
namespace {

geometry_msgs::Point point(const core::Point2& p, double z = 0.0) {
  geometry_msgs::Point q;
  q.x = p.x();
  q.y = p.y();
  q.z = z;
  return q;
}

void boundToMsg(const core::LaneBound& b, std::vector<geometry_msgs::Point>& out) {
  out.reserve(b.line.size());
  for (std::size_t i = 0; i < b.line.size(); ++i)
    out.push_back(point(b.line.points()[i], i < b.z.size() ? b.z[i] : 0.0));
}

std_msgs::ColorRGBA color(float r, float g, float b, float a) {
  std_msgs::ColorRGBA c;
  c.r = r;
  c.g = g;
  c.b = b;
  c.a = a;
  return c;
}

}  // namespace

void toMsg(const core::LaneMap& map, LaneMap& msg) {
  const core::LoadReport& r = map.report();
  msg.source = r.source;
  msg.origin_lat = r.origin.lat;
  msg.origin_lon = r.origin.lon;
  msg.origin_source = r.origin_source;
  msg.projection = r.projection_used == core::Projection::LocalXY ? "local_xy" : "latlon";
  msg.skipped_lanelets = r.lanelets_skipped;
  msg.issues.clear();
  for (const core::LoadIssue& i : r.issues) {
    msg.issues.push_back(std::string(i.severity == core::LoadIssue::Severity::Error ? "ERROR " : "warning ") +
                         i.element + " " + std::to_string(i.id) + ": " + i.message);
  }
  msg.status = map.empty() ? LaneMap::FAILED : r.lanelets_skipped.empty() ? LaneMap::OK : LaneMap::PARTIAL;
  msg.status_message = std::to_string(map.size()) + " lanes from " + std::to_string(r.lanelets_loaded) + "/" +
                       std::to_string(r.lanelets_total) + " lanelets";
  msg.lanes.clear();
  msg.lanes.reserve(map.size());
  for (const core::Lane& l : map.lanes()) {
    Lane m;
    m.id = l.id;
    m.lanelet_id = l.lanelet_id;
    m.subtype = l.subtype_name;
    m.location = l.location;
    m.vehicle = l.vehicle;
    m.length = l.length();
    m.speed_limit = l.speed_limit_mps.value_or(0.0);
    m.speed_limit_source = l.speed_limit_source;
    boundToMsg(l.left, m.left_bound);
    boundToMsg(l.right, m.right_bound);
    m.centerline.reserve(l.centerline.size());
    for (const auto& p : l.centerline.points()) m.centerline.push_back(point(p));
    m.centerline_step = l.centerline_step;
    m.width.assign(l.width.begin(), l.width.end());
    const core::LaneRelations& rel = map.relations(l.id);
    m.successors = rel.successors;
    m.predecessors = rel.predecessors;
    m.left_neighbour = rel.left ? rel.left->id : 0;
    m.lane_change_left = rel.left && rel.left->lane_change_allowed;
    m.right_neighbour = rel.right ? rel.right->id : 0;
    m.lane_change_right = rel.right && rel.right->lane_change_allowed;
    m.oncoming_left = rel.oncoming_left ? rel.oncoming_left->id : 0;
    m.lane_change_oncoming_left = rel.oncoming_left && rel.oncoming_left->lane_change_allowed;
    m.reverse_lane = rel.reverse.value_or(0);
    m.participants = l.participants;
    for (const core::Conflict& c : rel.conflicts) {
      LaneConflict cm;
      cm.other = c.other;
      cm.type = static_cast<uint8_t>(c.type);
      cm.area = c.area;
      cm.s_begin = c.s_begin;
      cm.s_end = c.s_end;
      cm.other_s_begin = c.other_s_begin;
      cm.other_s_end = c.other_s_end;
      cm.priority = static_cast<uint8_t>(c.priority);
      cm.signalized = c.signalized;
      cm.priority_carried = c.priority_carried;
      m.conflicts.push_back(cm);
    }
    msg.lanes.push_back(std::move(m));
  }
}

namespace {

// Tolerance between the sender's centerline and the one rebuilt from the same bounds [m]: both come from the same
// float64 arithmetic, so anything beyond rounding means a different step or different bounds.
constexpr double kCenterlineToleranceM = 1e-3;

void checkCenterline(const core::Lane& rebuilt, const Lane& m) {
  const auto& pts = rebuilt.centerline.points();
  const std::string what = "lane " + std::to_string(m.id) + ": ";
  if (pts.size() != m.centerline.size()) {
    throw core::InvalidArgument(what + "its bounds give a centerline of " + std::to_string(pts.size()) +
                                " points at centerline_step " + std::to_string(m.centerline_step) +
                                " m, the message carries " + std::to_string(m.centerline.size()));
  }
  for (std::size_t k = 0; k < pts.size(); ++k) {
    const double d = std::hypot(pts[k].x() - m.centerline[k].x, pts[k].y() - m.centerline[k].y);
    if (!(d <= kCenterlineToleranceM)) {
      throw core::InvalidArgument(what + "centerline point " + std::to_string(k) + " is " + std::to_string(d) +
                                  " m from the one its bounds give");
    }
  }
}

}  // namespace

core::LaneMap fromMsg(const LaneMap& msg) {
  std::vector<core::Lane> lanes;
  std::vector<core::LaneRelations> relations;
  lanes.reserve(msg.lanes.size());
  relations.reserve(msg.lanes.size());
  auto bound = [](const std::vector<geometry_msgs::Point>& pts) {
    core::LaneBound b;
    std::vector<core::Point2> xy;
    xy.reserve(pts.size());
    for (const auto& p : pts) {
      xy.emplace_back(p.x, p.y);
      b.z.push_back(p.z);
    }
    b.line = core::Polyline(std::move(xy));
    return b;
  };
  for (const Lane& m : msg.lanes) {
    // Rebuilt from the bounds rather than copied: a lane's bound pairing (t_at_vertex) is not in the message, and
    // slicing cells needs it. The rebuilt centerline must be the sender's, or stations would mean different places.
    core::Lane l = core::makeLane(m.id, bound(m.left_bound), bound(m.right_bound), m.centerline_step);
    checkCenterline(l, m);
    l.lanelet_id = m.lanelet_id;
    l.reversed = m.id < 0;
    l.subtype_name = m.subtype;
    l.location = m.location;
    l.vehicle = m.vehicle;
    // Vehicle lanes are in the vehicle graph only; a VRU lane keeps its pedestrian / bicycle bits.
    l.participants =
        m.vehicle ? core::kParticipantVehicle : static_cast<uint8_t>(m.participants & core::kParticipantsVru);
    if (m.speed_limit > 0.0) l.speed_limit_mps = m.speed_limit;
    l.speed_limit_source = m.speed_limit_source;
    core::LaneRelations r;
    r.successors = m.successors;
    r.predecessors = m.predecessors;
    if (m.left_neighbour != 0) r.left = core::Neighbour{m.left_neighbour, m.lane_change_left != 0};
    if (m.right_neighbour != 0) r.right = core::Neighbour{m.right_neighbour, m.lane_change_right != 0};
    if (m.oncoming_left != 0) r.oncoming_left = core::Neighbour{m.oncoming_left, m.lane_change_oncoming_left != 0};
    if (m.reverse_lane != 0) r.reverse = m.reverse_lane;
    for (const auto& c : m.conflicts) {
      core::Conflict k{
          c.other, static_cast<core::ConflictType>(c.type), c.area, c.s_begin, c.s_end, c.other_s_begin, c.other_s_end};
      k.priority = c.priority <= 4 ? static_cast<core::ConflictPriority>(c.priority) : core::ConflictPriority::Unknown;
      k.signalized = c.signalized;
      k.priority_carried = c.priority_carried;
      r.conflicts.push_back(k);
    }
    lanes.push_back(std::move(l));
    relations.push_back(std::move(r));
  }
  core::LoadReport report;
  report.source = msg.source;
  report.origin = core::GeoOrigin{msg.origin_lat, msg.origin_lon};
  report.origin_source = msg.origin_source;
  return core::LaneMap(std::move(lanes), std::move(relations), std::move(report));
}

void toMsg(const core::Route& route, IntendedPath& msg) {
  msg.lanes.clear();
  msg.transitions.clear();
  for (const core::RouteStep& s : route.steps) {
    msg.lanes.push_back(s.lane);
    msg.transitions.push_back(static_cast<uint8_t>(s.via));
  }
  msg.goal_lane = route.steps.empty() ? 0 : route.steps.back().lane;
  msg.length = route.length;
  msg.lane_changes = route.lane_changes;
  msg.ego_s = route.start_s;
}

void routeToPath(const core::LaneMap& map, const core::Route& route, const std_msgs::Header& header,
                 nav_msgs::Path& path) {
  path.header = header;
  path.poses.clear();
  for (std::size_t i = 0; i < route.steps.size(); ++i) {
    const core::Lane& lane = map.lane(route.steps[i].lane);
    const double s0 = i == 0 ? route.start_s : 0.0;
    // Skip the rest of a lane the route leaves by a lane change, as the ego is already beside the target lane.
    const bool leaves_by_change = i + 1 < route.steps.size() && core::isLaneChange(route.steps[i + 1].via);
    if (leaves_by_change) continue;
    const auto& st = lane.centerline.stations();
    // A lane driven against traffic is walked from its end (or the ego) back to its start, heading reversed.
    const bool against = core::drivenAgainst(route.steps[i].via);
    for (std::size_t j = 0; j < st.size(); ++j) {
      const std::size_t k = against ? st.size() - 1 - j : j;
      if (against ? (i == 0 && st[k] > s0) : st[k] < s0) continue;
      geometry_msgs::PoseStamped ps;
      ps.header = header;
      ps.pose.position = point(lane.centerline.points()[k]);
      const double yaw = lane.centerline.headingAt(st[k]) + (against ? M_PI : 0.0);
      ps.pose.orientation.z = std::sin(0.5 * yaw);
      ps.pose.orientation.w = std::cos(0.5 * yaw);
      path.poses.push_back(ps);
    }
  }
}

void appendLaneTriangles(const core::Lane& lane, double s0, double s1, visualization_msgs::Marker& marker) {
  const auto& st = lane.centerline.stations();
  std::vector<double> cuts{s0};
  for (double s : st) {
    if (s > s0 && s < s1) cuts.push_back(s);
  }
  cuts.push_back(s1);
  for (std::size_t k = 0; k + 1 < cuts.size(); ++k) {
    const auto a = lane.boundsAt(cuts[k]);
    const auto b = lane.boundsAt(cuts[k + 1]);
    for (const core::Point2& p : {a.second, b.second, b.first, a.second, b.first, a.first}) {
      marker.points.push_back(point(p));
    }
  }
}

visualization_msgs::MarkerArray mapMarkers(const core::LaneMap& map, const std::string& frame, bool lane_ids) {
  visualization_msgs::MarkerArray arr;
  visualization_msgs::Marker base;
  base.header.frame_id = frame;
  base.action = visualization_msgs::Marker::ADD;
  base.pose.orientation.w = 1.0;
  base.frame_locked = true;

  visualization_msgs::Marker fill = base;
  fill.ns = "lane_area";
  fill.id = 0;
  fill.type = visualization_msgs::Marker::TRIANGLE_LIST;
  fill.scale.x = fill.scale.y = fill.scale.z = 1.0;
  fill.color = color(0.35f, 0.35f, 0.38f, 0.6f);
  fill.pose.position.z = -0.05;
  visualization_msgs::Marker bounds = base;
  bounds.ns = "lane_bounds";
  bounds.id = 0;
  bounds.type = visualization_msgs::Marker::LINE_LIST;
  bounds.scale.x = 0.12;
  bounds.color = color(0.85f, 0.85f, 0.85f, 1.0f);
  visualization_msgs::Marker other = bounds;
  other.ns = "other_lanes";
  other.color = color(0.5f, 0.6f, 0.5f, 0.8f);
  for (const core::Lane& l : map.lanes()) {
    if (l.reversed) continue;  // the forward lane already drew this lanelet
    visualization_msgs::Marker& target = l.vehicle ? bounds : other;
    for (const core::LaneBound* b : {&l.left, &l.right}) {
      const auto& pts = b->line.points();
      for (std::size_t i = 0; i + 1 < pts.size(); ++i) {
        target.points.push_back(point(pts[i]));
        target.points.push_back(point(pts[i + 1]));
      }
    }
    if (l.vehicle) appendLaneTriangles(l, 0.0, l.length(), fill);
  }
  arr.markers.push_back(fill);
  arr.markers.push_back(bounds);
  if (!other.points.empty()) arr.markers.push_back(other);
  if (lane_ids) {
    int id = 0;
    for (const core::Lane& l : map.lanes()) {
      if (!l.vehicle) continue;
      visualization_msgs::Marker t = base;
      t.ns = "lane_ids";
      t.id = id++;
      t.type = visualization_msgs::Marker::TEXT_VIEW_FACING;
      t.scale.z = 1.2;
      t.color = color(1.0f, 1.0f, 1.0f, 0.9f);
      t.pose.position = point(l.centerline.pointAt(0.5 * l.length()), 0.5);
      t.text = std::to_string(l.id);
      arr.markers.push_back(t);
    }
  }
  return arr;
}

}  // namespace ros_glue
}  // namespace interaction_lane_grid
