// Lanelet2 OSM loading: nodes -> projected points, ways -> bounds, lanelet relations -> lanes. Every problem is
// named by element and id in the load report; only a file that yields no usable coordinates is fatal.

#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <unordered_map>

#include <GeographicLib/LocalCartesian.hpp>
#include <pugixml.hpp>

#include "interaction_lane_grid/core/errors.hpp"
#include "interaction_lane_grid/core/geos.hpp"
#include "interaction_lane_grid/core/lane_map.hpp"

namespace interaction_lane_grid {
namespace core {
namespace {

struct RawNode {
  double lat = 0.0, lon = 0.0;
  bool has_latlon = false;
  double local_x = 0.0, local_y = 0.0;
  bool has_local = false;
  double ele = 0.0;
  Point2 xy{0.0, 0.0};
  bool usable = false;
};

struct RawWay {
  std::vector<int64_t> nodes;
  std::map<std::string, std::string> tags;
  std::string problem;  // non-empty: the way cannot be used, and why
};

bool parseDouble(const char* s, double* out) {
  if (s == nullptr || *s == '\0') return false;
  char* end = nullptr;
  const double v = std::strtod(s, &end);
  if (end == s || !std::isfinite(v)) return false;
  *out = v;
  return true;
}

bool parseId(const char* s, int64_t* out) {
  if (s == nullptr || *s == '\0') return false;
  char* end = nullptr;
  const long long v = std::strtoll(s, &end, 10);
  if (end == s || *end != '\0') return false;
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

// "50", "50 km/h", "50kmh", "30 mph" -> m/s.
std::optional<double> parseSpeed(const std::string& v) {
  double x = 0.0;
  if (!parseDouble(v.c_str(), &x) || x <= 0.0) return std::nullopt;
  const bool mph = v.find("mph") != std::string::npos;
  const bool mps = v.find("m/s") != std::string::npos || v.find("mps") != std::string::npos;
  return mps ? x : x * (mph ? 0.44704 : 1.0 / 3.6);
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
                                                       {"", LaneSubtype::Road}};
  auto it = kMap.find(s);
  return it == kMap.end() ? LaneSubtype::Other : it->second;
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
    report_.lanelets_loaded = report_.lanelets_total - report_.lanelets_skipped.size();
    return LaneMap(std::move(lanes), std::move(report_), opt_.graph);
  }

 private:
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
      r.has_latlon = parseDouble(n.attribute("lat").value(), &r.lat) &&
                     parseDouble(n.attribute("lon").value(), &r.lon) && !(r.lat == 0.0 && r.lon == 0.0) &&
                     std::abs(r.lat) <= 90.0 && std::abs(r.lon) <= 180.0;
      const auto tags = tagsOf(n);
      r.has_local = parseDouble(tagOr(tags, "local_x").c_str(), &r.local_x) &&
                    parseDouble(tagOr(tags, "local_y").c_str(), &r.local_y);
      if (!parseDouble(tagOr(tags, "ele").c_str(), &r.ele)) parseDouble(tagOr(tags, "local_z").c_str(), &r.ele);
      if (!nodes_.emplace(id, r).second) {
        issue(LoadIssue::Severity::Error, "node", id, "duplicate node id; the first definition is kept");
        continue;
      }
      if (!have_first_ && r.has_latlon) {
        first_node_ = id;
        have_first_ = true;
      }
    }
  }

