// Lanelet2 OSM loading: nodes -> projected points, ways -> bounds, lanelet relations -> lanes. Every problem is
// named by element and id in the load report; only a file that yields no usable coordinates is fatal.

#include <sys/stat.h>
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <unordered_map>

#include <GeographicLib/LocalCartesian.hpp>
#include <GeographicLib/MGRS.hpp>
#include <GeographicLib/UTMUPS.hpp>
#include <pugixml.hpp>

#include "interaction_lane_grid/core/common/errors.hpp"
#include "interaction_lane_grid/core/common/geos.hpp"
#include "interaction_lane_grid/core/map/lane_map.hpp"

namespace interaction_lane_grid {
namespace core {
namespace {

// A distance for a message, rounded to a whole number: never a cast to an integer, which is undefined for a
// coordinate mistyped by many orders of magnitude (a node 2e76 m away: found by the osm_loader fuzz target).
std::string wholeNumber(double v) {
  char buf[40];
  std::snprintf(buf, sizeof(buf), std::abs(v) < 1e15 ? "%.0f" : "%.3g", v);
  return buf;
}

struct RawNode {
  double lat = 0.0, lon = 0.0;
  bool has_latlon = false;
  double local_x = 0.0, local_y = 0.0;
  bool has_local = false;
  double ele = 0.0;
  double geo_ele = 0.0;  // the `ele` tag alone: the height Lanelet2 projects lat/lon with [m]
  Point2 xy{0.0, 0.0};
  bool far = false;  // farther than max_node_distance from the rest of the map
  bool usable = false;
};

struct RawWay {
  std::vector<int64_t> nodes;
  std::map<std::string, std::string> tags;
  std::string problem;  // non-empty: the way cannot be used, and why
};

// Strict: the whole attribute is one finite number ("1,5", "12abc", "" and "nan" are not numbers).
bool parseDouble(const char* s, double* out) {
  if (s == nullptr || *s == '\0') return false;
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(s, &end);
  if (end == s || *end != '\0' || errno == ERANGE || !std::isfinite(v)) return false;
  *out = v;
  return true;
}

// Lanelet2's boolean attribute values.
std::optional<bool> parseBool(const std::string& v) {
  if (v == "yes" || v == "true" || v == "1") return true;
  if (v == "no" || v == "false" || v == "0") return false;
  return std::nullopt;
}

bool parseId(const char* s, int64_t* out) {
  if (s == nullptr || *s == '\0') return false;
  char* end = nullptr;
  errno = 0;
  const long long v = std::strtoll(s, &end, 10);
  if (end == s || *end != '\0' || errno == ERANGE) return false;
  *out = v;
  return true;
}

std::map<std::string, std::string> tagsOf(const pugi::xml_node& n) {
  std::map<std::string, std::string> t;
  for (const pugi::xml_node& tag : n.children("tag"))
    t[tag.attribute("k").as_string()] = tag.attribute("v").as_string();
  return t;
}

std::string tagOr(const std::map<std::string, std::string>& t, const std::string& k, const std::string& d = "") {
  auto it = t.find(k);
  return it == t.end() ? d : it->second;
}

// Lanelet2's velocity values: "50" (km/h), "50 km/h", "50kmh", "30 mph", "13.9 m/s" -> m/s. Anything else: none.
std::optional<double> parseSpeed(const std::string& v) {
  if (v.empty()) return std::nullopt;
  char* end = nullptr;
  errno = 0;
  const double x = std::strtod(v.c_str(), &end);
  if (end == v.c_str() || errno == ERANGE || !std::isfinite(x) || x <= 0.0) return std::nullopt;
  std::string unit(end);
  unit.erase(std::remove(unit.begin(), unit.end(), ' '), unit.end());
  if (unit.empty() || unit == "km/h" || unit == "kmh" || unit == "kph") return x / 3.6;
  if (unit == "mph") return x * 0.44704;
  if (unit == "m/s" || unit == "mps") return x;
  return std::nullopt;
}

bool startsWith(const std::string& s, const std::string& prefix) { return s.compare(0, prefix.size(), prefix) == 0; }

// Lanelet2's override lookup: the tag whose key is `prefix` or a prefix of `full` (e.g. "participant" or
// "participant:vehicle" for "participant:vehicle"), read as a boolean.
std::optional<bool> overrideOf(const std::map<std::string, std::string>& tags, const std::string& prefix,
                               const std::string& full) {
  for (const auto& kv : tags) {
    if (kv.first.size() >= prefix.size() && startsWith(full, kv.first)) return parseBool(kv.second);
  }
  return std::nullopt;
}

bool hasOverride(const std::map<std::string, std::string>& tags, const std::string& prefix) {
  return std::any_of(tags.begin(), tags.end(), [&](const auto& kv) { return startsWith(kv.first, prefix); });
}

// Signed distance of p from a polyline (left positive): distance to the nearest segment, side of that segment.
double signedDistance(const Polyline& line, const Point2& p) {
  const auto& pts = line.points();
  double best = std::numeric_limits<double>::infinity();
  double sign = 1.0;
  for (std::size_t i = 0; i + 1 < pts.size(); ++i) {
    const Point2 d = pts[i + 1] - pts[i];
    const double len2 = d.squaredNorm();
    const double t = len2 > 0.0 ? std::clamp((p - pts[i]).dot(d) / len2, 0.0, 1.0) : 0.0;
    const double dist = (p - (pts[i] + t * d)).norm();
    if (dist < best) {
      best = dist;
      const Point2 r = p - pts[i];
      sign = d.x() * r.y() - d.y() * r.x() >= 0.0 ? 1.0 : -1.0;
    }
  }
  return sign * best;
}

LaneSubtype subtypeOf(const std::string& s) {
  static const std::map<std::string, LaneSubtype> kMap{{"road", LaneSubtype::Road},
                                                       {"highway", LaneSubtype::Highway},
                                                       {"play_street", LaneSubtype::PlayStreet},
                                                       {"exit", LaneSubtype::Exit},
                                                       {"bus_lane", LaneSubtype::BusLane},
                                                       {"bicycle_lane", LaneSubtype::BicycleLane},
                                                       {"crosswalk", LaneSubtype::Crosswalk},
                                                       {"walkway", LaneSubtype::Walkway},
                                                       {"stairs", LaneSubtype::Stairs},
                                                       {"shared_walkway", LaneSubtype::SharedWalkway},
                                                       {"", LaneSubtype::Road}};
  auto it = kMap.find(s);
  return it == kMap.end() ? LaneSubtype::Other : it->second;
}

// Lanelet2's GenericTrafficRules::canPass(subtype) table (lanelet2_traffic_rules 1.2.3): who may use a lanelet of
// this subtype when no participant:* tag says otherwise. The raw tag: a lanelet without subtype is for vehicles only.
bool subtypeAllows(const std::string& subtype, const std::string& participant) {
  static const std::map<std::string, std::set<std::string>> kTable{
      {"", {"vehicle"}},
      {"road", {"vehicle", "bicycle"}},
      {"highway", {"vehicle"}},
      {"bicycle_lane", {"bicycle"}},
      {"play_street", {"pedestrian", "bicycle", "vehicle"}},
      {"exit", {"pedestrian", "bicycle", "vehicle"}},
      {"walkway", {"pedestrian"}},
      {"crosswalk", {"pedestrian"}},
      {"stairs", {"pedestrian"}},
      {"shared_walkway", {"pedestrian", "bicycle"}}};
  auto it = kTable.find(subtype);
  return it != kTable.end() && it->second.count(participant) != 0;
}

// Lanelet2's canPass for a participant: participant:* tags, when any, are an exclusive list; else the subtype.
bool canPass(const std::map<std::string, std::string>& tags, const std::string& participant) {
  if (hasOverride(tags, "participant"))
    return overrideOf(tags, "participant", "participant:" + participant).value_or(false);
  return subtypeAllows(tagOr(tags, "subtype"), participant);
}

// Lanelet2's isDrivingDir for the lanelet inverted: one_way, else one_way:<participant>, else pedestrians only.
bool passableInverted(const std::map<std::string, std::string>& tags, const std::string& participant) {
  if (const auto ow = parseBool(tagOr(tags, "one_way", "?"))) return !*ow;
  if (hasOverride(tags, "one_way")) return !overrideOf(tags, "one_way", "one_way:" + participant).value_or(true);
  return participant == "pedestrian";
}

class Loader {
 public:
  Loader(const LaneMapOptions& o, std::string source) : opt_(o) { report_.source = std::move(source); }

