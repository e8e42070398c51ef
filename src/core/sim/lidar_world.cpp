#include "interaction_lane_grid/core/sim/lidar_world.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "interaction_lane_grid/core/common/errors.hpp"

namespace interaction_lane_grid {
namespace core {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kTwoPi = 2.0 * kPi;
constexpr double kInf = std::numeric_limits<double>::infinity();
// Hits closer than this are the ray's own origin surface (e.g. a ray leaving a face), not a new surface.
constexpr double kMinHitDistance = 1e-9;
// Azimuth bins of the broad phase: 0.5 deg, a few VLP columns each.
constexpr int kBins = 720;
constexpr double kBinWidth = kTwoPi / kBins;
// Ground march: smallest step [m] (bounds the work near grazing surfaces) and final bracket width [m].
constexpr double kMarchMinStep = 0.02;
constexpr double kMarchTolerance = 1e-4;
constexpr int kMarchMaxSteps = 20000;

void require(bool ok, const std::string& message) {
  if (!ok) throw InvalidArgument(message);
}

bool finite2(const Eigen::Vector2d& v) { return std::isfinite(v.x()) && std::isfinite(v.y()); }

double cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

/// Angle in [0, 2*pi).
double wrapTwoPi(double a) {
  a = std::fmod(a, kTwoPi);
  if (a < 0.0) a += kTwoPi;
  if (a >= kTwoPi) a = 0.0;  // -tiny + 2*pi rounds to 2*pi
  return a;
}

double pointSegmentDistance2(double px, double py, double ax, double ay, double ex, double ey, double inv_len2) {
  const double wx = px - ax;
  const double wy = py - ay;
  const double s = std::clamp((wx * ex + wy * ey) * inv_len2, 0.0, 1.0);
  const double dx = wx - s * ex;
  const double dy = wy - s * ey;
  return dx * dx + dy * dy;
}

double pointSegmentDistance(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d e = b - a;
  const double len2 = e.squaredNorm();
  if (len2 <= 0.0) return (p - a).norm();
  return std::sqrt(pointSegmentDistance2(p.x(), p.y(), a.x(), a.y(), e.x(), e.y(), 1.0 / len2));
}

/// Polygon without the optional closing vertex and without repeated consecutive vertices.
std::vector<Eigen::Vector2d> cleanRing(const std::vector<Eigen::Vector2d>& ring) {
  std::vector<Eigen::Vector2d> out;
  out.reserve(ring.size());
  for (const Eigen::Vector2d& p : ring) {
    if (out.empty() || (p - out.back()).norm() > 1e-9) out.push_back(p);
  }
  while (out.size() > 1 && (out.front() - out.back()).norm() <= 1e-9) out.pop_back();
  return out;
}

double signedArea(const std::vector<Eigen::Vector2d>& ring) {
  double a = 0.0;
  for (std::size_t i = 0; i < ring.size(); ++i) a += cross2(ring[i], ring[(i + 1) % ring.size()]);
  return 0.5 * a;
}

bool pointInPolygon(const std::vector<Eigen::Vector2d>& v, double x, double y) {
  bool inside = false;
  for (std::size_t i = 0, j = v.size() - 1; i < v.size(); j = i++) {
    if ((v[i].y() > y) != (v[j].y() > y)) {
      const double xc = v[j].x() + (y - v[j].y()) * (v[i].x() - v[j].x()) / (v[i].y() - v[j].y());
      if (x < xc) inside = !inside;
    }
  }
  return inside;
}

/// World azimuth interval [lo, lo + span] (span >= 2*pi: every direction) under which the polygon can be seen from
/// any point within rho of m. Exact for the footprint seen from m (walk of the unwrapped bearing along the boundary),
/// widened by the largest bearing change a shift of rho can cause.
struct AngularInterval {
  double lo = 0.0;
  double span = kTwoPi;
  bool full() const { return span >= kTwoPi; }
};

AngularInterval polygonInterval(const Eigen::Vector2d* pts, std::size_t n, const Eigen::Vector2d& m, double rho) {
  AngularInterval full;
  double dmin = kInf;
  double cum = 0.0;
  double lo = 0.0;
  double hi = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d a = pts[i] - m;
    const Eigen::Vector2d b = pts[(i + 1) % n] - m;
    dmin = std::min(dmin, pointSegmentDistance(Eigen::Vector2d::Zero(), a, b));
    cum += std::atan2(cross2(a, b), a.dot(b));
    lo = std::min(lo, cum);
    hi = std::max(hi, cum);
  }
  // |winding| ~ 2*pi: m is inside; near the boundary the bearing is unbounded.
  if (std::fabs(cum) > kPi || dmin <= rho + 1e-9) return full;
  const double pad = std::asin(std::min(1.0, rho / dmin)) + 1e-9;
  const double span = hi - lo + 2.0 * pad;
  if (span >= kTwoPi) return full;
  const Eigen::Vector2d a0 = pts[0] - m;
  return {std::atan2(a0.y(), a0.x()) + lo - pad, span};
}

bool overlaps(const AngularInterval& a, double lo, double span) {
  if (a.full() || span >= kTwoPi) return true;
  return wrapTwoPi(lo - a.lo) <= a.span || wrapTwoPi(a.lo - lo) <= span;
}

int binOf(double angle) { return std::min(kBins - 1, static_cast<int>(wrapTwoPi(angle) / kBinWidth)); }

}  // namespace

