#include "interaction_lane_grid/core/sim/simulator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <utility>

#include "interaction_lane_grid/core/common/errors.hpp"

namespace interaction_lane_grid {
namespace core {

namespace {

/// Half window of the heading's central difference [m]: centerlines are resampled at 0.5 m, so a 1 m chord smooths
/// the per-segment heading steps without cutting corners noticeably.
constexpr double kHeadingHalfWindow = 0.5;
/// Sampling step of a lane-change transition [m].
constexpr double kLaneChangeStep = 0.5;
/// Interval between exact sensor poses of a sweep [s].
constexpr double kSweepKnotInterval = 0.01;
/// Road profile centre lines are simplified to this tolerance [m]: the ray caster's cost grows with their segments.
constexpr double kRoadSimplifyTolerance = 0.02;
/// Lane width assumed when a lane has no width samples [m].
constexpr double kDefaultLaneWidth = 3.5;
/// Speed above which a road user counts as moving [m/s] (TrackedObject::moving).
constexpr double kMovingSpeed = 0.1;

std::uint64_t splitMix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

bool isSuccessor(const LaneMap& map, LaneId from, LaneId to) {
  const auto& succ = map.relations(from).successors;
  return std::find(succ.begin(), succ.end(), to) != succ.end();
}

bool isNeighbour(const LaneMap& map, LaneId from, LaneId to) {
  const LaneRelations& rel = map.relations(from);
  return (rel.left && rel.left->id == to) || (rel.right && rel.right->id == to);
}

/// Douglas-Peucker simplification keeping the end points.
void simplifyRange(const std::vector<Point2>& pts, std::size_t a, std::size_t b, double tol, std::vector<bool>* keep) {
  if (b <= a + 1) return;
  const Point2 d = pts[b] - pts[a];
  const double len = d.norm();
  double worst = -1.0;
  std::size_t worst_i = a;
  for (std::size_t i = a + 1; i < b; ++i) {
    const Point2 v = pts[i] - pts[a];
    const double dist = len > 1e-12 ? std::abs(d.x() * v.y() - d.y() * v.x()) / len : v.norm();
    if (dist > worst) {
      worst = dist;
      worst_i = i;
    }
  }
  if (worst <= tol) return;
  (*keep)[worst_i] = true;
  simplifyRange(pts, a, worst_i, tol, keep);
  simplifyRange(pts, worst_i, b, tol, keep);
}

std::vector<Point2> simplify(const std::vector<Point2>& pts, double tol) {
  if (pts.size() <= 2) return pts;
  std::vector<bool> keep(pts.size(), false);
  keep.front() = keep.back() = true;
  simplifyRange(pts, 0, pts.size() - 1, tol, &keep);
  std::vector<Point2> out;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    if (keep[i]) out.push_back(pts[i]);
  }
  return out;
}

/// Lowest and highest ground height over a set of points [m].
std::pair<double, double> groundRange(const GroundModel& ground, const std::vector<Point2>& pts) {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -lo;
  for (const Point2& p : pts) {
    const double z = ground.height(p.x(), p.y());
    lo = std::min(lo, z);
    hi = std::max(hi, z);
  }
  return {lo, hi};
}

/// base_link pose on the ground: heading @p yaw projected onto the base plane, z up along its normal.
Eigen::Isometry3d basePose(const GroundModel& ground, const Point2& p, double yaw) {
  const Eigen::Vector2d& g = ground.planeGradient();
  const Eigen::Vector2d f(std::cos(yaw), std::sin(yaw));
  const Eigen::Vector3d z = ground.planeNormal();
  Eigen::Vector3d x = Eigen::Vector3d(f.x(), f.y(), g.dot(f)).normalized();
  const Eigen::Vector3d y = z.cross(x).normalized();
  x = y.cross(z);
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear().col(0) = x;
  pose.linear().col(1) = y;
  pose.linear().col(2) = z;
  pose.translation() = Eigen::Vector3d(p.x(), p.y(), ground.height(p.x(), p.y()));
  return pose;
}

}  // namespace

// ---------------------------------------------------------------- LanePath

LanePath::LanePath(const LaneMap& map, const std::vector<LaneId>& lanes, double start_station_m,
                   double lateral_offset_m, double lane_change_length_m, const std::string& field)
    : start_s_(start_station_m), lateral_(lateral_offset_m) {
  if (lanes.empty()) throw ConfigError(field + ": needs at least one lane");
  for (std::size_t i = 0; i < lanes.size(); ++i) {
    const std::string f = field + "[" + std::to_string(i) + "]";
    if (map.find(lanes[i]) == nullptr) throw ConfigError(f + ": lane " + std::to_string(lanes[i]) + " does not exist");
    if (i > 0 && !isSuccessor(map, lanes[i - 1], lanes[i]) && !isNeighbour(map, lanes[i - 1], lanes[i])) {
      throw ConfigError(f + ": lane " + std::to_string(lanes[i]) + " is neither a successor nor a neighbour of lane " +
                        std::to_string(lanes[i - 1]));
    }
  }
  if (!(lane_change_length_m > 0.0)) throw ConfigError(field + ": lane change length must be > 0");

  std::vector<Point2> pts;
  double u = 0.0;
  const auto append = [&](const Point2& p) {
    if (!pts.empty()) {
      const double d = (p - pts.back()).norm();
      if (d < 1e-6) return;
      u += d;
    }
    pts.push_back(p);
  };

  double entry = 0.0;  // station on the current lane where the path enters it
  for (std::size_t i = 0; i < lanes.size(); ++i) {
    const Lane& a = map.lane(lanes[i]);
    const Polyline& ca = a.centerline;
    const bool change = i + 1 < lanes.size() && !isSuccessor(map, lanes[i], lanes[i + 1]);
    double exit = ca.length();
    if (change) {
      // The change starts lane_change_length before the lane's end, but not before the actor is on the path.
      const double earliest = std::max(entry, i == 0 ? start_station_m : entry);
      exit = std::clamp(ca.length() - lane_change_length_m, std::min(earliest, ca.length()), ca.length());
    }
    const double u0 = u;
    for (const Point2& p : ca.slice(entry, exit)) append(p);
    pieces_.push_back({u0, u, entry, exit, a.id});
    if (!change) {
      entry = 0.0;
      continue;
    }
    const Polyline& cb = map.lane(lanes[i + 1]).centerline;
    const double sb0 = cb.project(ca.pointAt(exit)).s;
    const double sb1 = cb.project(ca.back()).s;
    const double span = ca.length() - exit;
    const int steps = std::max(1, static_cast<int>(std::ceil(span / kLaneChangeStep)));
    const double u_begin = u;
    double u_mid = u;
    for (int j = 1; j <= steps; ++j) {
      const double f = static_cast<double>(j) / steps;
      const double w = f * f * (3.0 - 2.0 * f);  // smoothstep: no lateral velocity jump at either end
      append((1.0 - w) * ca.pointAt(exit + f * span) + w * cb.pointAt(sb0 + f * (sb1 - sb0)));
      if (j == (steps + 1) / 2) u_mid = u;
    }
    // Attribute the first half of the change to the old lane, the second to the new one.
    pieces_.push_back({u_begin, u_mid, exit, exit + 0.5 * span, a.id});
    pieces_.push_back({u_mid, u, sb0 + 0.5 * (sb1 - sb0), sb1, lanes[i + 1]});
    entry = sb1;
  }
  if (pts.size() < 2) throw ConfigError(field + ": the lanes give a path of zero length");
  line_ = Polyline(std::move(pts));
}

LanePath::LanePath(const std::vector<Point2>& waypoints, double start_station_m, double lateral_offset_m,
                   const std::string& field)
    : start_s_(start_station_m), lateral_(lateral_offset_m) {
  std::vector<Point2> pts;
  for (const Point2& p : waypoints) {
    if (pts.empty() || (p - pts.back()).norm() > 1e-6) pts.push_back(p);
  }
  if (pts.size() < 2) throw ConfigError(field + ": the waypoints give a path of zero length");
  line_ = Polyline(std::move(pts));
  pieces_.push_back({0.0, line_.length(), 0.0, line_.length(), 0});
}

LanePath LanePath::reversedLane(const LaneMap& map, LaneId lane, double start_station_m, double lateral_offset_m,
                                const std::string& field) {
  const Lane* l = map.find(lane);
  if (l == nullptr) throw ConfigError(field + "[0]: lane " + std::to_string(lane) + " does not exist");
  std::vector<Point2> pts(l->centerline.points().rbegin(), l->centerline.points().rend());
  LanePath path(pts, start_station_m, lateral_offset_m, field);
  path.pieces_ = {{0.0, path.line_.length(), l->length(), 0.0, lane}};
  return path;
}

double LanePath::headingAt(double u) const {
  const double len = line_.length();
  const Point2 a = line_.pointAt(std::clamp(u - kHeadingHalfWindow, 0.0, len));
  const Point2 b = line_.pointAt(std::clamp(u + kHeadingHalfWindow, 0.0, len));
  const Point2 d = b - a;
  return d.squaredNorm() > 1e-12 ? std::atan2(d.y(), d.x()) : line_.headingAt(u);
}

LanePath::Sample LanePath::at(double u) const {
  Sample s;
  if (line_.empty()) return s;
  if (u < 0.0) {
    // Before the start (a road user driving onto the map): straight on, along the start heading.
    s = at(0.0);
    s.position += u * Point2(std::cos(s.heading), std::sin(s.heading));
    s.curvature = 0.0;
    s.lane_s += u;
    return s;
  }
  u = std::min(u, line_.length());
  s.heading = headingAt(u);
  const double du = 2.0 * kHeadingHalfWindow;
  const double u_lo = std::max(0.0, u - du);
  const double u_hi = std::min(line_.length(), u + du);
  if (u_hi - u_lo > 1e-9) s.curvature = wrapAngle(headingAt(u_hi) - headingAt(u_lo)) / (u_hi - u_lo);
  s.position = line_.pointAt(u) + lateral_ * Point2(-std::sin(s.heading), std::cos(s.heading));
  // Pieces are ordered by u: the first whose end is at or beyond u holds it.
  auto it = std::lower_bound(pieces_.begin(), pieces_.end(), u, [](const Piece& p, double v) { return p.u1 < v; });
  if (it == pieces_.end()) it = std::prev(pieces_.end());
  s.lane = it->lane;
  const double f = it->u1 > it->u0 ? std::clamp((u - it->u0) / (it->u1 - it->u0), 0.0, 1.0) : 1.0;
  s.lane_s = it->s0 + f * (it->s1 - it->s0);
  return s;
}

// ---------------------------------------------------------------- ground

GroundModel buildGround(const Scenario& scenario, const LaneMap& map) {
  const GroundSpec& g = scenario.ground;
  GroundModel ground = g.type == GroundSpec::Type::kSlope
                           ? GroundModel::slope(g.grade, g.uphill_heading_rad, g.z_m, g.origin)
                           : GroundModel::flat(g.z_m);
  if (g.road_profile) {
    const GroundSpec::LaneRoadProfile& rp = *g.road_profile;
    std::vector<LaneId> ids = rp.lanes;
    if (ids.empty()) {
      for (const Lane& lane : map.lanes()) {
        if (lane.vehicle) ids.push_back(lane.id);
      }
    }
    for (std::size_t i = 0; i < ids.size(); ++i) {
      const Lane* lane = map.find(ids[i]);
      if (lane == nullptr) {
        throw ConfigError(scenario.source + ": ground.road_profile.lanes[" + std::to_string(i) + "]: lane " +
                          std::to_string(ids[i]) + " does not exist in map " + scenario.map);
      }
      // A two-way lanelet gives two lanes on one centre line: one road is enough.
      if (lane->reversed && map.find(-lane->id) != nullptr && rp.lanes.empty()) continue;
      RoadProfile road;
      road.centre_line = simplify(lane->centerline.points(), kRoadSimplifyTolerance);
      const double widest =
          lane->width.empty() ? kDefaultLaneWidth : *std::max_element(lane->width.begin(), lane->width.end());
      road.half_width_m = 0.5 * widest + rp.extra_width_m;
      road.cross_slope = rp.cross_slope;
      road.kerb_height_m = rp.kerb_height_m;
      try {
        ground.addRoad(road);
      } catch (const InvalidArgument& e) {
        throw ConfigError(scenario.source + ": ground.road_profile: lane " + std::to_string(lane->id) + ": " +
                          e.what());
      }
    }
  }
  for (std::size_t i = 0; i < g.roads.size(); ++i) {
    try {
      ground.addRoad(g.roads[i]);
    } catch (const InvalidArgument& e) {
      throw ConfigError(scenario.source + ": ground.roads[" + std::to_string(i) + "]: " + e.what());
    }
  }
  return ground;
}

// ---------------------------------------------------------------- Simulator

Simulator::Simulator(Scenario scenario, const LaneMap& map) : scenario_(std::move(scenario)) {
  validateScenario(scenario_, map);
  const Scenario& s = scenario_;
  const std::string& src = s.source;
  s.ego.speed.validate(src + ": ego.speed");
  ego_path_ = LanePath(map, s.ego.route, s.ego.start_station_m, s.ego.lateral_offset_m, s.ego.lane_change_length_m,
                       src + ": ego.route");
  for (std::size_t i = 0; i < s.actors.size(); ++i) {
    const ActorSpec& a = s.actors[i];
    const std::string base = src + ": actors[" + std::to_string(i) + "]";
    a.speed.validate(base + ".speed");
    if (!(a.length_m > 0.0 && a.width_m > 0.0 && a.height_m > 0.0)) {
      throw ConfigError(base + ".size: length, width and height must be > 0");
    }
    if (!a.waypoints.empty()) {
      actor_paths_.emplace_back(a.waypoints, a.start_station_m, a.lateral_offset_m, base + ".waypoints");
    } else if (a.reverse) {
      actor_paths_.push_back(
          LanePath::reversedLane(map, a.lanes.front(), a.start_station_m, a.lateral_offset_m, base + ".lanes"));
    } else {
      actor_paths_.emplace_back(map, a.lanes, a.start_station_m, a.lateral_offset_m, a.lane_change_length_m,
                                base + ".lanes");
    }
    const double length = actor_paths_.back().length();
    if ((!a.waypoints.empty() || a.reverse) && (a.start_station_m < -kMaxActorLeadInM || a.start_station_m > length)) {
      throw ConfigError(base + ".start_station: station " + std::to_string(a.start_station_m) +
                        " m is off its path (length " + std::to_string(length) + " m)");
    }
    // The profile's clock at each stop: the first time its distance reaches the stop (bisection; distanceAt() is
    // non-decreasing), +infinity when it never does.
    std::vector<double> clocks;
    for (std::size_t k = 0; k < a.stops.size(); ++k) {
      const ActorStop& stop = a.stops[k];
      if (stop.station_m > length) {
        throw ConfigError(base + ".stops[" + std::to_string(k) + "].station: " + std::to_string(stop.station_m) +
                          " m is beyond the end of its path (length " + std::to_string(length) + " m)");
      }
      const double d = stop.station_m - a.start_station_m;
      double lo = 0.0, hi = 1e5;
      if (a.speed.distanceAt(hi) < d) {
        clocks.push_back(std::numeric_limits<double>::infinity());
        continue;
      }
      for (int it = 0; it < 200 && hi - lo > 1e-9; ++it) {
        const double mid = 0.5 * (lo + hi);
        (a.speed.distanceAt(mid) >= d ? hi : lo) = mid;
      }
      clocks.push_back(hi);
    }
    stop_clocks_.push_back(std::move(clocks));
  }

  static_world_.setGround(buildGround(s, map));
  for (std::size_t i = 0; i < s.static_obstacles.size(); ++i) {
    const StaticObstacleSpec& o = s.static_obstacles[i];
    const std::string field = src + ": static_obstacles[" + std::to_string(i) + "]";
    try {
      if (o.type == StaticObstacleSpec::Type::kParkedCar || o.type == StaticObstacleSpec::Type::kBox) {
        OrientedBox2 box;
        box.length = o.length_m;
        box.width = o.width_m;
        box.centre = o.position;
        box.yaw = o.yaw_rad;
        if (o.lane) {
          const LanePath on_lane(map, {*o.lane}, o.station_m, o.lateral_offset_m, 1.0, field + ".lane");
          const LanePath::Sample p = on_lane.at(o.station_m);
          box.centre = p.position;
          box.yaw = wrapAngle(p.heading + o.yaw_rad);
        }
        double z_bottom = 0.0;
        double height = o.height_m;
        if (o.z_bottom_m) {
          z_bottom = *o.z_bottom_m;
        } else {
          footprintHeights(box, o.height_m, &z_bottom, &height);
        }
        BoxObstacle b;
        b.center_xy = box.centre;
        b.yaw_rad = box.yaw;
        b.length_m = box.length;
        b.width_m = box.width;
        b.z_bottom_m = z_bottom;
        b.height_m = height;
        b.object_id = o.id;
        if (o.type == StaticObstacleSpec::Type::kParkedCar) {
          b.label = PointLabel::kRoadUser;
          parked_cars_.push_back({o.id, box, z_bottom, height});
        } else {
          b.label = PointLabel::kStatic;
          b.reflectivity = 0.35f;
        }
        static_world_.addBox(b);
      } else {
        PrismObstacle prism;
        if (o.type == StaticObstacleSpec::Type::kWall) {
          prism = PrismObstacle::wall(o.from, o.to, o.thickness_m, o.height_m, 0.0, o.id);
        } else {
          prism.ring = o.points;
          prism.height_m = o.height_m;
          prism.object_id = o.id;
        }
        if (o.z_bottom_m) {
          prism.z_bottom_m = *o.z_bottom_m;
        } else {
          const auto [lo, hi] = groundRange(static_world_.ground(), prism.ring);
          prism.z_bottom_m = lo;
          prism.height_m = o.height_m + (hi - lo);
        }
        static_world_.addPrism(std::move(prism));
      }
    } catch (const InvalidArgument& e) {
      throw ConfigError(field + ": " + e.what());
    }
  }
}

void Simulator::footprintHeights(const OrientedBox2& box, double height, double* z_bottom, double* box_height) const {
  std::vector<Point2> pts = box.corners();
  pts.push_back(box.centre);
  const auto [lo, hi] = groundRange(static_world_.ground(), pts);
  // Standing on the lowest point keeps the box closed to the ground; the top stays height above the highest point.
  *z_bottom = lo;
  *box_height = height + (hi - lo);
}

std::int64_t Simulator::scanCount() const {
  return static_cast<std::int64_t>(std::floor(scenario_.duration_s * lidarSpec().rotation_rate_hz + 1e-9));
}

double Simulator::scanTime(std::int64_t k) const { return static_cast<double>(k) / lidarSpec().rotation_rate_hz; }

std::int64_t Simulator::tfCount() const {
  return static_cast<std::int64_t>(std::floor(scenario_.duration_s * scenario_.tf_rate_hz + 1e-9)) + 1;
}

double Simulator::tfTime(std::int64_t i) const { return static_cast<double>(i) / scenario_.tf_rate_hz; }

std::int64_t Simulator::stampAt(double t_s) const {
  return scenario_.start_stamp_ns + static_cast<std::int64_t>(std::llround(t_s * 1e9));
}

std::uint64_t Simulator::scanSeed(std::int64_t k) const {
  return splitMix64(splitMix64(scenario_.seed) ^ static_cast<std::uint64_t>(k));
}

EgoPose Simulator::egoAt(double t_s) const {
  const double t = std::max(0.0, t_s);
  const EgoSpec& ego = scenario_.ego;
  EgoPose pose;
  pose.t_s = t;
  pose.stamp_ns = stampAt(t);
  double u = ego.start_station_m + ego.speed.distanceAt(t);
  pose.speed = ego.speed.speedAt(t);
  if (u >= ego_path_.length()) {
    u = ego_path_.length();
    pose.speed = 0.0;
    pose.at_route_end = true;
  }
  const LanePath::Sample p = ego_path_.at(u);
  pose.position = p.position;
  pose.yaw = p.heading;
  pose.velocity = pose.speed * Eigen::Vector2d(std::cos(p.heading), std::sin(p.heading));
  pose.yaw_rate = p.curvature * pose.speed;
  pose.lane = p.lane;
  pose.lane_s = p.lane_s;
  pose.route_s = u;
  pose.base_in_world = basePose(static_world_.ground(), p.position, p.heading);
  return pose;
}

Eigen::Isometry3d Simulator::sensorAt(double t_s) const { return mount().sensorInWorld(egoAt(t_s).base_in_world); }

SensorPoseAtTime Simulator::sweepPose(std::int64_t k) const {
  const double t0 = scanTime(k);
  const double period = lidarSpec().sweepPeriod();
  const int knots = std::max(1, static_cast<int>(std::ceil(period / kSweepKnotInterval - 1e-9)));
  auto rotations = std::make_shared<std::vector<Eigen::Quaterniond>>();
  auto positions = std::make_shared<std::vector<Eigen::Vector3d>>();
  for (int j = 0; j <= knots; ++j) {
    const Eigen::Isometry3d pose = sensorAt(t0 + period * j / knots);
    rotations->emplace_back(pose.rotation());
    positions->push_back(pose.translation());
  }
  return [rotations, positions, period, knots](double dt) {
    const double x = std::clamp(dt / period, 0.0, 1.0) * knots;
    const int j = std::min(knots - 1, static_cast<int>(std::floor(x)));
    const double f = x - j;
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = (*rotations)[j].slerp(f, (*rotations)[j + 1]).toRotationMatrix();
    pose.translation() = (1.0 - f) * (*positions)[j] + f * (*positions)[j + 1];
    return pose;
  };
}

ActorState Simulator::actorAt(std::size_t i, double t_s) const {
  const ActorSpec& a = scenario_.actors[i];
  const LanePath& path = actor_paths_[i];
  const double t = std::max(0.0, t_s);
  ActorState st;
  st.id = a.id;
  st.cls = a.cls;
  st.shape = a.shape;
  // The profile's clock: from the start delay on, paused while it waits at a stop.
  double clock = t - a.start_delay_s;
  st.waiting = clock < 0.0;
  clock = std::max(0.0, clock);
  for (std::size_t k = 0; k < a.stops.size() && !st.waiting; ++k) {
    const double reached = stop_clocks_[i][k];
    if (clock <= reached) break;
    if (clock <= reached + a.stops[k].wait_s) {
      clock = reached;
      st.waiting = true;
      break;
    }
    clock -= a.stops[k].wait_s;
  }
  double u = a.start_station_m + a.speed.distanceAt(clock);
  st.speed = st.waiting ? 0.0 : a.speed.speedAt(clock);
  if (u >= path.length()) {  // ran off the end of its lanes: it stops there
    u = path.length();
    st.speed = 0.0;
    st.at_path_end = true;
  }
  const LanePath::Sample p = path.at(u);
  st.box.centre = p.position;
  st.box.yaw = p.heading;
  st.box.length = a.length_m;
  st.box.width = a.width_m;
  footprintHeights(st.box, a.height_m, &st.z_bottom, &st.height);
  st.velocity = st.speed * Eigen::Vector2d(std::cos(p.heading), std::sin(p.heading));
  st.yaw_rate = p.curvature * st.speed;
  st.lane = p.lane;
  st.lane_s = p.lane_s;
  st.path_s = u;
  return st;
}

std::vector<ActorState> Simulator::actorsAt(double t_s) const {
  std::vector<ActorState> out;
  out.reserve(scenario_.actors.size());
  for (std::size_t i = 0; i < scenario_.actors.size(); ++i) out.push_back(actorAt(i, t_s));
  return out;
}

std::vector<TrackedObject> Simulator::truthAt(double t_s) const {
  const double t = std::max(0.0, t_s);
  const auto hits = static_cast<std::uint32_t>(std::floor(t * lidarSpec().rotation_rate_hz + 1e-9)) + 1;
  std::vector<TrackedObject> out;
  out.reserve(scenario_.actors.size() + parked_cars_.size());
  for (const ActorState& a : actorsAt(t)) {
    TrackedObject o;
    o.id = a.id;
    o.cls = a.cls;
    o.box = a.box;
    o.z_bottom = a.z_bottom;
    o.height = a.height;
    o.velocity = a.velocity;
    o.yaw_rate = a.yaw_rate;
    o.quality = 1.0;
    o.age = t;
    o.hits = hits;
    o.moving = a.speed > kMovingSpeed;
    out.push_back(o);
  }
  for (const ParkedCar& c : parked_cars_) {
    TrackedObject o;
    o.id = c.id;
    o.cls = ObjectClass::Car;
    o.box = c.box;
    o.z_bottom = c.z_bottom;
    o.height = c.height;
    o.quality = 1.0;
    o.age = t;
    o.hits = hits;
    out.push_back(o);
  }
  return out;
}

LidarWorld Simulator::worldAt(double t_s) const {
  LidarWorld world = static_world_;
  constexpr double kTwoPi = 6.283185307179586;
  for (const ActorState& a : actorsAt(t_s)) {
    BoxObstacle b;
    b.center_xy = a.box.centre;
    b.yaw_rad = a.box.yaw;
    b.length_m = a.box.length;
    b.width_m = a.box.width;
    b.z_bottom_m = a.z_bottom;
    b.height_m = a.height;
    // Straight-line motion during the 0.1 s sweep: a turning car's heading changes by well under a degree.
    b.velocity_xy = a.velocity;
    b.label = PointLabel::kRoadUser;
    b.object_id = a.id;
    b.reflectivity = a.cls == ObjectClass::Pedestrian ? 0.3f : (a.shape == RoadUserShape::kCyclist ? 0.5f : 0.6f);
    for (const BoxObstacle& part : roadUserParts(a.shape, b, kTwoPi * a.path_s / kGaitCycleM)) world.addBox(part);
  }
  return world;
}

Frame Simulator::frame(std::int64_t k, const ScanOptions& options) const {
  Frame f;
  frame(k, &f, options);
  return f;
}

void Simulator::frame(std::int64_t k, Frame* out, const ScanOptions& options) const {
  if (k < 0 || k >= scanCount()) {
    throw InvalidArgument("Simulator::frame: scan index " + std::to_string(k) + " outside [0, " +
                          std::to_string(scanCount()) + ")");
  }
  Frame& f = *out;
  f.index = k;
  f.t_s = scanTime(k);
  f.stamp_ns = stampAt(f.t_s);
  f.ego = egoAt(f.t_s);
  f.ego_end = egoAt(f.t_s + lidarSpec().sweepPeriod());
  f.sensor_start = mount().sensorInWorld(f.ego.base_in_world);
  f.sensor_end = mount().sensorInWorld(f.ego_end.base_in_world);
  f.actors = actorsAt(f.t_s);
  f.truth = truthAt(f.t_s);
  f.world = worldAt(f.t_s);
  std::mt19937_64 rng(scanSeed(k));
  f.stats = scan(lidarSpec(), sweepPose(k), f.world, rng, f.points, options);
}

}  // namespace core
}  // namespace interaction_lane_grid