  LaneMap load(const pugi::xml_document& doc) {
    const pugi::xml_node osm = doc.child("osm");
    if (!osm) throw MapLoadError(report_.source + ": no <osm> root element");
    readNodes(osm);
    project(osm);
    readWays(osm);
    std::vector<Lane> lanes = readLanelets(osm);
    progress("graph", 0, 1);
    report_.lanelets_loaded = report_.lanelets_total - report_.lanelets_skipped.size();
    if (inverted_bounds_ > 0) {
      issue(LoadIssue::Severity::Warning, "map", 0,
            std::to_string(inverted_bounds_) +
                " lanelet(s) store a bound against the driving direction; aligned geometrically, as Lanelet2 does");
    }
    LaneMap map(std::move(lanes), std::move(report_), opt_.graph);
    progress("graph", 1, 1);
    return map;
  }

 private:
  void progress(const char* stage, std::size_t done, std::size_t total) const {
    if (opt_.progress) opt_.progress(stage, done, total);
  }

  void issue(LoadIssue::Severity s, const std::string& element, int64_t id, const std::string& msg) {
    report_.issues.push_back({s, element, id, msg});
  }
  void warnOnce(const std::string& kind, const std::string& element, int64_t id, const std::string& msg) {
    if (warned_.insert(kind).second) issue(LoadIssue::Severity::Warning, element, id, msg);
  }

