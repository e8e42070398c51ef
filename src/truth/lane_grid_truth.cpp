// The lane-grid ground truth (rules in the header). Exact 2D geometry with the GEOS C API; nothing here is shared
// with the characterizer.

#include "interaction_lane_grid/truth/lane_grid_truth.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <unordered_map>
#include <unordered_set>

#include <geos_c.h>

#include "interaction_lane_grid/core/common/errors.hpp"

namespace interaction_lane_grid {
namespace truth {
namespace {

using core::GeometryError;
using core::InvalidArgument;

void onGeosError(const char* message, void* userdata) {
  *static_cast<std::string*>(userdata) = message != nullptr ? message : "unknown GEOS error";
}

bool finite(const Point2& p) { return std::isfinite(p.x()) && std::isfinite(p.y()); }

double angleBetween(double a, double b) {
  double d = std::fmod(std::abs(a - b), 2.0 * M_PI);
  return d > M_PI ? 2.0 * M_PI - d : d;
}

}  // namespace

// ------------------------------------------------------------------------------------------------ GEOS, RAII
struct LaneGridTruth::Impl {
  GEOSContextHandle_t h = nullptr;
  std::string error;

  // Owning handle of one geometry.
  struct G {
    GEOSContextHandle_t h = nullptr;
    GEOSGeometry* g = nullptr;
    G() = default;
    G(GEOSContextHandle_t hh, GEOSGeometry* gg) : h(hh), g(gg) {}
    G(G&& o) noexcept : h(o.h), g(o.g) { o.g = nullptr; }
    G& operator=(G&& o) noexcept {
      if (this != &o) {
        reset();
        h = o.h;
        g = o.g;
        o.g = nullptr;
      }
      return *this;
    }
    G(const G&) = delete;
    G& operator=(const G&) = delete;
    ~G() { reset(); }
    void reset() {
      if (g != nullptr) GEOSGeom_destroy_r(h, g);
      g = nullptr;
    }
    GEOSGeometry* release() {
      GEOSGeometry* r = g;
      g = nullptr;
      return r;
    }
  };
  struct Prepared {
    GEOSContextHandle_t h = nullptr;
    const GEOSPreparedGeometry* p = nullptr;
    ~Prepared() {
      if (p != nullptr) GEOSPreparedGeom_destroy_r(h, p);
    }
  };

  Impl() : h(GEOS_init_r()) {
    if (h == nullptr) throw GeometryError("truth: GEOS_init_r failed");
    GEOSContext_setErrorMessageHandler_r(h, &onGeosError, &error);
  }
  ~Impl() {
    pieces.clear();
    GEOS_finish_r(h);
  }

  [[noreturn]] void fail(const std::string& what) {
    std::string e;
    e.swap(error);
    throw GeometryError("truth: GEOS " + what + " failed" + (e.empty() ? std::string() : ": " + e));
  }
  G check(GEOSGeometry* g, const char* what) {
    if (g == nullptr) fail(what);
    return G(h, g);
  }

  G polygon(const Ring2& ring) {
    if (ring.size() < 3) throw InvalidArgument("truth: a polygon needs 3 vertices");
    const auto n = static_cast<unsigned>(ring.size());
    GEOSCoordSequence* seq = GEOSCoordSeq_create_r(h, n + 1, 2);
    if (seq == nullptr) fail("coordinate sequence");
    for (unsigned i = 0; i <= n; ++i) GEOSCoordSeq_setXY_r(h, seq, i, ring[i % n].x(), ring[i % n].y());
    GEOSGeometry* shell = GEOSGeom_createLinearRing_r(h, seq);
    if (shell == nullptr) fail("linear ring");
    G p = check(GEOSGeom_createPolygon_r(h, shell, nullptr, 0), "polygon");
    if (GEOSisValid_r(h, p.g) != 1) p = check(GEOSMakeValid_r(h, p.g), "make-valid");
    return p;
  }
  G line(const Point2& a, const Point2& b) {
    GEOSCoordSequence* seq = GEOSCoordSeq_create_r(h, 2, 2);
    if (seq == nullptr) fail("coordinate sequence");
    GEOSCoordSeq_setXY_r(h, seq, 0, a.x(), a.y());
    GEOSCoordSeq_setXY_r(h, seq, 1, b.x(), b.y());
    return check(GEOSGeom_createLineString_r(h, seq), "line");
  }
  G empty() { return check(GEOSGeom_createEmptyPolygon_r(h), "empty polygon"); }
  G clone(const G& g) { return check(GEOSGeom_clone_r(h, g.g), "clone"); }
  G unite(std::vector<G>& parts) {
    if (parts.empty()) return empty();
    std::vector<GEOSGeometry*> raw;
    raw.reserve(parts.size());
    for (auto& p : parts) raw.push_back(p.release());
    parts.clear();
    G coll =
        check(GEOSGeom_createCollection_r(h, GEOS_GEOMETRYCOLLECTION, raw.data(), static_cast<unsigned>(raw.size())),
              "collection");
    return check(GEOSUnaryUnion_r(h, coll.g), "union");
  }
  G minus(const G& a, const G& b) { return check(GEOSDifference_r(h, a.g, b.g), "difference"); }
  G meet(const G& a, const G& b) { return check(GEOSIntersection_r(h, a.g, b.g), "intersection"); }
  double area(const G& g) {
    double a = 0.0;
    if (GEOSArea_r(h, g.g, &a) == 0) fail("area");
    return a;
  }
  bool isEmpty(const G& g) { return GEOSisEmpty_r(h, g.g) == 1; }
  double meetArea(const G& a, const G& b) {
    if (isEmpty(a) || isEmpty(b) || GEOSIntersects_r(h, a.g, b.g) != 1) return 0.0;
    return area(meet(a, b));
  }
  // Area of a cell polygon inside a prepared region (whole, none, or by intersection).
  double preparedArea(const Prepared& p, const G& region, const G& cell, double cell_area) {
    if (GEOSPreparedContains_r(h, p.p, cell.g) == 1) return cell_area;
    if (GEOSPreparedIntersects_r(h, p.p, cell.g) != 1) return 0.0;
    return area(meet(cell, region));
  }
  // Line pieces of a (multi)line geometry.
  void linePieces(const GEOSGeometry* g, std::vector<std::vector<Point2>>& out) {
    const int type = GEOSGeomTypeId_r(h, g);
    if (type == GEOS_LINESTRING) {
      const GEOSCoordSequence* seq = GEOSGeom_getCoordSeq_r(h, g);
      unsigned n = 0;
      if (seq == nullptr || GEOSCoordSeq_getSize_r(h, seq, &n) == 0) return;
      std::vector<Point2> pts;
      for (unsigned i = 0; i < n; ++i) {
        double x = 0.0, y = 0.0;
        GEOSCoordSeq_getXY_r(h, seq, i, &x, &y);
        pts.emplace_back(x, y);
      }
      out.push_back(std::move(pts));
    } else if (type == GEOS_MULTILINESTRING || type == GEOS_GEOMETRYCOLLECTION) {
      const int n = GEOSGetNumGeometries_r(h, g);
      for (int i = 0; i < n; ++i) linePieces(GEOSGetGeometryN_r(h, g, i), out);
    }
  }

  // The last frame's field of view and visible region V, as pieces with disjoint interiors (one per sweep sector, or
  // one for a still observer): FOV = union of the pieces' `fov`, V = union of their `visible`, so an area in either is
  // the sum of the pieces' areas. They are never united: GEOS's union of 72 wedges that share their boundary rays
  // loses large areas (hundreds of m^2, docs/ground_truth.md "Pieces, not a union"), and it was most of the cost.
  struct Piece {
    G fov, visible;
    Prepared prepared_fov, prepared_visible;
    core::Box2 box;  // envelope of `fov` and `visible`
  };
  std::vector<std::unique_ptr<Piece>> pieces;