  void project(const pugi::xml_node& osm) {
    std::size_t latlon = 0, local = 0;
    for (const auto& kv : nodes_) {
      latlon += kv.second.has_latlon ? 1 : 0;
      local += kv.second.has_local ? 1 : 0;
    }
    if (nodes_.empty()) throw MapLoadError(report_.source + ": the map has no nodes, so no coordinates at all");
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
      const pugi::xml_node geo = osm.child("geoReference");
      GeoOrigin o;
      if (opt_.origin) {
        o = *opt_.origin;
        report_.origin_source = "parameter";
      } else if (geo && parseDouble(geo.attribute("lat").value(), &o.lat) &&
                 parseDouble(geo.attribute("lon").value(), &o.lon)) {
        report_.origin_source = "map geoReference";
      } else {
        const RawNode& f = nodes_.at(first_node_);
        o.lat = std::round(f.lat * 100.0) / 100.0;
        o.lon = std::round(f.lon * 100.0) / 100.0;
        report_.origin_source = "first node (rounded to 0.01 deg)";
      }
      report_.origin = o;
      GeographicLib::LocalCartesian proj(o.lat, o.lon, 0.0);
      for (auto& kv : nodes_) {
        RawNode& r = kv.second;
        if (!r.has_latlon) continue;
        double x = 0.0, y = 0.0, z = 0.0;
        proj.Forward(r.lat, r.lon, 0.0, x, y, z);
        r.xy = Point2(x, y);
        r.usable = true;
      }
    } else {
      report_.origin_source = "none (local_x/local_y)";
      for (auto& kv : nodes_) {
        if (!kv.second.has_local) continue;
        kv.second.xy = Point2(kv.second.local_x, kv.second.local_y);
        kv.second.usable = true;
      }
    }
    const std::size_t unusable = mode == Projection::LatLon ? nodes_.size() - latlon : nodes_.size() - local;
    if (unusable > 0) {
      issue(LoadIssue::Severity::Warning, "map", 0,
            std::to_string(unusable) + " node(s) lack " + (mode == Projection::LatLon ? "lat/lon" : "local_x/local_y") +
                "; elements using them are skipped");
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
          r.problem = "references node " + std::to_string(ref) + " which has no usable coordinates";
          break;
        }
        // Drop consecutive duplicates (same node or same position), which carry no geometry.
        if (!r.nodes.empty() &&
            (r.nodes.back() == ref || (nodes_.at(r.nodes.back()).xy - it->second.xy).norm() < 1e-6)) {
          continue;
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

  std::vector<Lane> readLanelets(const pugi::xml_node& osm) {
    static const std::set<std::string> kKnownRegelems{"traffic_light", "traffic_sign", "right_of_way", "all_way_stop",
                                                      "speed_limit"};
    static const std::set<std::string> kQuietRelations{"multipolygon", "area", "regulatory_element", "lanelet"};
    std::vector<Lane> lanes;
    std::set<int64_t> seen;
    geos::Context ctx;
    for (const pugi::xml_node& rel : osm.children("relation")) {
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
      for (const pugi::xml_node& m : rel.children("member")) {
        const std::string role = m.attribute("role").as_string();
        int64_t ref = 0;
        if (std::string(m.attribute("type").as_string()) != "way" || !parseId(m.attribute("ref").value(), &ref))
          continue;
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
      const double same =
          (left.line.front() - right.line.front()).norm() + (left.line.back() - right.line.back()).norm();
      const double cross =
          (left.line.front() - right.line.back()).norm() + (left.line.back() - right.line.front()).norm();
      // Lanelet2 requires both bounds to follow the driving direction (the left bound's); like its loader, use the
      // right way inverted when it is stored the other way round (common in JOSM-drawn maps, not an error).
      if (cross < same) right = inverted(right);
      const std::string sub = tagOr(tags, "subtype", "road");
      const LaneSubtype subtype = subtypeOf(sub);
      if (subtype == LaneSubtype::Other) {
        warnOnce("subtype:" + sub, "lanelet", id,
                 "lanelet subtype '" + sub + "' is unknown; kept as a non-vehicle lane");
      }
      const std::string pv = tagOr(tags, "participant:vehicle");
      bool vehicle = subtype == LaneSubtype::Road || subtype == LaneSubtype::Highway ||
                     subtype == LaneSubtype::PlayStreet || subtype == LaneSubtype::Exit;
      if (!pv.empty()) vehicle = pv == "yes" || pv == "true";
      const std::string ow = tagOr(tags, "one_way");
      const bool one_way = !(ow == "no" || ow == "false");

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
        lane.location = tagOr(tags, "location");
        lane.vehicle = vehicle;
        lane.one_way = one_way;
        lane.speed_limit_mps = parseSpeed(tagOr(tags, "speed_limit"));
        lanes.push_back(std::move(lane));
        return true;
      };
      if (!build(id, left, right)) continue;
      // A two-way vehicle lanelet is also driven backwards: its second lane swaps and reverses the bounds.
      if (!one_way && vehicle) build(-id, inverted(right), inverted(left));
    }
    return lanes;
  }

  LaneMapOptions opt_;
  LoadReport report_;
  std::unordered_map<int64_t, RawNode> nodes_;
  std::unordered_map<int64_t, RawWay> ways_;
  std::set<std::string> warned_;
  int64_t first_node_ = 0;  // first node with lat/lon (valid whenever any node has them)
  bool have_first_ = false;
};

}  // namespace

LaneMap loadLaneMapFromString(const std::string& xml, const LaneMapOptions& options, const std::string& source) {
  pugi::xml_document doc;
  const pugi::xml_parse_result res = doc.load_buffer(xml.data(), xml.size());
  if (!res) {
    throw MapLoadError(source + ": malformed XML at byte " + std::to_string(res.offset) + ": " + res.description());
  }
  return Loader(options, source).load(doc);
}

LaneMap loadLaneMap(const std::string& path, const LaneMapOptions& options) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw MapLoadError(path + ": cannot open the map file (missing or unreadable)");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw MapLoadError(path + ": read error");
  return loadLaneMapFromString(ss.str(), options, path);
}

}  // namespace core
}  // namespace interaction_lane_grid