  void readNodes(const pugi::xml_node& osm) {
    for (const pugi::xml_node& n : osm.children("node")) {
      int64_t id = 0;
      if (!parseId(n.attribute("id").value(), &id)) {
        issue(LoadIssue::Severity::Error, "node", 0,
              std::string("node without a valid id ('") + n.attribute("id").value() + "'), ignored");
        continue;
      }
      RawNode r;
      const pugi::xml_attribute lat = n.attribute("lat"), lon = n.attribute("lon");
      if (lat || lon) {
        const bool ok = parseDouble(lat.value(), &r.lat) && parseDouble(lon.value(), &r.lon);
        if (!ok || std::abs(r.lat) > 90.0 || std::abs(r.lon) > 180.0) {
          issue(LoadIssue::Severity::Error, "node", id,
                std::string("lat '") + lat.value() + "' / lon '" + lon.value() +
                    "' is not a valid coordinate; elements using this node are skipped");
        } else {
          // 0,0 is what exporters write for "no global position" (local_x/local_y maps).
          r.has_latlon = !(r.lat == 0.0 && r.lon == 0.0);
        }
      }
      const auto tags = tagsOf(n);
      const std::string lx = tagOr(tags, "local_x"), ly = tagOr(tags, "local_y");
      if (!lx.empty() || !ly.empty()) {
        r.has_local = parseDouble(lx.c_str(), &r.local_x) && parseDouble(ly.c_str(), &r.local_y);
        if (!r.has_local) {
          issue(LoadIssue::Severity::Error, "node", id,
                "local_x '" + lx + "' / local_y '" + ly + "' is not a valid coordinate");
        }
      }
      for (const char* k : {"ele", "local_z"}) {
        const std::string v = tagOr(tags, k);
        if (v.empty()) continue;
        if (parseDouble(v.c_str(), &r.ele)) {
          if (std::string(k) == "ele") r.geo_ele = r.ele;
          break;
        }
        r.ele = 0.0;
        issue(LoadIssue::Severity::Warning, "node", id, std::string(k) + " '" + v + "' is not a number; 0 m used");
      }
      if (!nodes_.emplace(id, r).second) {
        issue(LoadIssue::Severity::Error, "node", id, "duplicate node id; the first definition is kept");
        continue;
      }
      order_.push_back(id);
    }
  }

  // A mistyped coordinate puts a node thousands of km away: every lane using it would span the gap (gigabytes of
  // centerline). Nodes farther than max_node_distance from the median position are reported and not used.
  template <typename Get>
  void rejectFarNodes(Get xy_of, bool (*has)(const RawNode&), const char* what) {
    std::vector<double> xs, ys;
    for (const auto& kv : nodes_) {
      if (!has(kv.second)) continue;
      const Point2 p = xy_of(kv.second);
      xs.push_back(p.x());
      ys.push_back(p.y());
    }
    if (xs.empty()) return;
    auto median = [](std::vector<double> v) {
      std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
      return v[v.size() / 2];
    };
    const Point2 c(median(xs), median(ys));
    for (int64_t id : order_) {
      RawNode& r = nodes_.at(id);
      if (!has(r)) continue;
      const double d = (xy_of(r) - c).norm();
      if (d > opt_.max_node_distance) {
        issue(LoadIssue::Severity::Error, "node", id,
              std::string("is ") + wholeNumber(d / 1000.0) + " km from the map's median " + what +
                  " position (limit max_node_distance " + wholeNumber(opt_.max_node_distance) +
                  " m): a mistyped coordinate? Elements using this node are skipped");
        r.far = true;
      }
    }
  }