// ---------------------------------------------------------------- ground

GroundModel GroundModel::flat(double z_m) {
  require(std::isfinite(z_m), "GroundModel::flat: height must be finite");
  GroundModel g;
  g.z0_ = z_m;
  return g;
}

GroundModel GroundModel::slope(double grade, double uphill_direction_rad, double z_at_origin_m,
                               const Eigen::Vector2d& origin) {
  require(
      std::isfinite(grade) && std::isfinite(uphill_direction_rad) && std::isfinite(z_at_origin_m) && finite2(origin),
      "GroundModel::slope: arguments must be finite");
  GroundModel g;
  g.z0_ = z_at_origin_m;
  g.origin_ = origin;
  g.gradient_ = grade * Eigen::Vector2d(std::cos(uphill_direction_rad), std::sin(uphill_direction_rad));
  return g;
}

void GroundModel::addRoad(RoadProfile road) {
  road.centre_line = cleanRing(road.centre_line);
  require(road.centre_line.size() >= 2, "GroundModel::addRoad: centre line needs at least 2 distinct points");
  for (const Eigen::Vector2d& p : road.centre_line) require(finite2(p), "GroundModel::addRoad: non-finite point");
  require(std::isfinite(road.half_width_m) && road.half_width_m > 0.0,
          "GroundModel::addRoad: half_width_m must be > 0");
  require(std::isfinite(road.cross_slope) && std::isfinite(road.kerb_height_m),
          "GroundModel::addRoad: cross_slope and kerb_height_m must be finite");
  roads_.push_back(std::move(road));
}

double GroundModel::planeHeight(double x_m, double y_m) const {
  return z0_ + gradient_.x() * (x_m - origin_.x()) + gradient_.y() * (y_m - origin_.y());
}

double GroundModel::height(double x_m, double y_m) const {
  double z = planeHeight(x_m, y_m);
  if (roads_.empty()) return z;
  double offset = kInf;
  const Eigen::Vector2d p(x_m, y_m);
  for (const RoadProfile& road : roads_) {
    offset = std::min(offset, roadSurfaceOffset(road, distanceToPolyline(road.centre_line, p)));
  }
  return z + offset;
}

Eigen::Vector3d GroundModel::planeNormal() const {
  return Eigen::Vector3d(-gradient_.x(), -gradient_.y(), 1.0).normalized();
}

void GroundModel::setReflectivity(float reflectivity) {
  require(std::isfinite(reflectivity) && reflectivity >= 0.0f && reflectivity <= 1.0f,
          "GroundModel::setReflectivity: must be in [0, 1]");
  reflectivity_ = reflectivity;
}

double roadSurfaceOffset(const RoadProfile& road, double distance_m) {
  if (distance_m < road.half_width_m) return -road.cross_slope * distance_m;
  return -road.cross_slope * road.half_width_m + road.kerb_height_m;
}

double distanceToPolyline(const std::vector<Eigen::Vector2d>& line, const Eigen::Vector2d& p) {
  require(!line.empty(), "distanceToPolyline: empty polyline");
  if (line.size() == 1) return (p - line.front()).norm();
  double d = kInf;
  for (std::size_t i = 0; i + 1 < line.size(); ++i) d = std::min(d, pointSegmentDistance(p, line[i], line[i + 1]));
  return d;
}

// ---------------------------------------------------------------- obstacles