  // Area of a cell (bounding box bb, area cell_area) in the FOV (fov = true) or in V, summed over the pieces.
  double piecesArea(const G& cell, const core::Box2& bb, double cell_area, bool fov) {
    double sum = 0.0;
    for (const auto& pc : pieces) {
      if (!pc->box.intersects(bb)) continue;
      sum += fov ? preparedArea(pc->prepared_fov, pc->fov, cell, cell_area)
                 : preparedArea(pc->prepared_visible, pc->visible, cell, cell_area);
    }
    return std::min(sum, cell_area);
  }
  // Area of any geometry in the FOV (or V), summed over the pieces.
  double piecesMeetArea(const G& geom, bool fov) {
    const core::Box2 bb = envelope(geom);
    double sum = 0.0;
    for (const auto& pc : pieces) {
      if (pc->box.intersects(bb)) sum += meetArea(geom, fov ? pc->fov : pc->visible);
    }
    return sum;
  }
  core::Box2 envelope(const G& geom) {
    core::Box2 b;
    if (isEmpty(geom)) return b;
    double x0 = 0.0, y0 = 0.0, x1 = 0.0, y1 = 0.0;
    if (GEOSGeom_getXMin_r(h, geom.g, &x0) == 0 || GEOSGeom_getYMin_r(h, geom.g, &y0) == 0 ||
        GEOSGeom_getXMax_r(h, geom.g, &x1) == 0 || GEOSGeom_getYMax_r(h, geom.g, &y1) == 0)
      fail("envelope");
    b.extend(Point2(x0, y0));
    b.extend(Point2(x1, y1));
    return b;
  }
};

// ------------------------------------------------------------------------------------------------ parameters
void TruthParams::validate() const {
  auto bad = [](const char* field, double v, const char* rule) {
    throw InvalidArgument(std::string("truth parameter ") + field + " = " + std::to_string(v) + " " + rule);
  };
  if (!(min_road_user_height >= 0.0) || !std::isfinite(min_road_user_height))
    bad("min_road_user_height", min_road_user_height, "must be >= 0");
  if (!(min_visible_outline > 0.0) || !std::isfinite(min_visible_outline))
    bad("min_visible_outline", min_visible_outline, "must be > 0");
  if (!(occluder_min_top >= 0.0) || !std::isfinite(occluder_min_top))
    bad("occluder_min_top", occluder_min_top, "must be >= 0");
  if (!(occupied_min_area >= 0.0) || !std::isfinite(occupied_min_area))
    bad("occupied_min_area", occupied_min_area, "must be >= 0");
  if (!(free_fraction > 0.0 && free_fraction <= 1.0)) bad("free_fraction", free_fraction, "must be in (0, 1]");
  if (!(deceleration < 0.0) || !std::isfinite(deceleration)) bad("deceleration", deceleration, "must be < 0");
  if (!(moving_speed >= 0.0) || !std::isfinite(moving_speed)) bad("moving_speed", moving_speed, "must be >= 0");
  if (!(pedestrian_deceleration < 0.0) || !std::isfinite(pedestrian_deceleration))
    bad("pedestrian_deceleration", pedestrian_deceleration, "must be < 0");
  if (!(pedestrian_moving_speed >= 0.0) || !std::isfinite(pedestrian_moving_speed))
    bad("pedestrian_moving_speed", pedestrian_moving_speed, "must be >= 0");
  if (!(two_wheeler_deceleration < 0.0) || !std::isfinite(two_wheeler_deceleration))
    bad("two_wheeler_deceleration", two_wheeler_deceleration, "must be < 0");
  if (!(two_wheeler_moving_speed >= 0.0) || !std::isfinite(two_wheeler_moving_speed))
    bad("two_wheeler_moving_speed", two_wheeler_moving_speed, "must be >= 0");
  if (!(lane_match_margin >= 0.0) || !std::isfinite(lane_match_margin))
    bad("lane_match_margin", lane_match_margin, "must be >= 0");
  if (!(lane_match_heading > 0.0 && lane_match_heading <= M_PI))
    bad("lane_match_heading", lane_match_heading, "must be in (0, pi]");
  if (!(arc_step > 0.0 && arc_step <= M_PI / 36.0)) bad("arc_step", arc_step, "must be in (0, 5 deg]");
  if (!(blocker_min_stationary_s >= 0.0) || !std::isfinite(blocker_min_stationary_s))
    bad("blocker_min_stationary_s", blocker_min_stationary_s, "must be >= 0");
  if (!(min_passing_width > 0.0) || !std::isfinite(min_passing_width))
    bad("min_passing_width", min_passing_width, "must be > 0");
  if (!(blocker_min_overlap_area > 0.0) || !std::isfinite(blocker_min_overlap_area))
    bad("blocker_min_overlap_area", blocker_min_overlap_area, "must be > 0");
  if (!(sweep_sectors >= 4 && sweep_sectors <= 3600)) bad("sweep_sectors", sweep_sectors, "must be in [4, 3600]");
}

const char* toString(TruthState s) {
  switch (s) {
    case TruthState::Free:
      return "free";
    case TruthState::Occupied:
      return "occupied";
    case TruthState::Protected:
      return "protected";
    case TruthState::Safety:
      return "safety";
    case TruthState::Hidden:
      return "hidden";
    case TruthState::Unknown:
      return "unknown";
  }
  return "?";
}

const TruthLane* TruthGrid::find(LaneId id) const {
  for (const auto& l : lanes)
    if (l.lane == id) return &l;
  return nullptr;
}

namespace {
void checkSensorNumbers(const std::vector<double>& elevations_rad, double height, double max_range, double min_range) {
  if (elevations_rad.empty()) throw InvalidArgument("truth sensor: no beam elevation");
  for (double e : elevations_rad) {
    if (!std::isfinite(e) || std::abs(e) >= 0.5 * M_PI)
      throw InvalidArgument("truth sensor: beam elevation " + std::to_string(e) + " rad not in (-pi/2, pi/2)");
  }
  if (!(height > 0.0) || !std::isfinite(height))
    throw InvalidArgument("truth sensor: height " + std::to_string(height) + " m must be > 0");
  if (!(min_range >= 0.0) || !std::isfinite(min_range) || !(max_range > min_range) || !std::isfinite(max_range))
    throw InvalidArgument("truth sensor: ranges must satisfy 0 <= min_range < max_range (finite)");
}
}  // namespace

double farLimit(const std::vector<double>& elevations_rad, double height, double max_range) {
  checkSensorNumbers(elevations_rad, height, max_range, 0.0);
  double best = -1.0;
  for (double e : elevations_rad) {
    if (e >= 0.0) continue;
    const double d = height / std::tan(-e);  // where the beam meets flat ground
    if (std::hypot(d, height) <= max_range) best = std::max(best, d);
  }
  return best >= 0.0 ? best : max_range;
}

double nearLimit(const std::vector<double>& elevations_rad, double height, double min_range,
                 double min_road_user_height) {
  checkSensorNumbers(elevations_rad, height, min_range + 1.0, min_range);
  if (!(min_road_user_height >= 0.0)) throw InvalidArgument("truth: min_road_user_height must be >= 0");
  if (height <= min_road_user_height) return min_range;
  const double steepest = *std::min_element(elevations_rad.begin(), elevations_rad.end());
  if (steepest >= 0.0) return std::numeric_limits<double>::infinity();  // no beam reaches down to h_min
  return std::max(min_range, (height - min_road_user_height) / std::tan(-steepest));
}

// ------------------------------------------------------------------------------------------------ the truth
LaneGridTruth::LaneGridTruth(const TruthParams& params) : params_(params) {
  params_.validate();
  impl_ = std::make_unique<Impl>();
}

LaneGridTruth::~LaneGridTruth() = default;

double LaneGridTruth::visibleArea(const Ring2& ring) const {
  if (impl_->pieces.empty()) return 0.0;
  Impl::G p = impl_->polygon(ring);
  return impl_->piecesMeetArea(p, false);
}

double LaneGridTruth::fieldOfViewArea(const Ring2& ring) const {
  if (impl_->pieces.empty()) return 0.0;
  Impl::G p = impl_->polygon(ring);
  return impl_->piecesMeetArea(p, true);
}

namespace {

struct Occluder {
  Ring2 outline;
  double bottom = 0.0, top = 0.0;  // above the ground at the footprint [m]
  int32_t road_user = -1;          // truth id when it is a road user's box
  Point2 velocity{0.0, 0.0};       // during the sweep, map frame [m/s] (a road user's box)
};

constexpr double kOutlineStep = 0.05;  // sampling of a road user's outline for the ideal observer [m]

// Parameter intervals [u0, u1] of the segment p + u (q - p), u in [0, 1], inside the polygon (appended).
void segmentInside(const Point2& p, const Point2& q, const Ring2& poly, std::vector<std::pair<double, double>>& out) {
  core::Box2 bb;
  for (const auto& v : poly) bb.extend(v);
  core::Box2 sb;
  sb.extend(p);
  sb.extend(q);
  if (!bb.intersects(sb)) return;
  double us[64];
  std::vector<double> many;
  std::size_t count = 0;
  auto push = [&](double u) {
    if (count < 64) {
      us[count] = u;
    } else {
      if (many.empty()) many.assign(us, us + 64);
      many.push_back(u);
    }
    ++count;
  };
  push(0.0);
  push(1.0);
  const Point2 r = q - p;
  for (std::size_t i = 0, n = poly.size(); i < n; ++i) {
    const Point2 a = poly[i], e = poly[(i + 1) % n] - a;
    const double den = r.x() * e.y() - r.y() * e.x();
    if (std::abs(den) < 1e-15) continue;
    const Point2 w = a - p;
    const double u = (w.x() * e.y() - w.y() * e.x()) / den, v = (w.x() * r.y() - w.y() * r.x()) / den;
    if (u > 0.0 && u < 1.0 && v >= 0.0 && v <= 1.0) push(u);
  }
  double* begin = many.empty() ? us : many.data();
  std::sort(begin, begin + count);
  for (std::size_t i = 0; i + 1 < count; ++i) {
    const double u0 = begin[i], u1 = begin[i + 1];
    if (u1 - u0 < 1e-12) continue;
    if (core::pointInRing(poly, p + r * (0.5 * (u0 + u1)))) out.emplace_back(u0, u1);
  }
}

bool inBlindSector(const Point2& position, double yaw, const std::vector<std::pair<double, double>>& blind,
                   const Point2& p) {
  if (blind.empty()) return false;
  const double a = std::atan2(p.y() - position.y(), p.x() - position.x()) - yaw;
  for (const auto& [from, to] : blind) {
    const double span = std::fmod(std::fmod(to - from, 2 * M_PI) + 2 * M_PI, 2 * M_PI);
    const double rel = std::fmod(std::fmod(a - from, 2 * M_PI) + 2 * M_PI, 2 * M_PI);
    if (rel <= span) return true;
  }
  return false;
}

}  // namespace

TruthGrid LaneGridTruth::compute(const core::LaneMap& map, const core::AreaOfInterest& aoi, const TruthSensor& sensor,
                                 const core::LidarWorld& world, const std::vector<core::TrackedObject>& road_users) {
  // No time: every road user standing still has just stopped.
  std::unordered_map<int32_t, int64_t> now;
  for (const auto& o : road_users) {
    if (!(o.velocity.norm() > params_.moving_speed)) now.emplace(o.id, 0);
  }
  return computeFrame(map, aoi, sensor, world, road_users, now, 0);
}

TruthGrid LaneGridTruth::compute(const core::LaneMap& map, const core::AreaOfInterest& aoi, const TruthSensor& sensor,
                                 const core::LidarWorld& world, const std::vector<core::TrackedObject>& road_users,
                                 int64_t stamp_ns) {
  // Since when each road user has stood still, over the frames seen (restarted by a jump in time).
  const bool jump = have_last_ && (stamp_ns < last_ns_ || stamp_ns - last_ns_ > kMaxGapNs);
  if (jump) still_since_.clear();
  have_last_ = true;
  last_ns_ = stamp_ns;
  std::unordered_map<int32_t, int64_t> kept;
  for (const auto& o : road_users) {
    if (o.velocity.norm() > params_.moving_speed) continue;
    const auto it = still_since_.find(o.id);
    kept[o.id] = it != still_since_.end() ? it->second : stamp_ns;
  }
  still_since_ = kept;
  return computeFrame(map, aoi, sensor, world, road_users, kept, stamp_ns);
}

TruthGrid LaneGridTruth::computeFrame(const core::LaneMap& map, const core::AreaOfInterest& aoi,
                                      const TruthSensor& sensor, const core::LidarWorld& world,
                                      const std::vector<core::TrackedObject>& road_users,
                                      const std::unordered_map<int32_t, int64_t>& still_since, int64_t now_ns) {
  Impl& g = *impl_;
  using G = Impl::G;
  g.pieces.clear();  // the last frame's regions
  checkSensorNumbers(sensor.elevations_rad, sensor.height, sensor.max_range, sensor.min_range);
  const Point2 s = sensor.position;
  if (!finite(s) || !std::isfinite(sensor.yaw)) throw InvalidArgument("truth sensor: position or yaw not finite");
  for (const auto& [a, b] : sensor.blind_sectors) {
    if (!std::isfinite(a) || !std::isfinite(b)) throw InvalidArgument("truth sensor: blind sector not finite");
  }
  if (sensor.sweep.size() >= 2) {
    if (!(sensor.sweep_period_s > 0.0) || !std::isfinite(sensor.sweep_period_s) ||
        !std::isfinite(sensor.start_azimuth_rad))
      throw InvalidArgument("truth sensor: sweep period must be > 0 and the start azimuth finite");
    for (std::size_t i = 0; i < sensor.sweep.size(); ++i) {
      const auto& p = sensor.sweep[i];
      if (!finite(p.position) || !std::isfinite(p.yaw) || !std::isfinite(p.t_s) ||
          (i > 0 && !(p.t_s > sensor.sweep[i - 1].t_s)))
        throw InvalidArgument("truth sensor: sweep pose " + std::to_string(i) +
                              " not finite or not after the one before");
    }
  }
  for (const auto& l : aoi.lanes) {
    for (const auto& c : l.cells) {
      if (c.polygon.size() < 3 || !std::all_of(c.polygon.begin(), c.polygon.end(), finite) ||
          !std::isfinite(c.s_begin) || !std::isfinite(c.s_end)) {
        throw InvalidArgument("truth: AOI lane " + std::to_string(l.lane) + " cell " + std::to_string(c.index) +
                              ": polygon or stations not finite (or fewer than 3 vertices)");
      }
    }
  }
  for (const auto& o : road_users) {
    if (!finite(o.box.centre) || !std::isfinite(o.box.yaw) || !(o.box.length > 0.0) || !(o.box.width > 0.0) ||
        !std::isfinite(o.box.length) || !std::isfinite(o.box.width) || !o.velocity.allFinite() ||
        !std::isfinite(o.z_bottom) || !std::isfinite(o.height)) {
      throw InvalidArgument("truth: road user " + std::to_string(o.id) + ": pose, size or velocity not finite");
    }
  }

  TruthGrid out;
  out.r_far = farLimit(sensor.elevations_rad, sensor.height, sensor.max_range);
  out.r_near = nearLimit(sensor.elevations_rad, sensor.height, sensor.min_range, params_.min_road_user_height);
  const double step = params_.arc_step;
  // The circles' vertices are at the angles 2 pi k / n_arc (k integer) of one grid for the whole circle of a still
  // observer and for every sweep sector's arc (gridArc): the sectors of a still sensor cut exactly the still
  // observer's polygon, whatever the seam's azimuth, the spin and the sector count.
  const int n_arc = static_cast<int>(std::ceil(2.0 * M_PI / step - 1e-9));
  auto gridArc = [&](const Point2& c, double r, double from, double to) {
    Ring2 pts;
    const long k0 = static_cast<long>(std::floor(from * n_arc / (2.0 * M_PI)));
    const long k1 = static_cast<long>(std::ceil(to * n_arc / (2.0 * M_PI)));
    for (long k = k0; k <= k1; ++k) {
      const long m = ((k % n_arc) + n_arc) % n_arc;  // the whole circle's vertex of the same angle, bit for bit
      const double a = 2.0 * M_PI * static_cast<double>(m) / n_arc;
      pts.emplace_back(c.x() + r * std::cos(a), c.y() + r * std::sin(a));
    }
    return pts;
  };
  // Arc points about c of radius r from angle `from` to `to` (ccw), both ends.
  auto circleAt = [&](const Point2& c, double r, double from, double to) {
    Ring2 pts;
    const int n = std::max(1, static_cast<int>(std::ceil((to - from) / step)));
    for (int i = 0; i <= n; ++i) {
      const double a = from + (to - from) * i / n;
      pts.emplace_back(c.x() + r * std::cos(a), c.y() + r * std::sin(a));
    }
    return pts;
  };

  // ---- Occluders in the blocking band (at the scan start; road users' boxes move with their velocity).
  std::vector<Occluder> occluders;
  auto addOccluder = [&](Ring2 outline, double z_bottom, double height, int32_t road_user, Point2 velocity) {
    Point2 c(0.0, 0.0);
    for (const auto& p : outline) c += p;
    c /= static_cast<double>(outline.size());
    const double ground = world.groundHeight(c.x(), c.y());
    Occluder o{std::move(outline), z_bottom - ground, z_bottom + height - ground, road_user, velocity};
    if (o.top < params_.occluder_min_top || o.bottom >= sensor.height) return;
    occluders.push_back(std::move(o));
  };
  std::unordered_set<int32_t> truth_ids;
  for (const auto& o : road_users) truth_ids.insert(o.id);
  for (const auto& b : world.boxes()) {
    const core::OrientedBox2 box{Point2(b.center_xy.x(), b.center_xy.y()), b.yaw_rad, b.length_m, b.width_m};
    const bool user = b.label == core::PointLabel::kRoadUser && truth_ids.count(b.object_id) > 0;
    addOccluder(box.corners(), b.z_bottom_m, b.height_m, user ? b.object_id : -1,
                Point2(b.velocity_xy.x(), b.velocity_xy.y()));
  }
  for (const auto& p : world.prisms()) {
    Ring2 ring;
    for (const auto& v : p.ring) ring.emplace_back(v.x(), v.y());
    if (ring.size() > 3 && (ring.front() - ring.back()).norm() < 1e-9) ring.pop_back();
    if (ring.size() < 3) continue;
    addOccluder(std::move(ring), p.z_bottom_m, p.height_m, -1, Point2(0.0, 0.0));
  }
  const double H = sensor.height;

  // ---- The observer's poses. Static: one, at the scan start, seeing every azimuth. Sweep: N sectors of equal
  // duration T / N; sector i spans the beam's world azimuth from theta(t_i) to theta(t_i+1), theta(t) = yaw(t) +
  // start_azimuth -/+ 2 pi t / T, between the boundary rays cast from the poses at those times (so neighbouring
  // sectors share their boundary exactly and tile the plane), and is seen from the pose at its middle time.
  struct View {
    double t = 0.0;      // [s] after the scan start
    Point2 s{0.0, 0.0};  // sensor position
    double yaw = 0.0;    // sensor heading
    double lo = 0.0;     // ccw world azimuth interval [lo, lo + span] of the sector [rad]
    double span = 2.0 * M_PI;
    Point2 b_lo{0.0, 0.0}, b_hi{0.0, 0.0};  // apexes of the boundary rays at lo and lo + span
  };
  std::vector<View> views;
  const bool sweeping = sensor.sweep.size() >= 2;
  if (!sweeping) {
    views.push_back(View{0.0, s, sensor.yaw, 0.0, 2.0 * M_PI, s, s});
  } else {
    const double T = sensor.sweep_period_s;
    auto poseAt = [&](double t, Point2* p, double* yaw) {
      const auto& sw = sensor.sweep;
      std::size_t j = 1;
      while (j + 1 < sw.size() && sw[j].t_s < t) ++j;
      const auto &a = sw[j - 1], &b = sw[j];
      const double dt = b.t_s - a.t_s, u = dt > 0.0 ? (t - a.t_s) / dt : 0.0;  // beyond the ends: extrapolated
      *p = a.position + u * (b.position - a.position);
      *yaw = a.yaw + u * std::remainder(b.yaw - a.yaw, 2.0 * M_PI);
    };
    const double sense = sensor.clockwise ? -1.0 : 1.0, omega = 2.0 * M_PI / T;
    auto beamAt = [&](double t, Point2* p) {
      double yaw = 0.0;
      poseAt(t, p, &yaw);
      return yaw + sensor.start_azimuth_rad + sense * omega * t;
    };
    const int n = params_.sweep_sectors;
    for (int i = 0; i < n; ++i) {
      const double t0 = T * i / n, t1 = T * (i + 1) / n, tm = 0.5 * (t0 + t1);
      View v;
      v.t = tm;
      poseAt(tm, &v.s, &v.yaw);
      Point2 p0, p1;
      const double th0 = beamAt(t0, &p0), th1 = beamAt(t1, &p1);
      if (sense < 0.0) {  // the beam turns clockwise: the sector is ccw from th1 to th0
        v.lo = th1;
        v.span = th0 - th1;
        v.b_lo = p1;
        v.b_hi = p0;
      } else {
        v.lo = th0;
        v.span = th1 - th0;
        v.b_lo = p0;
        v.b_hi = p1;
      }
      if (!(v.span > 0.0)) continue;  // a yaw rate faster than the head: never the case on a road
      views.push_back(v);
    }
  }
  auto movedRing = [](const Occluder& o, double t) {
    Ring2 r = o.outline;
    if (o.velocity.x() != 0.0 || o.velocity.y() != 0.0)
      for (auto& p : r) p += t * o.velocity;
    return r;
  };
  // The occluder's outline overlaps the sector's azimuths seen from v.s (a shadow keeps its outline's azimuths).
  // The sector's boundary rays start at the poses of its end times (b_lo, b_hi), not at v.s: seen from v.s, a point
  // of the sector at distance d is at most asin(|b - v.s| / d) outside [lo, lo + span] (law of sines), so the test
  // widens the interval by that much for the outline's nearest point.
  auto inSector = [&](const View& v, const Ring2& ring) {
    if (v.span >= 2.0 * M_PI - 1e-12) return true;
    if (core::pointInRing(ring, v.s)) return true;
    const double off = std::max((v.b_lo - v.s).norm(), (v.b_hi - v.s).norm());
    double margin = 1e-6;
    if (off > 0.0) {
      double near = std::numeric_limits<double>::infinity();
      for (std::size_t i = 0, n = ring.size(); i < n; ++i) {
        const Point2 a = ring[i], e = ring[(i + 1) % n] - a;
        const double u = e.squaredNorm() > 0.0 ? std::clamp((v.s - a).dot(e) / e.squaredNorm(), 0.0, 1.0) : 0.0;
        near = std::min(near, (a + u * e - v.s).norm());
      }
      if (off >= near) return true;
      margin += std::asin(off / near);
    }
    const double mid = v.lo + 0.5 * v.span, half = 0.5 * v.span + margin;
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (const auto& p : ring) {
      if ((p - v.s).norm() < 1e-6) return true;
      const double d = std::remainder(std::atan2(p.y() - v.s.y(), p.x() - v.s.x()) - mid, 2.0 * M_PI);
      lo = std::min(lo, d);
      hi = std::max(hi, d);
    }
    return hi >= -half && lo <= half;
  };
  // The view of the point x (a point of a road user at the scan start, moving at `vel`): the sector whose azimuths
  // contain it when the beam sweeps there (nullptr: the beam never points at it, at the seam of a turning ego).
  auto viewOf = [&](const Point2& x, const Point2& vel) -> const View* {
    for (const View& v : views) {
      if (v.span >= 2.0 * M_PI - 1e-12) return &v;
      const Point2 p = x + v.t * vel;
      const double rel = std::fmod(
          std::fmod(std::atan2(p.y() - v.s.y(), p.x() - v.s.x()) - v.lo, 2.0 * M_PI) + 2.0 * M_PI, 2.0 * M_PI);
      if (rel <= v.span) return &v;
    }
    return nullptr;
  };

  // ---- Field of view and visible region of each view, kept as pieces (Impl::pieces, never united). FOV: the
  // annulus about the view's sensor position, minus blind sectors (sensor frame, turned by the view's yaw). The
  // circles are polygons whose edges lie outside the true circle of radius r (vertices at r / cos(pi / n_arc)) for
  // r_far and inside it for r_near: a conservative error below r (1 / cos(step / 2) - 1) (3 mm at 100 m with the
  // default step).
  // The ground shadow of a vertical face over the edge (a, b), spanning heights [bottom, top] above the (planar)
  // ground: the rays from the sensor over its bottom and top meet the ground at the edge scaled about s by
  // H / (H - bottom) and H / (H - top) (a homothety: exact for a planar ground, heights measured from it). A face
  // reaching the sensor's height or higher shadows everything behind it, out beyond the field of view.
  const double r_out = out.r_far / std::cos(M_PI / n_arc);
  std::vector<G> fov_parts, visible_parts;
  for (const View& v : views) {
    const Point2 c = v.s;
    const bool whole = v.span >= 2.0 * M_PI - 1e-12;
    G fov;
    if (!std::isfinite(out.r_near)) {
      fov = g.empty();
    } else if (whole) {
      Ring2 outer = gridArc(c, r_out, 0.0, 2.0 * M_PI);
      outer.pop_back();
      fov = g.polygon(outer);
      if (out.r_near > 0.0) {
        Ring2 inner = gridArc(c, out.r_near, 0.0, 2.0 * M_PI);
        inner.pop_back();
        fov = g.minus(fov, g.polygon(inner));
      }
    } else {
      // The annulus over the sector's azimuths (a margin of one step), clipped to the sector between its boundary
      // rays.
      const double a0 = v.lo - step, a1 = v.lo + v.span + step;
      Ring2 ring = gridArc(c, r_out, a0, a1);
      if (out.r_near > 0.0) {
        Ring2 inner = gridArc(c, out.r_near, a0, a1);
        for (auto it = inner.rbegin(); it != inner.rend(); ++it) ring.push_back(*it);
      } else {
        ring.push_back(c);
      }
      const double big = 2.0 * out.r_far + 10.0;
      Ring2 clip{v.b_lo, v.b_lo + big * Point2(std::cos(v.lo), std::sin(v.lo))};
      for (const Point2& p : circleAt(c, big, v.lo, v.lo + v.span)) clip.push_back(p);
      clip.push_back(v.b_hi + big * Point2(std::cos(v.lo + v.span), std::sin(v.lo + v.span)));
      clip.push_back(v.b_hi);
      fov = g.meet(g.polygon(ring), g.polygon(clip));
    }
    const double big = 2.0 * out.r_far + 10.0;
    for (const auto& [from, to] : sensor.blind_sectors) {
      double span = std::fmod(std::fmod(to - from, 2 * M_PI) + 2 * M_PI, 2 * M_PI);
      Ring2 wedge{c};
      for (const Point2& p : circleAt(c, big, v.yaw + from, v.yaw + from + span)) wedge.push_back(p);
      fov = g.minus(fov, g.polygon(wedge));
    }
    // The ground shadow of occluder o with the outline `outline`, seen from c: its footprint and, over every edge,
    // the ground the face hides.
    auto shadowOf = [&](const Occluder& o, const Ring2& outline) {
      const double k_near = H / (H - std::max(0.0, o.bottom));
      double reach = out.r_far;  // the far arc must lie beyond the field of view and beyond the shadow's near side
      for (const auto& p : outline) reach = std::max(reach, k_near * (p - c).norm());
      const double far = (reach + 1.0) / std::cos(0.5 * step);
      const bool endless = o.top >= H;
      const double k_far = endless ? 0.0 : H / (H - o.top);
      std::vector<G> parts;
      const std::size_t n = outline.size();
      for (std::size_t i = 0; i < n; ++i) {
        Point2 a = outline[i], b = outline[(i + 1) % n];
        const Point2 da = a - c, db = b - c;
        double cross = da.x() * db.y() - da.y() * db.x();
        if (std::abs(cross) <= 1e-12 * da.norm() * db.norm()) continue;  // an edge seen end-on: no area
        if (cross < 0.0) std::swap(a, b);                                // a to b counter-clockwise around c
        const Point2 a0 = c + k_near * (a - c), b0 = c + k_near * (b - c);
        Ring2 ring{a0, b0};
        if (endless) {
          const double ta = std::atan2(a.y() - c.y(), a.x() - c.x());
          double tb = std::atan2(b.y() - c.y(), b.x() - c.x());
          while (tb < ta) tb += 2.0 * M_PI;
          Ring2 arc = circleAt(c, far, ta, tb);
          for (auto it = arc.rbegin(); it != arc.rend(); ++it) ring.push_back(*it);
        } else {
          ring.push_back(c + k_far * (b - c));
          ring.push_back(c + k_far * (a - c));
        }
        parts.push_back(g.polygon(ring));
      }
      parts.push_back(g.polygon(outline));
      return g.unite(parts);
    };
    std::vector<G> shadows;
    for (const Occluder& o : occluders) {
      const Ring2 outline = movedRing(o, v.t);
      if (!inSector(v, outline)) continue;
      if (core::pointInRing(outline, c)) {  // the sensor inside an obstacle sees nothing
        shadows.push_back(g.clone(fov));
        continue;
      }
      G shadow_o = shadowOf(o, outline);
      // A road user moving onto ground during the sweep (the strip its box covers at the view's time and not at the
      // scan start) does not hide that ground from the grid stamped at the scan start, where the strip lay in view
      // of this road user: at the stamp it was empty (whatever stood there would still stand there when the road
      // user's box covered it), and the road user's own footprint there is not at the stamp. Only its body's strip,
      // not its shadow beyond: another road user may stand there (issue 15: the cells just ahead of a car coming
      // towards the sensor, Hidden under the sweep observer though empty at the stamp, which the stack, its points
      // moved to the stamp, sees Free).
      // (A union of the shadow's nearly collinear parts may come out invalid, "hole lies outside shell", which a
      // difference refuses: made valid first.)
      if (o.road_user >= 0 && v.t > 0.0 && (o.velocity.x() != 0.0 || o.velocity.y() != 0.0) &&
          !core::pointInRing(o.outline, c)) {
        auto valid = [&](G x) {
          if (GEOSisValid_r(g.h, x.g) != 1) x = g.check(GEOSMakeValid_r(g.h, x.g), "make-valid");
          return x;
        };
        G strip = valid(g.minus(g.polygon(outline), g.polygon(o.outline)));
        if (!g.isEmpty(strip)) {
          strip = valid(g.minus(strip, valid(shadowOf(o, o.outline))));
          if (!g.isEmpty(strip)) shadow_o = g.minus(valid(std::move(shadow_o)), strip);
        }
      }
      shadows.push_back(std::move(shadow_o));
    }
    G shadow = g.unite(shadows);
    visible_parts.push_back(g.minus(fov, shadow));
    fov_parts.push_back(std::move(fov));
  }
  // The sectors tile the plane: adjacent ones share their boundary ray exactly, so FOV and V are the sums of the
  // pieces. Only at the seam can the first sectors' wedges and the last ones' overlap (a sensor turning against the
  // spin sweeps more than 2 pi; a sideways move shifts the last boundary ray off the first): there a point seen from
  // either view is seen, and the later piece keeps only what the earlier ones do not have (V_j minus V_i, FOV_j minus
  // FOV_i), so the pieces stay disjoint. Which pairs overlap is decided on the wedges' FOV pieces (an overlap below
  // kSeamOverlapM2 counts as none: a still sensor's first and last rays coincide to rounding).
  constexpr double kSeamOverlapM2 = 1e-10;
  const std::size_t nv = views.size();
  // Only sectors whose azimuth intervals meet, widened by the parallax of the sweep's travel seen from r_near (no
  // piece is nearer its pose), can overlap.
  double travel = 0.0;
  for (std::size_t k = 1; k < sensor.sweep.size(); ++k)
    travel += (sensor.sweep[k].position - sensor.sweep[k - 1].position).norm();
  const double parallax = out.r_near > 0.0 ? std::asin(std::min(1.0, travel / out.r_near)) + 1e-9 : M_PI;
  auto holds = [&](const View& v, double a) {  // v's azimuth interval, widened by the parallax, holds a
    const double rel = std::fmod(std::fmod(a - v.lo + parallax, 2.0 * M_PI) + 2.0 * M_PI, 2.0 * M_PI);
    return rel <= v.span + 2.0 * parallax;
  };
  for (std::size_t j = 2; j < nv; ++j) {
    for (std::size_t i = 0; i + 1 < j; ++i) {
      if (!holds(views[i], views[j].lo) && !holds(views[j], views[i].lo)) continue;
      if (g.isEmpty(fov_parts[i]) || g.isEmpty(fov_parts[j]) ||
          GEOSIntersects_r(g.h, fov_parts[i].g, fov_parts[j].g) != 1)
        continue;
      if (g.area(g.meet(fov_parts[i], fov_parts[j])) <= kSeamOverlapM2) continue;
      visible_parts[j] = g.minus(visible_parts[j], visible_parts[i]);
      fov_parts[j] = g.minus(fov_parts[j], fov_parts[i]);
    }
  }
  for (std::size_t i = 0; i < nv; ++i) {
    auto pc = std::make_unique<Impl::Piece>();
    pc->fov = std::move(fov_parts[i]);
    pc->visible = std::move(visible_parts[i]);
    if (g.isEmpty(pc->fov) && g.isEmpty(pc->visible)) continue;
    pc->box = g.envelope(pc->fov);
    if (!g.isEmpty(pc->visible)) {  // after a seam subtraction V_j need not lie inside FOV_j
      const core::Box2 vb = g.envelope(pc->visible);
      pc->box.extend(vb.min);
      pc->box.extend(vb.max);
    }
    pc->prepared_fov.h = pc->prepared_visible.h = g.h;
    pc->prepared_fov.p = GEOSPrepare_r(g.h, pc->fov.g);
    pc->prepared_visible.p = GEOSPrepare_r(g.h, pc->visible.g);
    if (pc->prepared_fov.p == nullptr || pc->prepared_visible.p == nullptr) g.fail("prepare");
    g.pieces.push_back(std::move(pc));
  }

  // ---- The ideal observer: which road users are known. Each point of an outline (the box at the scan start,
  // moving with its velocity) is judged from the view whose beam sweeps over it, against the other occluders where
  // they are at that view's time.
  out.objects.resize(road_users.size());
  std::vector<G> known_feet;
  std::vector<std::size_t> known_index;
  for (std::size_t k = 0; k < road_users.size(); ++k) {
    const core::TrackedObject& o = road_users[k];
    TruthObject& to = out.objects[k];
    to.id = o.id;
    const Ring2 outline = o.box.corners();
    const double ground = world.groundHeight(o.box.centre.x(), o.box.centre.y());
    const double bottom = o.z_bottom - ground, top = o.z_bottom + o.height - ground;
    if (core::pointInRing(outline, s)) continue;  // the sensor inside a road user: not a road user it can see
    // The other occluders a ray to it may cross.
    std::vector<const Occluder*> others;
    // A pedestrian or a cyclist is several boxes with its id (legs, torso, wheels...): none of them hides it.
    for (std::size_t i = 0; i < occluders.size(); ++i) {
      if (occluders[i].road_user != o.id) others.push_back(&occluders[i]);
    }
    double seen = 0.0;
    std::vector<std::pair<double, double>> inside;  // parameter intervals of the ray s -> x inside an occluder
    std::vector<const Occluder*> crossed;
    for (std::size_t i = 0; i < outline.size(); ++i) {
      const Point2 a0 = outline[i], b0 = outline[(i + 1) % outline.size()];
      // The corners are counter-clockwise: the outward normal of a -> b is (dy, -dx).
      const Point2 n((b0 - a0).y(), -(b0 - a0).x());
      const double len = (b0 - a0).norm();
      const int m = std::max(1, static_cast<int>(std::ceil(len / kOutlineStep)));
      for (int t = 0; t < m; ++t) {
        const Point2 x0 = a0 + (b0 - a0) * ((t + 0.5) / m);
        const View* v = viewOf(x0, o.velocity);
        if (v == nullptr) continue;
        const Point2 x = x0 + v->t * o.velocity, sv = v->s;
        if (n.dot(sv - (0.5 * (a0 + b0) + v->t * o.velocity)) <= 0.0) continue;  // the face turns away
        if (inBlindSector(sv, v->yaw, sensor.blind_sectors, x)) continue;
        inside.clear();
        crossed.clear();
        for (const Occluder* j : others) {
          const std::size_t before = inside.size();
          segmentInside(sv, x, movedRing(*j, v->t), inside);
          for (std::size_t q = before; q < inside.size(); ++q) crossed.push_back(j);
        }
        const double d = (x - sv).norm();
        bool hit = false;
        for (double e : sensor.elevations_rad) {
          const double z = H + d * std::tan(e), slant = d / std::cos(e);
          if (z < bottom || z > top || slant < sensor.min_range || slant > sensor.max_range) continue;
          // The beam's height over the ground along the ray is linear in the parameter u: H + u (z - H).
          bool blocked = false;
          for (std::size_t q = 0; q < inside.size() && !blocked; ++q) {
            const double z0 = H + inside[q].first * (z - H), z1 = H + inside[q].second * (z - H);
            blocked = std::max(z0, z1) >= crossed[q]->bottom && std::min(z0, z1) <= crossed[q]->top;
          }
          if (!blocked) {
            hit = true;
            break;
          }
        }
        if (hit) seen += len / m;
      }
    }
    to.visible_outline = seen;
    to.known = seen >= params_.min_visible_outline;
    if (to.known) {
      known_feet.push_back(g.polygon(outline));
      known_index.push_back(k);
    }
  }
  std::vector<G> feet_copy;
  for (const auto& f : known_feet) feet_copy.push_back(g.clone(f));
  const G known_union = g.unite(feet_copy);

  // ---- Cells: areas and base states.
  out.lanes.resize(aoi.lanes.size());
  std::vector<std::vector<G>> cell_geoms(aoi.lanes.size());
  std::vector<std::vector<core::Box2>> cell_boxes(aoi.lanes.size());
  std::unordered_map<LaneId, std::size_t> lane_index;
  for (std::size_t li = 0; li < aoi.lanes.size(); ++li) {
    const core::AoiLane& al = aoi.lanes[li];
    TruthLane& tl = out.lanes[li];
    lane_index[al.lane] = li;
    tl.lane = al.lane;
    tl.order = al.order;
    tl.type = al.type;
    tl.cells.resize(al.cells.size());
    for (std::size_t ci = 0; ci < al.cells.size(); ++ci) {
      const core::AoiCell& ac = al.cells[ci];
      TruthCell& c = tl.cells[ci];
      c.index = ac.index;
      c.s_begin = ac.s_begin;
      c.s_end = ac.s_end;
      c.distance = ac.distance;
      G cell = g.polygon(ac.polygon);
      core::Box2 bb;
      for (const auto& p : ac.polygon) bb.extend(p);
      const double area = g.area(cell);
      c.area = area;
      const double occ = g.meetArea(cell, known_union);
      const double occ_in = occ > 0.0 ? g.piecesMeetArea(g.meet(cell, known_union), true) : 0.0;
      const double vis = g.piecesArea(cell, bb, area, false);
      const double in_fov = g.piecesArea(cell, bb, area, true);
      const double hid = std::max(0.0, in_fov - vis - occ_in);
      const double outside = std::max(0.0, area - in_fov - (occ - occ_in));
      const double inv = area > 0.0 ? 1.0 / area : 0.0;
      c.free = vis * inv;
      c.occupied = occ * inv;
      c.hidden = hid * inv;
      c.out_of_view = outside * inv;
      if (occ > 0.0 && occ >= params_.occupied_min_area) {
        c.base = TruthState::Occupied;
        double most = 0.0;
        for (std::size_t f = 0; f < known_feet.size(); ++f) {
          const double a = g.meetArea(cell, known_feet[f]);
          if (a > most) {
            most = a;
            c.occupying_object = road_users[known_index[f]].id;
          }
        }
      } else if (area > 0.0 && vis >= params_.free_fraction * area) {
        c.base = TruthState::Free;
      } else {
        c.base = hid >= outside ? TruthState::Hidden : TruthState::Unknown;
      }
      c.state = c.base;
      cell_geoms[li].push_back(std::move(cell));
      cell_boxes[li].push_back(bb);
    }
  }

  // ---- Known road users: lane, safety area, blocking.
  std::vector<std::vector<int32_t>> safety_by(out.lanes.size()), protect_by(out.lanes.size());
  for (std::size_t li = 0; li < out.lanes.size(); ++li) {
    safety_by[li].assign(out.lanes[li].cells.size(), -1);
    protect_by[li].assign(out.lanes[li].cells.size(), -1);
  }
  std::vector<std::pair<std::size_t, std::size_t>> candidates;  // (index into known_feet, its AOI lane)
  for (std::size_t f = 0; f < known_index.size(); ++f) {
    const core::TrackedObject& o = road_users[known_index[f]];
    TruthObject& to = out.objects[known_index[f]];
    const double speed = o.velocity.norm();
    // Pedestrians and two-wheelers have their own moving speed and deceleration (issue 17).
    const bool pedestrian = o.cls == core::ObjectClass::Pedestrian,
               two_wheeler = o.cls == core::ObjectClass::TwoWheeler;
    const double moving_speed = pedestrian    ? params_.pedestrian_moving_speed
                                : two_wheeler ? params_.two_wheeler_moving_speed
                                              : params_.moving_speed;
    const double deceleration = pedestrian    ? params_.pedestrian_deceleration
                                : two_wheeler ? params_.two_wheeler_deceleration
                                              : params_.deceleration;
    to.moving = speed > moving_speed;
    const double heading = to.moving ? std::atan2(o.velocity.y(), o.velocity.x()) : o.box.yaw;
    // Its lane: the centre in (or near) a cell, heading along the lane there.
    G centre;
    {
      GEOSCoordSequence* seq = GEOSCoordSeq_create_r(g.h, 1, 2);
      if (seq == nullptr) g.fail("coordinate sequence");
      GEOSCoordSeq_setXY_r(g.h, seq, 0, o.box.centre.x(), o.box.centre.y());
      centre = g.check(GEOSGeom_createPoint_r(g.h, seq), "point");
    }
    std::size_t best = out.lanes.size();
    double best_dh = std::numeric_limits<double>::infinity();
    for (std::size_t li = 0; li < aoi.lanes.size(); ++li) {
      const core::Lane* lane = map.find(aoi.lanes[li].lane);
      if (lane == nullptr) continue;
      for (std::size_t ci = 0; ci < aoi.lanes[li].cells.size(); ++ci) {
        if (!cell_boxes[li][ci].contains(o.box.centre, params_.lane_match_margin)) continue;
        double dist = 0.0;
        if (GEOSDistance_r(g.h, cell_geoms[li][ci].g, centre.g, &dist) == 0) g.fail("distance");
        if (dist > params_.lane_match_margin) continue;
        const core::AoiCell& ac = aoi.lanes[li].cells[ci];
        double dh = angleBetween(heading, lane->centerline.headingAt(0.5 * (ac.s_begin + ac.s_end)));
        if (!to.moving) dh = std::min(dh, M_PI - dh);
        if (dh <= params_.lane_match_heading && dh < best_dh) {
          best_dh = dh;
          best = li;
        }
      }
    }
    if (best == out.lanes.size()) continue;
    to.lane = out.lanes[best].lane;

    // Safety: d ahead of its front along its lane and the successors.
    if (to.moving) {
      const double d = speed * speed / (2.0 * std::abs(deceleration));
      to.safety_length = d;
      const Point2 front = o.box.centre + 0.5 * o.box.length * o.velocity / speed;
      const core::Lane& lane = map.lane(to.lane);
      const double s_front = lane.centerline.project(front).s;
      struct Stretch {
        LaneId lane;
        double from, to;
      };
      std::vector<Stretch> todo{{to.lane, s_front, s_front + d}};
      std::unordered_set<LaneId> done;
      while (!todo.empty()) {
        const Stretch st = todo.back();
        todo.pop_back();
        if (!done.insert(st.lane).second) continue;
        const core::Lane* l = map.find(st.lane);
        if (l == nullptr) continue;
        auto it = lane_index.find(st.lane);
        if (it != lane_index.end()) {
          auto& cells = out.lanes[it->second].cells;
          for (std::size_t ci = 0; ci < cells.size(); ++ci) {
            if (cells[ci].s_end > st.from && cells[ci].s_begin < st.to && safety_by[it->second][ci] < 0) {
              safety_by[it->second][ci] = o.id;
            }
          }
        }
        const double beyond = st.to - l->length();
        if (beyond > 0.0) {
          for (LaneId next : map.relations(st.lane).successors) todo.push_back({next, 0.0, beyond});
        }
      }
    }

    // Protected (docs/ground_truth.md rule 4): a candidate when it may block; the lanes are judged below.
    // Protected comes from vehicles only: a pedestrian or a cyclist steps aside, nobody waits behind them.
    const bool may_block =
        (aoi.lanes[best].order == 2 || params_.protect_with_primary_stopped) && !pedestrian && !two_wheeler;
    const auto still = still_since.find(o.id);
    const double still_for = still == still_since.end() ? -1.0 : 1e-9 * static_cast<double>(now_ns - still->second);
    if (may_block && !to.moving && still_for >= params_.blocker_min_stationary_s) candidates.push_back({f, best});
  }

  // ---- Protected: per AOI(1) lane, is it closed from bound to bound by standing road users?
  auto changes = [&](LaneId id) {
    const core::LaneRelations& rel = map.relations(id);
    return (rel.left && rel.left->lane_change_allowed) || (rel.right && rel.right->lane_change_allowed);
  };
  auto boundLine = [&](const core::LaneBound& bound) {
    const auto& pts = bound.line.points();
    GEOSCoordSequence* seq = GEOSCoordSeq_create_r(g.h, static_cast<unsigned>(pts.size()), 2);
    if (seq == nullptr) g.fail("coordinate sequence");
    for (unsigned k = 0; k < pts.size(); ++k) GEOSCoordSeq_setXY_r(g.h, seq, k, pts[k].x(), pts[k].y());
    return g.check(GEOSGeom_createLineString_r(g.h, seq), "bound line");
  };
  auto distance = [&](const G& a, const G& b) {
    double d = 0.0;
    if (GEOSDistance_r(g.h, a.g, b.g, &d) == 0) g.fail("distance");
    return d;
  };
  for (std::size_t li = 0; li < aoi.lanes.size(); ++li) {
    const core::AoiLane& al = aoi.lanes[li];
    if (al.order != 1 || al.type == core::InteractionType::Keeping || candidates.empty()) continue;
    const core::Lane* lane = map.find(al.lane);
    if (lane == nullptr || lane->left.line.size() < 2 || lane->right.line.size() < 2 || changes(al.lane)) continue;
    // (a, c) the candidates on another lane than L covering at least blocker_min_overlap_area of L's cells.
    struct Member {
      std::size_t feet;  // into known_feet
      double lowest;     // L's lowest station under it [m]
      int32_t id;
    };
    std::vector<Member> on_lane;
    for (const auto& [feet, lane_of] : candidates) {
      if (lane_of == li) continue;
      core::Box2 fb;
      for (const auto& p : road_users[known_index[feet]].box.corners()) fb.extend(p);
      double covered = 0.0, lowest = std::numeric_limits<double>::infinity();
      for (std::size_t ci = 0; ci < al.cells.size(); ++ci) {
        if (!cell_boxes[li][ci].intersects(fb)) continue;
        const double a = g.meetArea(cell_geoms[li][ci], known_feet[feet]);
        if (a <= 0.0) continue;
        covered += a;
        lowest = std::min(lowest, al.cells[ci].s_begin);
      }
      if (covered >= params_.blocker_min_overlap_area)
        on_lane.push_back({feet, lowest, road_users[known_index[feet]].id});
    }
    if (on_lane.empty()) continue;
    // (d) closed: from the left bound, road users closer than the passing width to one another reach the right bound.
    const G left = boundLine(lane->left), right = boundLine(lane->right);
    const double w = params_.min_passing_width;
    std::vector<bool> wall(on_lane.size(), false);
    std::vector<std::size_t> frontier;
    for (std::size_t i = 0; i < on_lane.size(); ++i) {
      if (distance(left, known_feet[on_lane[i].feet]) < w) {
        wall[i] = true;
        frontier.push_back(i);
      }
    }
    while (!frontier.empty()) {
      const std::size_t i = frontier.back();
      frontier.pop_back();
      for (std::size_t j = 0; j < on_lane.size(); ++j) {
        if (!wall[j] && distance(known_feet[on_lane[i].feet], known_feet[on_lane[j].feet]) < w) {
          wall[j] = true;
          frontier.push_back(j);
        }
      }
    }
    bool closed = false;
    double lowest = std::numeric_limits<double>::infinity();
    int32_t cause = -1;
    for (std::size_t i = 0; i < on_lane.size(); ++i) {
      if (!wall[i]) continue;
      closed |= distance(right, known_feet[on_lane[i].feet]) < w;
      if (on_lane[i].lowest < lowest) {
        lowest = on_lane[i].lowest;
        cause = on_lane[i].id;
      }
    }
    if (!closed) continue;
    // (f) before L's interaction point.
    if (al.leads_into == 0 && al.interaction.lane == al.lane && lowest > al.interaction.s + 1e-6) continue;
    for (std::size_t i = 0; i < on_lane.size(); ++i) {
      if (wall[i]) out.objects[known_index[on_lane[i].feet]].blocks.push_back(al.lane);
    }
    // The lane up to the wall, then the AOI predecessors all of whose traffic goes on into a lane in P.
    std::vector<std::pair<std::size_t, double>> todo{{li, lowest}};
    std::unordered_set<std::size_t> done;
    while (!todo.empty()) {
      const auto [l, upto] = todo.back();
      todo.pop_back();
      if (!done.insert(l).second) continue;
      auto& cells = out.lanes[l].cells;
      for (std::size_t ci = 0; ci < cells.size(); ++ci) {
        if (cells[ci].s_end <= upto + 1e-9 && protect_by[l][ci] < 0) protect_by[l][ci] = cause;
      }
      const LaneId here = out.lanes[l].lane;
      for (LaneId p : map.relations(here).predecessors) {
        auto it = lane_index.find(p);
        if (it == lane_index.end() || changes(p)) continue;
        bool elsewhere = false;
        for (LaneId next : map.relations(p).successors) elsewhere |= next != here && lane_index.count(next) != 0;
        if (!elsewhere) todo.push_back({it->second, std::numeric_limits<double>::infinity()});
      }
    }
  }

  // ---- Final states: the properties only refine what is not seen.
  for (std::size_t li = 0; li < out.lanes.size(); ++li) {
    for (std::size_t ci = 0; ci < out.lanes[li].cells.size(); ++ci) {
      TruthCell& c = out.lanes[li].cells[ci];
      if (c.base != TruthState::Hidden && c.base != TruthState::Unknown) continue;
      if (protect_by[li][ci] >= 0) {
        c.state = TruthState::Protected;
        c.cause_object = protect_by[li][ci];
      } else if (safety_by[li][ci] >= 0) {
        c.state = TruthState::Safety;
        c.cause_object = safety_by[li][ci];
      }
    }
  }
  return out;
}

}  // namespace truth
}  // namespace interaction_lane_grid