  void project(const pugi::xml_node& osm) {
    if (nodes_.empty()) throw MapLoadError(report_.source + ": the map has no nodes, so no coordinates at all");
    std::size_t latlon = 0, local = 0;
    for (const auto& kv : nodes_) {
      latlon += kv.second.has_latlon ? 1 : 0;
      local += kv.second.has_local ? 1 : 0;
    }
    Projection mode = opt_.projection;
    if (mode == Projection::Auto) {
      mode = (latlon == nodes_.size() || latlon >= local) && latlon > 0 ? Projection::LatLon : Projection::LocalXY;
    }
    if (mode == Projection::LatLon && latlon == 0) {
      throw MapLoadError(report_.source + ": no node has usable lat/lon" +
                         (local > 0 ? " (the nodes have local_x/local_y: use the local_xy projection)" : ""));
    }
    if (mode == Projection::LocalXY && local == 0) {
      throw MapLoadError(report_.source + ": no node has local_x/local_y tags");
    }
    report_.projection_used = mode;
    if (mode == Projection::LatLon) {
      // Far-node check on an equirectangular approximation (metres), good to a few percent at map scale.
      std::vector<double> lats;
      for (const auto& kv : nodes_)
        if (kv.second.has_latlon) lats.push_back(kv.second.lat);
      std::nth_element(lats.begin(), lats.begin() + static_cast<std::ptrdiff_t>(lats.size() / 2), lats.end());
      const double lat0 = lats[lats.size() / 2];
      const double kx = 111320.0 * std::cos(lat0 * M_PI / 180.0), ky = 110574.0;
      rejectFarNodes([kx, ky](const RawNode& r) { return Point2(r.lon * kx, r.lat * ky); },
                     [](const RawNode& r) { return r.has_latlon; }, "lat/lon");
      const pugi::xml_node geo = osm.child("geoReference");
      GeoOrigin o;
      if (opt_.origin) {
        o = *opt_.origin;
        report_.origin_source = "parameter";
      } else if (geo && parseDouble(geo.attribute("lat").value(), &o.lat) &&
                 parseDouble(geo.attribute("lon").value(), &o.lon)) {
        report_.origin_source = "map geoReference";
      } else {
        const RawNode* f = nullptr;
        for (int64_t id : order_) {
          const RawNode& r = nodes_.at(id);
          if (r.has_latlon && !r.far) {
            f = &r;
            break;
          }
        }
        if (f == nullptr) throw MapLoadError(report_.source + ": no node has a usable lat/lon");
        o.lat = std::round(f->lat * 100.0) / 100.0;
        o.lon = std::round(f->lon * 100.0) / 100.0;
        report_.origin_source = "first node (rounded to 0.01 deg)";
        report_.origin_fallback = true;
        issue(LoadIssue::Severity::Warning, "map", 0,
              "no origin given and no geoReference in the map: the local frame's origin falls back to the first "
              "node rounded to 0.01 deg (lat " +
                  std::to_string(o.lat) + ", lon " + std::to_string(o.lon) +
                  "); it will not match the vehicle's localization frame unless that uses the same origin");
      }
      report_.origin = o;
      report_.frame = opt_.frame;
      if (opt_.frame == MapFrame::LocalTangent) {
        GeographicLib::LocalCartesian proj(o.lat, o.lon, 0.0);
        report_.frame_name = "local tangent plane";
        for (auto& kv : nodes_) {
          RawNode& r = kv.second;
          if (!r.has_latlon || r.far) continue;
          double x = 0.0, y = 0.0, z = 0.0;
          // With the node's height, as Lanelet2's LocalCartesianProjector: at height h and distance d from the
          // origin, the tangent plane's east/north move by about d * h / R (1 cm at 1 km and 70 m).
          proj.Forward(r.lat, r.lon, r.geo_ele, x, y, z);
          r.xy = Point2(x, y);
          r.usable = true;
        }
      } else {
        projectUtm(o);
      }
    } else {
      report_.origin_source = "none (local_x/local_y)";
      rejectFarNodes([](const RawNode& r) { return Point2(r.local_x, r.local_y); },
                     [](const RawNode& r) { return r.has_local; }, "local_x/local_y");
      for (auto& kv : nodes_) {
        if (!kv.second.has_local || kv.second.far) continue;
        kv.second.xy = Point2(kv.second.local_x, kv.second.local_y);
        kv.second.usable = true;
      }
    }
    std::size_t unusable = 0;
    for (const auto& kv : nodes_) unusable += kv.second.usable ? 0 : 1;
    if (unusable > 0) {
      issue(LoadIssue::Severity::Warning, "map", 0,
            std::to_string(unusable) + " node(s) have no usable " +
                (mode == Projection::LatLon ? "lat/lon" : "local_x/local_y") + "; elements using them are skipped");
    }
  }

  // UTM in one zone (the parameter's, else the origin's); MGRS: the same, relative to the origin's 100 km square.
  void projectUtm(const GeoOrigin& o) {
    if (opt_.utm_zone < 0 || opt_.utm_zone > 60) {
      throw InvalidArgument("utm_zone must be 1..60 (0: from the origin), got " + std::to_string(opt_.utm_zone));
    }
    int zone = 0;
    bool north = true;
    double x0 = 0.0, y0 = 0.0;
    try {
      GeographicLib::UTMUPS::Forward(o.lat, o.lon, zone, north, x0, y0,
                                     opt_.utm_zone > 0 ? opt_.utm_zone : GeographicLib::UTMUPS::STANDARD);
    } catch (const std::exception& e) {
      throw MapLoadError(report_.source + ": the origin cannot be projected to UTM: " + e.what());
    }
    double ox = 0.0, oy = 0.0;
    report_.frame_name = "UTM " + std::to_string(zone) + (north ? "N" : "S");
    if (opt_.frame == MapFrame::Mgrs) {
      std::string square;
      GeographicLib::MGRS::Forward(zone, north, x0, y0, o.lat, 0, square);
      ox = std::floor(x0 / 1e5) * 1e5;
      oy = std::floor(y0 / 1e5) * 1e5;
      report_.frame_name = "MGRS " + square;
    }
    std::size_t failed = 0;
    for (int64_t id : order_) {
      RawNode& r = nodes_.at(id);
      if (!r.has_latlon || r.far) continue;
      int z = 0;
      bool n = true;
      double x = 0.0, y = 0.0;
      try {
        GeographicLib::UTMUPS::Forward(r.lat, r.lon, z, n, x, y, zone);
      } catch (const std::exception& e) {
        if (++failed <= 10)
          issue(LoadIssue::Severity::Error, "node", id, std::string("UTM projection failed: ") + e.what());
        continue;
      }
      if (n != north) y += north ? -1e7 : 1e7;  // the other hemisphere's false northing
      r.xy = Point2(x - ox, y - oy);
      r.usable = true;
    }
  }