bool BoxObstacle::contains(const Eigen::Vector3d& p, double time_s, double margin_m) const {
  const Eigen::Vector2d c = center_xy + time_s * velocity_xy;
  const double cy = std::cos(yaw_rad);
  const double sy = std::sin(yaw_rad);
  const double dx = p.x() - c.x();
  const double dy = p.y() - c.y();
  const double lx = cy * dx + sy * dy;
  const double ly = -sy * dx + cy * dy;
  return std::fabs(lx) <= 0.5 * length_m + margin_m && std::fabs(ly) <= 0.5 * width_m + margin_m &&
         p.z() >= z_bottom_m - margin_m && p.z() <= z_bottom_m + height_m + margin_m;
}

PrismObstacle PrismObstacle::wall(const Eigen::Vector2d& a, const Eigen::Vector2d& b, double thickness_m,
                                  double height_m, double z_bottom_m, std::int32_t object_id) {
  require(finite2(a) && finite2(b) && (b - a).norm() > 1e-9, "PrismObstacle::wall: needs two distinct finite points");
  require(std::isfinite(thickness_m) && thickness_m > 0.0, "PrismObstacle::wall: thickness must be > 0");
  const Eigen::Vector2d e = (b - a).normalized();
  const Eigen::Vector2d n = 0.5 * thickness_m * Eigen::Vector2d(-e.y(), e.x());
  PrismObstacle p;
  p.ring = {a - n, b - n, b + n, a + n};
  p.z_bottom_m = z_bottom_m;
  p.height_m = height_m;
  p.object_id = object_id;
  return p;
}

std::vector<BoxObstacle> roadUserParts(RoadUserShape shape, const BoxObstacle& envelope, double gait_phase_rad) {
  const BoxObstacle& e = envelope;
  require(std::isfinite(e.length_m) && std::isfinite(e.width_m) && std::isfinite(e.height_m) && e.length_m > 0.0 &&
              e.width_m > 0.0 && e.height_m > 0.0 && std::isfinite(gait_phase_rad),
          "roadUserParts: envelope size must be > 0 and the gait phase finite");
  if (shape == RoadUserShape::kBox) return {e};
  const Eigen::Vector2d along(std::cos(e.yaw_rad), std::sin(e.yaw_rad)), left(-along.y(), along.x());
  const double L = e.length_m, W = e.width_m, H = e.height_m;
  std::vector<BoxObstacle> parts;
  // A part as fractions of the envelope: centre offsets (along, left), sizes (along, across), heights (from, to).
  auto part = [&](double du, double dv, double fl, double fw, double z0, double z1) {
    BoxObstacle b = e;
    b.center_xy = e.center_xy + du * L * along + dv * W * left;
    b.length_m = fl * L;
    b.width_m = fw * W;
    b.z_bottom_m = e.z_bottom_m + z0 * H;
    b.height_m = (z1 - z0) * H;
    parts.push_back(b);
  };
  if (shape == RoadUserShape::kPedestrian) {
    const double swing = 0.25 * std::sin(gait_phase_rad);  // the legs' offsets along the heading (|.| <= 0.25 L)
    part(swing, 0.2, 0.25, 0.25, 0.0, 0.5);                // left leg
    part(-swing, -0.2, 0.25, 0.25, 0.0, 0.5);              // right leg
    part(0.0, 0.0, 0.4, 0.8, 0.5, 0.84);                   // torso and arms
    part(0.0, 0.0, 0.3, 0.3, 0.84, 1.0);                   // head
  } else {
    part(0.32, 0.0, 0.36, 0.07, 0.0, 0.36);   // front wheel
    part(-0.32, 0.0, 0.36, 0.07, 0.0, 0.36);  // rear wheel
    part(0.0, 0.0, 0.5, 0.07, 0.3, 0.42);     // frame
    part(0.28, 0.0, 0.05, 1.0, 0.55, 0.59);   // handlebar: the whole width
    part(-0.05, 0.2, 0.15, 0.2, 0.3, 0.55);   // rider's left leg
    part(-0.05, -0.2, 0.15, 0.2, 0.3, 0.55);  // right leg
    part(-0.08, 0.0, 0.2, 0.65, 0.55, 0.85);  // torso
    part(0.12, 0.0, 0.25, 0.7, 0.62, 0.67);   // arms to the bar
    part(-0.03, 0.0, 0.12, 0.35, 0.85, 1.0);  // head
  }
  return parts;
}

std::size_t LidarWorld::addBox(const BoxObstacle& box) {
  require(
      finite2(box.center_xy) && finite2(box.velocity_xy) && std::isfinite(box.z_bottom_m) && std::isfinite(box.yaw_rad),
      "LidarWorld::addBox: pose and velocity must be finite");
  require(std::isfinite(box.length_m) && std::isfinite(box.width_m) && std::isfinite(box.height_m) &&
              box.length_m > 0.0 && box.width_m > 0.0 && box.height_m > 0.0,
          "LidarWorld::addBox: length, width and height must be > 0");
  require(std::isfinite(box.reflectivity) && box.reflectivity >= 0.0f && box.reflectivity <= 1.0f,
          "LidarWorld::addBox: reflectivity must be in [0, 1]");
  boxes_.push_back(box);
  return boxes_.size() - 1;
}