  void readWays(const pugi::xml_node& osm) {
    for (const pugi::xml_node& w : osm.children("way")) {
      int64_t id = 0;
      if (!parseId(w.attribute("id").value(), &id)) {
        issue(LoadIssue::Severity::Error, "way", 0, "way without a valid id, ignored");
        continue;
      }
      RawWay r;
      r.tags = tagsOf(w);
      for (const pugi::xml_node& nd : w.children("nd")) {
        int64_t ref = 0;
        if (!parseId(nd.attribute("ref").value(), &ref)) {
          r.problem = "has a <nd> without a valid ref";
          break;
        }
        auto it = nodes_.find(ref);
        if (it == nodes_.end()) {
          r.problem = "references missing node " + std::to_string(ref);
          break;
        }
        if (!it->second.usable) {
          r.problem = "references node " + std::to_string(ref) + " which has no usable coordinates" +
                      (it->second.far ? " (far from the rest of the map)" : "");
          break;
        }
        // Drop consecutive duplicates (same node or same position), which carry no geometry.
        const double step = r.nodes.empty() ? 0.0 : (nodes_.at(r.nodes.back()).xy - it->second.xy).norm();
        if (!r.nodes.empty() && (r.nodes.back() == ref || step < 1e-6)) continue;
        if (step > opt_.max_way_segment) {
          r.problem = "has nodes " + std::to_string(r.nodes.back()) + " and " + std::to_string(ref) + " " +
                      wholeNumber(step) + " m apart (limit max_way_segment " + wholeNumber(opt_.max_way_segment) +
                      " m): a mistyped coordinate?";
          break;
        }
        r.nodes.push_back(ref);
      }
      if (r.problem.empty() && r.nodes.size() < 2) r.problem = "has fewer than 2 distinct points";
      if (!ways_.emplace(id, std::move(r)).second) {
        issue(LoadIssue::Severity::Error, "way", id, "duplicate way id; the first definition is kept");
      }
    }
  }

  // Bound from a way, oriented as stored; the caller inverts it when needed.
  bool makeBound(int64_t lanelet, const char* role, int64_t way_id, LaneBound* out) {
    auto it = ways_.find(way_id);
    if (it == ways_.end()) {
      issue(LoadIssue::Severity::Error, "lanelet", lanelet,
            std::string(role) + " bound way " + std::to_string(way_id) + " is missing; lanelet skipped");
      return false;
    }
    if (!it->second.problem.empty()) {
      issue(
          LoadIssue::Severity::Error, "lanelet", lanelet,
          std::string(role) + " bound way " + std::to_string(way_id) + " " + it->second.problem + "; lanelet skipped");
      return false;
    }
    std::vector<Point2> pts;
    out->z.clear();
    for (int64_t nid : it->second.nodes) {
      pts.push_back(nodes_.at(nid).xy);
      out->z.push_back(nodes_.at(nid).ele);
    }
    out->line = Polyline(std::move(pts));
    out->way_id = way_id;
    out->inverted = false;
    out->type = tagOr(it->second.tags, "type");
    out->subtype = tagOr(it->second.tags, "subtype");
    out->lane_change = tagOr(it->second.tags, "lane_change");
    out->lane_change_left = tagOr(it->second.tags, "lane_change:left");
    out->lane_change_right = tagOr(it->second.tags, "lane_change:right");
    return true;
  }

  static LaneBound inverted(const LaneBound& b) {
    LaneBound r = b;
    r.line = b.line.reversed();
    r.z.assign(b.z.rbegin(), b.z.rend());
    r.inverted = !b.inverted;
    return r;
  }

  // Regulatory elements, before the lanelets that refer to them: right_of_way / all_way_stop roles, traffic lights,
  // and speed_limit elements (a `limit` tag, else the number in `sign_type`, e.g. de274-60).
  void readRegulatoryElements(const pugi::xml_node& osm) {
    for (const pugi::xml_node& rel : osm.children("relation")) {
      const auto tags = tagsOf(rel);
      if (tagOr(tags, "type") != "regulatory_element") continue;
      int64_t id = 0;
      if (!parseId(rel.attribute("id").value(), &id)) continue;
      const std::string sub = tagOr(tags, "subtype");
      using K = RegulatoryRole::Kind;
      if (sub == "traffic_light") element_kind_[id] = K::TrafficLight;
      if (sub == "all_way_stop") element_kind_[id] = K::AllWayStop;
      if (sub == "right_of_way" || sub == "all_way_stop") {
        // The lanelets named in the element: right_of_way / yield roles (an all-way stop's lanelets all yield).
        for (const pugi::xml_node& m : rel.children("member")) {
          int64_t ref = 0;
          if (std::string(m.attribute("type").as_string()) != "relation" || !parseId(m.attribute("ref").value(), &ref))
            continue;
          const std::string role = m.attribute("role").as_string();
          if (sub == "all_way_stop" && (role == "yield" || role == "right_of_way")) {
            roles_[ref].push_back({id, K::AllWayStop});
          } else if (role == "right_of_way") {
            roles_[ref].push_back({id, K::RightOfWay});
          } else if (role == "yield") {
            roles_[ref].push_back({id, K::Yield});
          }
        }
        continue;
      }
      if (sub != "speed_limit") continue;
      std::optional<double> v = parseSpeed(tagOr(tags, "limit"));
      if (!v) {
        const std::string sign = tagOr(tags, "sign_type");
        const auto dash = sign.find_last_of("-_");
        if (dash != std::string::npos) v = parseSpeed(sign.substr(dash + 1));
      }
      if (!v) {
        issue(LoadIssue::Severity::Warning, "regulatory_element", id,
              "speed_limit element has no readable `limit` or `sign_type` (e.g. de274-60); ignored");
        continue;
      }
      speed_limits_[id] = *v;
    }
  }