std::size_t LidarWorld::addPrism(PrismObstacle prism) {
  for (const Eigen::Vector2d& p : prism.ring) require(finite2(p), "LidarWorld::addPrism: non-finite vertex");
  prism.ring = cleanRing(prism.ring);
  require(prism.ring.size() >= 3 && std::fabs(signedArea(prism.ring)) > 1e-12,
          "LidarWorld::addPrism: ring needs >= 3 vertices and a non-zero area");
  require(std::isfinite(prism.z_bottom_m) && std::isfinite(prism.height_m) && prism.height_m > 0.0,
          "LidarWorld::addPrism: height must be > 0");
  require(std::isfinite(prism.reflectivity) && prism.reflectivity >= 0.0f && prism.reflectivity <= 1.0f,
          "LidarWorld::addPrism: reflectivity must be in [0, 1]");
  prisms_.push_back(std::move(prism));
  return prisms_.size() - 1;
}

void LidarWorld::clearObstacles() {
  boxes_.clear();
  prisms_.clear();
}

std::optional<RayHit> LidarWorld::castRay(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double max_range_m,
                                          double time_s) const {
  require(origin.allFinite() && dir.allFinite() && std::fabs(dir.norm() - 1.0) < 1e-6,
          "LidarWorld::castRay: origin must be finite and dir a unit vector");
  require(std::isfinite(time_s) && time_s >= 0.0, "LidarWorld::castRay: time must be >= 0");
  SweepRayCaster caster(*this, origin.head<2>(), 0.0, time_s);
  caster.beginColumn(origin, 0.0, kTwoPi, time_s);
  RayHit hit;
  if (!caster.cast(dir, max_range_m, &hit)) return std::nullopt;
  return hit;
}

// ---------------------------------------------------------------- sweep ray caster

struct SweepRayCaster::Impl {
  struct Box {
    double cx, cy, vx, vy, c, s, hl, hw, zb, zt;
    PointLabel label;
    std::int32_t id;
    float refl;
  };
  struct Prism {
    std::vector<Eigen::Vector2d> v;
    double zb, zt, min_x, min_y, max_x, max_y;
    PointLabel label;
    std::int32_t id;
    float refl;
  };
  struct Road {
    double w, s, h, far;  // far: surface offset beyond the kerb
    double pmin, pmax;    // range of the surface offset
  };
  struct Seg {
    double ax, ay, ex, ey, inv_len2;
    int road;
  };
  struct BoxCandidate {
    int index;
    double qx, qy;  // column origin in the box frame at the column time
  };

  // Scene, compiled once per sweep.
  std::vector<Box> boxes;
  std::vector<Prism> prisms;
  std::vector<Road> roads;
  std::vector<Seg> segs;
  double z0 = 0.0, gx = 0.0, gy = 0.0;  // base plane z = z0 + gx x + gy y
  double lipschitz = 0.0;  // max |cross slope|: bound on the road offset's horizontal slope away from kerbs
  Eigen::Vector3d ground_normal = Eigen::Vector3d::UnitZ();
  float ground_refl = 0.0f;

  // Broad phase: item = box | prism | road segment, in that order.
  std::vector<AngularInterval> intervals;
  std::vector<int> always;  // items visible at every azimuth
  std::vector<int> bin_start;
  std::vector<int> bin_items;
  std::vector<std::uint32_t> stamp;
  std::uint32_t current_stamp = 0;

  // Current column.
  Eigen::Vector3d o = Eigen::Vector3d::Zero();
  double time = 0.0;
  std::vector<BoxCandidate> cand_boxes;
  std::vector<int> cand_prisms;
  std::vector<int> cand_segs;  // sorted by road
  std::vector<std::uint8_t> road_seen;
  double r_const = 0.0;  // road offset contributed by roads with no segment near this column
  double band_lo = 0.0, band_hi = 0.0;