  std::vector<Lane> readLanelets(const pugi::xml_node& osm) {
    static const std::set<std::string> kKnownRegelems{"traffic_light", "traffic_sign", "right_of_way", "all_way_stop",
                                                      "speed_limit"};
    static const std::set<std::string> kQuietRelations{"multipolygon", "area", "regulatory_element", "lanelet"};
    std::vector<Lane> lanes;
    std::set<int64_t> seen;
    geos::Context ctx;
    readRegulatoryElements(osm);
    std::size_t n_relations = 0, done = 0;
    for (const pugi::xml_node& rel : osm.children("relation")) {
      (void)rel;
      ++n_relations;
    }
    for (const pugi::xml_node& rel : osm.children("relation")) {
      if (++done % 256 == 0 || done == n_relations) progress("lanelets", done, n_relations);
      int64_t id = 0;
      const bool has_id = parseId(rel.attribute("id").value(), &id);
      const auto tags = tagsOf(rel);
      const std::string type = tagOr(tags, "type");
      if (type == "regulatory_element") {
        const std::string sub = tagOr(tags, "subtype");
        if (!kKnownRegelems.count(sub)) {
          warnOnce("regelem:" + sub, "regulatory_element", id,
                   "regulatory element subtype '" + sub + "' is not interpreted (tolerated; first seen here)");
        }
        continue;
      }
      if (type != "lanelet") {
        if (!kQuietRelations.count(type)) {
          warnOnce("relation:" + type, "relation", id, "relation type '" + type + "' is ignored (first seen here)");
        }
        continue;
      }
      ++report_.lanelets_total;
      auto skip = [&](const std::string& msg) {
        issue(LoadIssue::Severity::Error, "lanelet", id, msg);
        report_.lanelets_skipped.push_back(id);
      };
      if (!has_id) {
        skip("lanelet without a valid id; skipped");
        continue;
      }
      if (!seen.insert(id).second) {
        skip("duplicate lanelet id; the later definition is skipped");
        continue;
      }
      int64_t left_id = 0, right_id = 0;
      int n_left = 0, n_right = 0;
      std::optional<std::pair<int64_t, double>> regelem_limit;
      std::vector<RegulatoryRole> referenced;  // traffic lights and all-way stops the lanelet refers to
      for (const pugi::xml_node& m : rel.children("member")) {
        const std::string role = m.attribute("role").as_string();
        int64_t ref = 0;
        const std::string mtype = m.attribute("type").as_string();
        if (mtype == "relation" && role == "regulatory_element" && parseId(m.attribute("ref").value(), &ref)) {
          auto sl = speed_limits_.find(ref);
          if (sl != speed_limits_.end() && !regelem_limit) regelem_limit = std::make_pair(ref, sl->second);
          auto kind = element_kind_.find(ref);
          if (kind != element_kind_.end()) referenced.push_back({ref, kind->second});
          continue;
        }
        if (mtype != "way" || !parseId(m.attribute("ref").value(), &ref)) continue;
        if (role == "left") {
          left_id = ref;
          ++n_left;
        } else if (role == "right") {
          right_id = ref;
          ++n_right;
        }
      }
      if (n_left != 1 || n_right != 1) {
        skip("needs exactly one left and one right bound way, has " + std::to_string(n_left) + " left and " +
             std::to_string(n_right) + " right; skipped");
        continue;
      }
      LaneBound left, right;
      const std::size_t before = report_.issues.size();
      if (!makeBound(id, "left", left_id, &left) || !makeBound(id, "right", right_id, &right)) {
        report_.lanelets_skipped.push_back(id);
        (void)before;
        continue;
      }
      // Like Lanelet2's loader (geometry::align), trust neither way's stored direction: the left bound is inverted
      // unless the right bound's middle point lies on its right, then the right bound unless the left bound's
      // middle point lies on its left. Maps store either bound backwards routinely.
      auto middle = [](const LaneBound& b) {
        const auto& p = b.line.points();
        return p.size() > 2 ? p[p.size() / 2] : Point2(0.5 * (p.front() + p.back()));
      };
      if (!(signedDistance(left.line, middle(right)) < 0.0)) left = inverted(left);
      if (!(signedDistance(right.line, middle(left)) > 0.0)) right = inverted(right);
      if (left.inverted || right.inverted) ++inverted_bounds_;
      const auto pair = std::make_pair(left_id, right_id);
      const auto dup = bound_pairs_.emplace(pair, id);
      if (!dup.second) {
        skip("uses the same left and right ways (" + std::to_string(left_id) + ", " + std::to_string(right_id) +
             ") as lanelet " + std::to_string(dup.first->second) + ": a duplicate; skipped");
        continue;
      }
      const std::string sub = tagOr(tags, "subtype", "road");
      const LaneSubtype subtype = subtypeOf(sub);
      if (subtype == LaneSubtype::Other) {
        warnOnce("subtype:" + sub, "lanelet", id,
                 "lanelet subtype '" + sub + "' is unknown; kept as a non-vehicle lane");
      }
      // Lanelet2's vehicle rules: participant:* tags, when any, are an exclusive list (participant:bicycle=yes
      // alone excludes cars); otherwise the subtype decides.
      bool vehicle = subtype == LaneSubtype::Road || subtype == LaneSubtype::Highway ||
                     subtype == LaneSubtype::PlayStreet || subtype == LaneSubtype::Exit;
      if (hasOverride(tags, "participant")) {
        vehicle = overrideOf(tags, "participant", "participant:vehicle").value_or(false);
      }
      // Driven against its bounds only when one_way (or one_way:vehicle) says "no"; vehicles default to one way.
      bool one_way = true;
      if (const auto ow = parseBool(tagOr(tags, "one_way", "?"))) {
        one_way = *ow;
      } else if (hasOverride(tags, "one_way")) {
        one_way = overrideOf(tags, "one_way", "one_way:vehicle").value_or(true);
      }

      // Vulnerable road users' lanes (issue 17): not for vehicles, for pedestrians and/or bicycles by the same rules;
      // the lane against the bounds carries the participants that may use it that way (a crosswalk is walked both
      // ways). Vehicle lanes keep their graph alone (participants = vehicle).
      uint8_t vru_fwd = 0, vru_back = 0;
      if (!vehicle) {
        for (const auto& p :
             {std::make_pair(kParticipantPedestrian, "pedestrian"), std::make_pair(kParticipantBicycle, "bicycle")}) {
          if (!canPass(tags, p.second)) continue;
          vru_fwd |= p.first;
          // A crosswalk is a crossing from either kerb whatever its one_way tag (Autoware's tools write one_way=yes
          // on every lanelet; Lanelet2 would then walk it one way only: the comparison lists it as explained).
          const bool crosswalk = subtype == LaneSubtype::Crosswalk && p.first == kParticipantPedestrian;
          if (crosswalk || passableInverted(tags, p.second)) vru_back |= p.first;
        }
      }

      auto build = [&](LaneId lane_id, LaneBound l, LaneBound r) -> bool {
        Lane lane;
        try {
          lane = makeLane(lane_id, std::move(l), std::move(r), opt_.centerline_step);
        } catch (const Error& e) {
          skip(std::string(e.what()) + "; skipped");
          return false;
        }
        std::string reason;
        try {
          geos::Geometry g = geos::makePolygon(ctx, lane.polygon);
          if (!geos::isValid(ctx, g, &reason)) {
            // A tiny hook at a bound's end (common in hand-drawn maps) makes a bow-tie whose lobes barely differ
            // from the intended shape: keep such lanes with a warning, skip really broken ones.
            const double repaired = geos::area(ctx, geos::makeValid(ctx, g));
            const double ring_area = std::abs(signedArea(lane.polygon));
            if (!(repaired > 0.0) || std::abs(repaired - ring_area) > 0.02 * repaired) {
              skip("polygon is not simple (" + reason + "); skipped");
              return false;
            }
            issue(LoadIssue::Severity::Warning, "lanelet", id,
                  "polygon has a small self-intersection (" + reason + "); kept");
          }
          if (geos::area(ctx, g) < 0.1) {
            skip("polygon is degenerate (area below 0.1 m^2); skipped");
            return false;
          }
        } catch (const GeometryError& e) {
          skip(std::string("polygon rejected: ") + e.what() + "; skipped");
          return false;
        }
        lane.subtype = subtype;
        lane.subtype_name = sub;
        if (auto r = roles_.find(id); r != roles_.end()) lane.regulatory = r->second;
        for (const RegulatoryRole& r : referenced) {
          const bool dup = std::any_of(lane.regulatory.begin(), lane.regulatory.end(), [&](const RegulatoryRole& q) {
            return q.element == r.element && q.kind == r.kind;
          });
          if (!dup) lane.regulatory.push_back(r);
        }
        lane.location = tagOr(tags, "location");
        lane.vehicle = vehicle;
        lane.one_way = one_way;
        if (!vehicle) {
          lane.participants = lane_id < 0 ? vru_back : vru_fwd;
          lane.one_way = vru_back == 0;
        }
        // Lanelet2's order: a speed_limit regulatory element, then the lanelet's speed_limit tag (Autoware, km/h),
        // then the default of the location and subtype (Lanelet2's Germany rules; the agreement test compares).
        const std::string tag_value = tagOr(tags, "speed_limit");
        const std::optional<double> tag_limit = parseSpeed(tag_value);
        if (!tag_value.empty() && !tag_limit) {
          issue(LoadIssue::Severity::Warning, "lanelet", id,
                "speed_limit '" + tag_value + "' is not a speed; the next source is used");
        }
        if (regelem_limit) {
          lane.speed_limit_mps = regelem_limit->second;
          lane.speed_limit_source = "regulatory_element " + std::to_string(regelem_limit->first);
        } else if (tag_limit) {
          lane.speed_limit_mps = *tag_limit;
          lane.speed_limit_source = "lanelet tag speed_limit";
        } else {
          const std::string loc = tagOr(tags, "location", "urban");
          const bool urban = loc != "nonurban";
          double kmh = urban ? 50.0 : 100.0;
          if (subtype == LaneSubtype::Highway) kmh = 130.0;  // Lanelet2 Germany: advisory 130 km/h, urban or not
          if (subtype == LaneSubtype::PlayStreet) kmh = 7.0;
          lane.speed_limit_mps = kmh / 3.6;
          lane.speed_limit_source = "default for " + std::string(urban ? "urban " : "nonurban ") + sub;
        }
        lanes.push_back(std::move(lane));
        return true;
      };
      if (!build(id, left, right)) continue;
      // A two-way vehicle lanelet is also driven backwards: its second lane swaps and reverses the bounds.
      if (!one_way && vehicle) build(-id, inverted(right), inverted(left));
      if (!vehicle && vru_back != 0) build(-id, inverted(right), inverted(left));
    }
    return lanes;
  }