  Impl(const LidarWorld& world, const Eigen::Vector2d& m, double rho, double duration) {
    require(finite2(m) && std::isfinite(rho) && rho >= 0.0 && std::isfinite(duration) && duration >= 0.0,
            "SweepRayCaster: sweep centre, radius and duration must be finite and >= 0");
    const GroundModel& g = world.ground();
    z0 = g.planeHeight(0.0, 0.0);
    gx = g.planeGradient().x();
    gy = g.planeGradient().y();
    ground_normal = g.planeNormal();
    ground_refl = g.reflectivity();

    for (const BoxObstacle& b : world.boxes()) {
      boxes.push_back({b.center_xy.x(), b.center_xy.y(), b.velocity_xy.x(), b.velocity_xy.y(), std::cos(b.yaw_rad),
                       std::sin(b.yaw_rad), 0.5 * b.length_m, 0.5 * b.width_m, b.z_bottom_m, b.z_bottom_m + b.height_m,
                       b.label, b.object_id, b.reflectivity});
      // Footprint at mid-sweep grown by half the sweep's travel covers every position during the sweep.
      const Box& c = boxes.back();
      const double grow = 0.5 * duration * b.velocity_xy.norm() + 1e-6;
      const Eigen::Vector2d mid = b.center_xy + 0.5 * duration * b.velocity_xy;
      const Eigen::Vector2d ax = (c.hl + grow) * Eigen::Vector2d(c.c, c.s);
      const Eigen::Vector2d ay = (c.hw + grow) * Eigen::Vector2d(-c.s, c.c);
      const Eigen::Vector2d corners[4] = {mid + ax + ay, mid - ax + ay, mid - ax - ay, mid + ax - ay};
      intervals.push_back(polygonInterval(corners, 4, m, rho));
    }
    for (const PrismObstacle& p : world.prisms()) {
      Prism c{p.ring,      p.z_bottom_m,  p.z_bottom_m + p.height_m, kInf, kInf, -kInf, -kInf, p.label,
              p.object_id, p.reflectivity};
      for (const Eigen::Vector2d& v : c.v) {
        c.min_x = std::min(c.min_x, v.x());
        c.min_y = std::min(c.min_y, v.y());
        c.max_x = std::max(c.max_x, v.x());
        c.max_y = std::max(c.max_y, v.y());
      }
      intervals.push_back(polygonInterval(c.v.data(), c.v.size(), m, rho));
      prisms.push_back(std::move(c));
    }
    for (const RoadProfile& r : g.roads()) {
      const double edge = -r.cross_slope * r.half_width_m;
      const double far = edge + r.kerb_height_m;
      roads.push_back({r.half_width_m, r.cross_slope, r.kerb_height_m, far, std::min({0.0, edge, far}),
                       std::max({0.0, edge, far})});
      lipschitz = std::max(lipschitz, std::fabs(r.cross_slope));
      for (std::size_t i = 0; i + 1 < r.centre_line.size(); ++i) {
        const Eigen::Vector2d a = r.centre_line[i];
        const Eigen::Vector2d b = r.centre_line[i + 1];
        const Eigen::Vector2d e = b - a;
        segs.push_back({a.x(), a.y(), e.x(), e.y(), 1.0 / e.squaredNorm(), static_cast<int>(roads.size() - 1)});
        // Rectangle holding every point within half_width (+ margin) of the segment: outside it this segment
        // cannot change the road offset nor put a kerb line on the ray.
        const double grow = r.half_width_m + 0.05;
        const Eigen::Vector2d u = e.normalized() * grow;
        const Eigen::Vector2d n(-u.y(), u.x());
        const Eigen::Vector2d corners[4] = {a - u - n, b + u - n, b + u + n, a - u + n};
        intervals.push_back(polygonInterval(corners, 4, m, rho));
      }
    }
    buildBins();
    stamp.assign(intervals.size(), 0);
    road_seen.assign(roads.size(), 0);
    cand_boxes.reserve(boxes.size());
    cand_prisms.reserve(prisms.size());
    cand_segs.reserve(segs.size());
  }

  void buildBins() {
    bin_start.assign(kBins + 1, 0);
    auto for_each_bin = [](const AngularInterval& iv, auto&& fn) {
      const int b0 = binOf(iv.lo);
      const int b1 = binOf(iv.lo + iv.span);
      for (int b = b0;; b = (b + 1) % kBins) {
        fn(b);
        if (b == b1) break;
      }
    };
    // Spans close to 2*pi would wrap onto their first bin: treat them as full.
    auto is_full = [](const AngularInterval& iv) { return iv.span >= kTwoPi - 2.0 * kBinWidth; };
    for (std::size_t i = 0; i < intervals.size(); ++i) {
      if (is_full(intervals[i])) continue;
      for_each_bin(intervals[i], [&](int b) { ++bin_start[b + 1]; });
    }
    for (int b = 0; b < kBins; ++b) bin_start[b + 1] += bin_start[b];
    bin_items.assign(bin_start[kBins], 0);
    std::vector<int> fill(bin_start.begin(), bin_start.end() - 1);
    for (std::size_t i = 0; i < intervals.size(); ++i) {
      if (is_full(intervals[i])) {
        always.push_back(static_cast<int>(i));
        continue;
      }
      for_each_bin(intervals[i], [&](int b) { bin_items[fill[b]++] = static_cast<int>(i); });
    }
  }

  void addCandidate(int item, double lo, double span) {
    if (stamp[item] == current_stamp) return;
    stamp[item] = current_stamp;
    if (!overlaps(intervals[item], lo, span)) return;
    const int nb = static_cast<int>(boxes.size());
    const int np = static_cast<int>(prisms.size());
    if (item < nb) {
      cand_boxes.push_back({item, 0.0, 0.0});
    } else if (item < nb + np) {
      cand_prisms.push_back(item - nb);
    } else {
      cand_segs.push_back(item - nb - np);
    }
  }

  void beginColumn(const Eigen::Vector3d& origin, double lo, double span, double t) {
    o = origin;
    time = t;
    cand_boxes.clear();
    cand_prisms.clear();
    cand_segs.clear();
    if (++current_stamp == 0) {  // wrapped: old stamps could collide
      std::fill(stamp.begin(), stamp.end(), 0);
      current_stamp = 1;
    }
    if (span >= kTwoPi - 2.0 * kBinWidth) {
      for (std::size_t i = 0; i < intervals.size(); ++i) addCandidate(static_cast<int>(i), 0.0, kTwoPi);
    } else {
      for (int item : always) addCandidate(item, lo, span);
      const int b0 = binOf(lo);
      const int b1 = binOf(lo + span);
      for (int b = b0;; b = (b + 1) % kBins) {
        for (int k = bin_start[b]; k < bin_start[b + 1]; ++k) addCandidate(bin_items[k], lo, span);
        if (b == b1) break;
      }
    }
    // Canonical order: results never depend on the binning.
    std::sort(cand_boxes.begin(), cand_boxes.end(),
              [](const BoxCandidate& a, const BoxCandidate& b) { return a.index < b.index; });
    std::sort(cand_prisms.begin(), cand_prisms.end());
    std::sort(cand_segs.begin(), cand_segs.end());  // segments are stored road by road
    for (BoxCandidate& c : cand_boxes) {
      const Box& b = boxes[c.index];
      const double dx = o.x() - (b.cx + b.vx * t);
      const double dy = o.y() - (b.cy + b.vy * t);
      c.qx = b.c * dx + b.s * dy;
      c.qy = -b.s * dx + b.c * dy;
    }
    // Road offset band for this column; roads with no nearby segment sit at their sidewalk level along every ray.
    if (roads.empty()) {
      r_const = 0.0;
      band_lo = band_hi = 0.0;
      return;
    }
    std::fill(road_seen.begin(), road_seen.end(), 0);
    for (int s : cand_segs) road_seen[segs[s].road] = 1;
    r_const = kInf;
    double cand_lo = kInf;
    double cand_hi = kInf;
    for (std::size_t i = 0; i < roads.size(); ++i) {
      if (road_seen[i]) {
        cand_lo = std::min(cand_lo, roads[i].pmin);
        cand_hi = std::min(cand_hi, roads[i].pmax);
      } else {
        r_const = std::min(r_const, roads[i].far);
      }
    }
    band_lo = std::min(r_const, cand_lo);
    band_hi = std::min(r_const, cand_hi);
  }

  // ---- narrow phase