  LaneMapOptions opt_;
  LoadReport report_;
  std::unordered_map<int64_t, RawNode> nodes_;
  std::unordered_map<int64_t, RawWay> ways_;
  std::set<std::string> warned_;
  std::vector<int64_t> order_;  // node ids in file order
  std::size_t inverted_bounds_ = 0;
  std::unordered_map<int64_t, double> speed_limits_;                // speed_limit regulatory element -> [m/s]
  std::unordered_map<int64_t, RegulatoryRole::Kind> element_kind_;  // traffic_light / all_way_stop elements
  std::unordered_map<int64_t, std::vector<RegulatoryRole>> roles_;  // lanelet -> its roles in elements
  std::map<std::pair<int64_t, int64_t>, int64_t> bound_pairs_;      // (left way, right way) -> first lanelet
};

}  // namespace

LaneMap loadLaneMapFromString(const std::string& xml, const LaneMapOptions& options, const std::string& source) {
  if (options.progress) options.progress("parse", 0, xml.size());
  pugi::xml_document doc;
  const pugi::xml_parse_result res = doc.load_buffer(xml.data(), xml.size());
  if (!res) {
    throw MapLoadError(source + ": malformed XML at byte " + std::to_string(res.offset) + ": " + res.description());
  }
  return Loader(options, source).load(doc);
}

LaneMap loadLaneMap(const std::string& path, const LaneMapOptions& options) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) throw MapLoadError(path + ": cannot open the map file (missing or unreadable)");
  if (S_ISDIR(st.st_mode)) throw MapLoadError(path + ": is a directory, not a map file");
  const auto limit = static_cast<std::uintmax_t>(options.max_file_bytes);
  auto too_big = [&]() {
    return MapLoadError(path + ": larger than the map file size limit (max_file_bytes = " + std::to_string(limit) +
                        " bytes)");
  };
  if (S_ISREG(st.st_mode) && static_cast<std::uintmax_t>(st.st_size) > limit) throw too_big();
  std::ifstream in(path, std::ios::binary);
  if (!in) throw MapLoadError(path + ": cannot open the map file (missing or unreadable)");
  // Read in chunks up to the limit: a device or pipe (/dev/zero) must not be read forever.
  std::string data;
  std::vector<char> buf(1 << 20);
  while (in) {
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    data.append(buf.data(), static_cast<std::size_t>(in.gcount()));
    if (data.size() > limit) throw too_big();
    if (options.progress) options.progress("read", data.size(), S_ISREG(st.st_mode) ? st.st_size : 0);
  }
  if (in.bad()) throw MapLoadError(path + ": read error");
  return loadLaneMapFromString(data, options, path);
}

}  // namespace core
}  // namespace interaction_lane_grid