  void castBoxes(const Eigen::Vector3d& d, double* best, RayHit* hit, bool* found) const {
    for (const BoxCandidate& cand : cand_boxes) {
      const Box& b = boxes[cand.index];
      const double q[3] = {cand.qx, cand.qy, o.z()};
      const double v[3] = {b.c * d.x() + b.s * d.y(), -b.s * d.x() + b.c * d.y(), d.z()};
      const double lo[3] = {-b.hl, -b.hw, b.zb};
      const double hi[3] = {b.hl, b.hw, b.zt};
      double t_near = -kInf;
      double t_far = kInf;
      int axis = -1;
      bool miss = false;
      for (int k = 0; k < 3 && !miss; ++k) {
        if (std::fabs(v[k]) < 1e-15) {
          miss = q[k] < lo[k] || q[k] > hi[k];
          continue;
        }
        const double inv = 1.0 / v[k];
        double t1 = (lo[k] - q[k]) * inv;
        double t2 = (hi[k] - q[k]) * inv;
        if (t1 > t2) std::swap(t1, t2);
        if (t1 > t_near) {
          t_near = t1;
          axis = k;
        }
        t_far = std::min(t_far, t2);
        miss = t_near > t_far;
      }
      // t_near <= 0: the box is behind, or the origin is inside it (seen from inside: no return).
      if (miss || axis < 0 || t_near <= kMinHitDistance || t_near >= *best) continue;
      *best = t_near;
      *found = true;
      Eigen::Vector3d n_local = Eigen::Vector3d::Zero();
      n_local[axis] = v[axis] > 0.0 ? -1.0 : 1.0;
      hit->normal =
          Eigen::Vector3d(b.c * n_local.x() - b.s * n_local.y(), b.s * n_local.x() + b.c * n_local.y(), n_local.z());
      hit->label = b.label;
      hit->object_id = b.id;
      hit->reflectivity = b.refl;
    }
  }

  void castPrisms(const Eigen::Vector3d& d, double* best, RayHit* hit, bool* found) const {
    const Eigen::Vector2d dxy = d.head<2>();
    const Eigen::Vector2d oxy = o.head<2>();
    for (int index : cand_prisms) {
      const Prism& p = prisms[index];
      const std::size_t n = p.v.size();
      for (std::size_t i = 0; i < n; ++i) {
        const Eigen::Vector2d& a = p.v[i];
        const Eigen::Vector2d e = p.v[(i + 1) % n] - a;
        const double denom = cross2(dxy, e);
        if (std::fabs(denom) < 1e-15) continue;  // parallel to the wall: the caps or neighbours catch it
        const Eigen::Vector2d w = a - oxy;
        const double t = cross2(w, e) / denom;
        if (t <= kMinHitDistance || t >= *best) continue;
        const double s = cross2(w, dxy) / denom;
        if (s < 0.0 || s > 1.0) continue;
        const double z = o.z() + t * d.z();
        if (z < p.zb || z > p.zt) continue;
        *best = t;
        *found = true;
        Eigen::Vector2d nxy = Eigen::Vector2d(e.y(), -e.x()).normalized();
        if (nxy.dot(dxy) > 0.0) nxy = -nxy;
        hit->normal = Eigen::Vector3d(nxy.x(), nxy.y(), 0.0);
        hit->label = p.label;
        hit->object_id = p.id;
        hit->reflectivity = p.refl;
      }
      if (std::fabs(d.z()) < 1e-15) continue;
      for (double zc : {p.zt, p.zb}) {
        const double t = (zc - o.z()) / d.z();
        if (t <= kMinHitDistance || t >= *best) continue;
        const double x = o.x() + t * d.x();
        const double y = o.y() + t * d.y();
        if (x < p.min_x || x > p.max_x || y < p.min_y || y > p.max_y || !pointInPolygon(p.v, x, y)) continue;
        *best = t;
        *found = true;
        hit->normal = Eigen::Vector3d(0.0, 0.0, d.z() < 0.0 ? 1.0 : -1.0);
        hit->label = p.label;
        hit->object_id = p.id;
        hit->reflectivity = p.refl;
      }
    }
  }

  /// Road offset at (x, y) from this column's candidate segments; *kerb = horizontal distance to the nearest kerb
  /// line among them (infinite if none).
  double roadOffset(double x, double y, double* kerb) const {
    double r = r_const;
    *kerb = kInf;
    std::size_t i = 0;
    while (i < cand_segs.size()) {
      const int road = segs[cand_segs[i]].road;
      double d2 = kInf;
      for (; i < cand_segs.size() && segs[cand_segs[i]].road == road; ++i) {
        const Seg& s = segs[cand_segs[i]];
        d2 = std::min(d2, pointSegmentDistance2(x, y, s.ax, s.ay, s.ex, s.ey, s.inv_len2));
      }
      const Road& rd = roads[road];
      const double d = std::sqrt(d2);
      r = std::min(r, d < rd.w ? -rd.s * d : rd.far);
      if (rd.h != 0.0) *kerb = std::min(*kerb, std::fabs(d - rd.w));
    }
    return r;
  }

  /// First t in (0, t_max) where the ray reaches the ground, or a negative value.
  double castGround(const Eigen::Vector3d& d, double t_max) const {
    // Height above the base plane along the ray: a + b t (exact, the plane is linear).
    const double a = o.z() - (z0 + gx * o.x() + gy * o.y());
    const double b = d.z() - (gx * d.x() + gy * d.y());
    if (cand_segs.empty()) {  // constant offset on this column: closed form
      const double f0 = a - r_const;
      if (f0 <= 0.0 || b >= 0.0) return -1.0;
      const double t = f0 / -b;
      return t > kMinHitDistance && t < t_max ? t : -1.0;
    }
    // Only where a + b t lies within [band_lo, band_hi] can the ray meet the ground.
    double t0 = 0.0;
    double t1 = t_max;
    if (b < 0.0) {
      t0 = std::max(0.0, (a - band_hi) / -b);
      t1 = std::min(t_max, (a - band_lo) / -b + 1e-6);  // slack: f(t1) <= 0 despite rounding
    } else {
      if (a > band_hi) return -1.0;
      if (b > 0.0) t1 = std::min(t_max, (band_hi - a) / b);
    }
    if (t0 >= t1) return -1.0;
    const double hs = std::hypot(d.x(), d.y());
    auto f = [&](double t, double* kerb) { return a + b * t - roadOffset(o.x() + t * d.x(), o.y() + t * d.y(), kerb); };
    double kerb = kInf;
    double t = t0;
    double ft = f(t, &kerb);
    if (ft <= 0.0) return t > kMinHitDistance ? t : -1.0;  // at t0 = 0: the origin is under the ground
    // Conservative march: a step never lets the smooth part of the offset cross the ray (Lipschitz bound) nor jumps
    // over a kerb line; the first sign change is then refined by a bracketing (Illinois) solve.
    const double descent = lipschitz * hs - b;
    for (int step = 0; step < kMarchMaxSteps; ++step) {
      double dt = descent > 0.0 ? ft / descent : kInf;
      if (hs > 0.0 && kerb < kInf) dt = std::min(dt, kerb / hs);
      const double tn = std::min(t + std::max(dt, kMarchMinStep), t1);
      double kerb_n = kInf;
      const double fn = f(tn, &kerb_n);
      if (fn <= 0.0) return refine(f, t, ft, tn, fn);
      if (tn >= t1) return -1.0;
      t = tn;
      ft = fn;
      kerb = kerb_n;
    }
    return -1.0;
  }

  template <typename F>
  static double refine(const F& f, double lo, double f_lo, double hi, double f_hi) {
    int side = 0;
    double unused = 0.0;
    for (int i = 0; i < 100 && hi - lo > kMarchTolerance; ++i) {
      double m = hi - f_hi * (hi - lo) / (f_hi - f_lo);
      if (!(m > lo && m < hi)) m = 0.5 * (lo + hi);
      const double fm = f(m, &unused);
      if (std::fabs(fm) < 1e-9) return m;
      if (fm <= 0.0) {
        hi = m;
        f_hi = fm;
        if (side == -1) f_lo *= 0.5;
        side = -1;
      } else {
        lo = m;
        f_lo = fm;
        if (side == 1) f_hi *= 0.5;
        side = 1;
      }
    }
    return 0.5 * (lo + hi);
  }

  bool cast(const Eigen::Vector3d& d, double max_range, RayHit* hit) const {
    double best = max_range;
    bool found = false;
    castBoxes(d, &best, hit, &found);
    castPrisms(d, &best, hit, &found);
    const double tg = castGround(d, best);
    if (tg > 0.0) {
      best = tg;
      found = true;
      hit->normal = ground_normal;
      hit->label = PointLabel::kGround;
      hit->object_id = -1;
      hit->reflectivity = ground_refl;
    }
    if (found) {
      hit->range_m = best;
      hit->point = o + best * d;
    }
    return found;
  }
};

SweepRayCaster::SweepRayCaster(const LidarWorld& world, const Eigen::Vector2d& sweep_centre_xy, double sweep_radius_m,
                               double sweep_duration_s)
    : impl_(std::make_unique<Impl>(world, sweep_centre_xy, sweep_radius_m, sweep_duration_s)) {}

SweepRayCaster::~SweepRayCaster() = default;

void SweepRayCaster::beginColumn(const Eigen::Vector3d& origin, double azimuth_lo_rad, double azimuth_span_rad,
                                 double time_s) {
  impl_->beginColumn(origin, azimuth_lo_rad, azimuth_span_rad, time_s);
}

bool SweepRayCaster::cast(const Eigen::Vector3d& dir, double max_range_m, RayHit* hit) const {
  return impl_->cast(dir, max_range_m, hit);
}

std::size_t SweepRayCaster::candidateObstacles() const { return impl_->cand_boxes.size() + impl_->cand_prisms.size(); }

}  // namespace core
}  // namespace interaction_lane_grid
