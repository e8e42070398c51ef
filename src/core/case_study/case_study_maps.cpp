#include "interaction_lane_grid/core/case_study/case_study_maps.hpp"

#include <Eigen/Core>
#include <GeographicLib/LocalCartesian.hpp>
#include <pugixml.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <locale>
#include <map>
#include <sstream>
#include <utility>

#include "interaction_lane_grid/core/common/errors.hpp"

namespace interaction_lane_grid {
namespace core {
namespace {

using Point = Eigen::Vector2d;
using Polyline = std::vector<Point>;

constexpr double kPi = 3.14159265358979323846;
constexpr double kHalfPi = kPi / 2.0;
/// Maximum spacing of samples on curves (metres); finer than the 1 m the downstream discretisation assumes.
constexpr double kCurveStep = 0.5;
/// Spacing of samples on straight bounds (metres).
constexpr double kStraightStep = 10.0;
constexpr int kRoadSpeedKmh = 50;
constexpr int kSlowSpeedKmh = 30;

Point direction(double yaw) { return Point(std::cos(yaw), std::sin(yaw)); }

double cross(const Point& a, const Point& b) { return a.x() * b.y() - a.y() * b.x(); }

/// Straight segment from a to b, one point every kStraightStep at most.
Polyline straight(const Point& a, const Point& b) {
  const int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / kStraightStep - 1e-9)));
  Polyline out;
  out.reserve(n + 1);
  for (int i = 0; i <= n; ++i) {
    out.push_back(a + (b - a) * (static_cast<double>(i) / n));
  }
  return out;
}

/// Circular arc around the origin of the given radius from angle a0 to a1 (radians, counter-clockwise if a1 > a0).
Polyline arc(double radius, double a0, double a1) {
  const int n = std::max(2, static_cast<int>(std::ceil(radius * std::abs(a1 - a0) / kCurveStep)));
  Polyline out;
  out.reserve(n + 1);
  for (int i = 0; i <= n; ++i) {
    out.push_back(radius * direction(a0 + (a1 - a0) * (static_cast<double>(i) / n)));
  }
  return out;
}

/// Cubic Bezier from p0 (heading yaw0) to p3 (heading yaw3), resampled at near-constant arc length <= kCurveStep.
///
/// For a turn the control lengths are those of the circular-arc approximation applied to each leg of the corner
/// formed by the two heading rays, so unequal legs give a smooth quarter-ellipse; parallel headings give an S-curve.
Polyline transition(const Point& p0, double yaw0, const Point& p3, double yaw3) {
  const Point h0 = direction(yaw0);
  const Point h3 = direction(yaw3);
  const Point d = p3 - p0;
  const double c = cross(h0, h3);
  double l0 = d.norm() / 3.0;
  double l3 = l0;
  if (std::abs(c) < 1e-9) {
    const double along = d.dot(h0);
    if (along > 0.0) l0 = l3 = along / 3.0;
  } else {
    const double leg0 = cross(d, h3) / c;  // distance from p0 to the corner along h0
    const double leg3 = cross(h0, d) / c;  // distance from the corner to p3 along h3
    if (leg0 > 0.0 && leg3 > 0.0) {
      const double turn = std::abs(std::atan2(c, h0.dot(h3)));
      const double k = 4.0 / 3.0 * std::tan(turn / 4.0) / std::tan(turn / 2.0);
      l0 = k * leg0;
      l3 = k * leg3;
    }
  }
  const Point p1 = p0 + l0 * h0;
  const Point p2 = p3 - l3 * h3;
  const auto eval = [&](double t) {
    const double u = 1.0 - t;
    return Point(u * u * u * p0 + 3.0 * u * u * t * p1 + 3.0 * u * t * t * p2 + t * t * t * p3);
  };

  // Arc-length table on a dense parameter grid, then invert it to place samples evenly along the curve.
  constexpr int kDense = 1024;
  std::vector<double> length(kDense + 1, 0.0);
  Point previous = p0;
  for (int i = 1; i <= kDense; ++i) {
    const Point current = eval(static_cast<double>(i) / kDense);
    length[i] = length[i - 1] + (current - previous).norm();
    previous = current;
  }
  const double total = length.back();
  const int n = std::max(2, static_cast<int>(std::ceil(total / kCurveStep)));
  Polyline out;
  out.reserve(n + 1);
  out.push_back(p0);
  for (int i = 1; i < n; ++i) {
    const double target = total * i / n;
    const auto it = std::lower_bound(length.begin(), length.end(), target);
    const int j = std::max(1, static_cast<int>(it - length.begin()));
    const double span = length[j] - length[j - 1];
    const double frac = span > 0.0 ? (target - length[j - 1]) / span : 0.0;
    out.push_back(eval((j - 1 + frac) / kDense));
  }
  out.push_back(p3);
  return out;
}

enum class LineKind { Virtual, Dashed, Solid, Curb, CurbLow, PedestrianMarking };

/// Collects nodes, ways and lanelets; nodes are snapped to the millimetre and merged so that bounds meeting at a
/// point share one node, which is how Lanelet2 detects successors.
class MapBuilder {
 public:
  /// Adds a bound line string and returns its way id.
  int64_t line(const Polyline& points, LineKind kind) {
    Way way{kCaseStudyFirstWayId + static_cast<int64_t>(ways_.size()), {}, kind};
    for (const Point& p : points) {
      const int64_t node = nodeAt(p);
      if (way.nodes.empty() || way.nodes.back() != node) way.nodes.push_back(node);
    }
    if (way.nodes.size() < 2) throw Error("case study map: degenerate line string " + std::to_string(way.id));
    ways_.push_back(std::move(way));
    return ways_.back().id;
  }

  /// Adds a lanelet from existing way ids (both running in the driving direction). A subtype other than road
  /// (crosswalk, walkway, bicycle_lane) writes no one_way and no speed_limit tag: Lanelet2's rules decide (a
  /// crosswalk or walkway is walked both ways, a cycle lane is one way).
  void lanelet(int64_t id, int64_t left_way, int64_t right_way, int speed_kmh, const std::string& subtype = "road") {
    for (const Lanelet& existing : lanelets_) {
      if (existing.id == id) throw Error("case study map: duplicate lanelet id " + std::to_string(id));
    }
    lanelets_.push_back(Lanelet{id, left_way, right_way, speed_kmh, subtype});
  }

  /// Adds a Lanelet2 area (multipolygon relation) with one closed outer way.
  void area(int64_t id, int64_t outer_way, const std::string& subtype) { areas_.push_back({id, outer_way, subtype}); }

  /// Adds a lanelet together with two new bound ways.
  void lanelet(int64_t id, const Polyline& left, LineKind left_kind, const Polyline& right, LineKind right_kind,
               int speed_kmh, const std::string& subtype = "road") {
    const int64_t left_way = line(left, left_kind);
    const int64_t right_way = line(right, right_kind);
    lanelet(id, left_way, right_way, speed_kmh, subtype);
  }

  std::string toXml() const {
    const GeographicLib::LocalCartesian projection(kCaseStudyOriginLat, kCaseStudyOriginLon, 0.0);
    pugi::xml_document doc;
    pugi::xml_node declaration = doc.append_child(pugi::node_declaration);
    declaration.append_attribute("version") = "1.0";
    declaration.append_attribute("encoding") = "UTF-8";
    pugi::xml_node osm = doc.append_child("osm");
    osm.append_attribute("version") = "0.6";
    osm.append_attribute("generator") = "interaction_lane_grid";
    pugi::xml_node geo = osm.append_child("geoReference");
    geo.append_attribute("lat") = formatGeneral(kCaseStudyOriginLat).c_str();
    geo.append_attribute("lon") = formatGeneral(kCaseStudyOriginLon).c_str();

    for (const Node& node : nodes_) {
      double lat = 0.0;
      double lon = 0.0;
      double height = 0.0;
      projection.Reverse(node.x_mm / 1000.0, node.y_mm / 1000.0, 0.0, lat, lon, height);
      pugi::xml_node xml = osm.append_child("node");
      xml.append_attribute("id") = std::to_string(node.id).c_str();
      xml.append_attribute("lat") = formatFixed(lat, 11).c_str();
      xml.append_attribute("lon") = formatFixed(lon, 11).c_str();
      addTag(xml, "ele", "0.0");
      addTag(xml, "local_x", formatMillimetres(node.x_mm));
      addTag(xml, "local_y", formatMillimetres(node.y_mm));
    }
    for (const Way& way : ways_) {
      pugi::xml_node xml = osm.append_child("way");
      xml.append_attribute("id") = std::to_string(way.id).c_str();
      for (const int64_t node : way.nodes) {
        xml.append_child("nd").append_attribute("ref") = std::to_string(node).c_str();
      }
      switch (way.kind) {
        case LineKind::Virtual:
          addTag(xml, "type", "virtual");
          break;
        case LineKind::Dashed:
          addTag(xml, "type", "line_thin");
          addTag(xml, "subtype", "dashed");
          break;
        case LineKind::Solid:
          addTag(xml, "type", "line_thin");
          addTag(xml, "subtype", "solid");
          break;
        case LineKind::Curb:
          addTag(xml, "type", "curbstone");
          addTag(xml, "subtype", "high");
          break;
        case LineKind::CurbLow:
          addTag(xml, "type", "curbstone");
          addTag(xml, "subtype", "low");
          break;
        case LineKind::PedestrianMarking:
          addTag(xml, "type", "pedestrian_marking");
          break;
      }
    }
    for (const Lanelet& lanelet : lanelets_) {
      pugi::xml_node xml = osm.append_child("relation");
      xml.append_attribute("id") = std::to_string(lanelet.id).c_str();
      addMember(xml, lanelet.left_way, "left");
      addMember(xml, lanelet.right_way, "right");
      addTag(xml, "type", "lanelet");
      addTag(xml, "subtype", lanelet.subtype);
      addTag(xml, "location", "urban");
      if (lanelet.subtype == "road") {
        addTag(xml, "one_way", "yes");
        addTag(xml, "speed_limit", std::to_string(lanelet.speed_kmh));
      }
    }
    for (const Area& area : areas_) {
      pugi::xml_node xml = osm.append_child("relation");
      xml.append_attribute("id") = std::to_string(area.id).c_str();
      addMember(xml, area.outer_way, "outer");
      addTag(xml, "type", "multipolygon");
      addTag(xml, "subtype", area.subtype);
      addTag(xml, "location", "urban");
    }

    std::ostringstream out;
    doc.save(out, "  ", pugi::format_default, pugi::encoding_utf8);
    return out.str();
  }

 private:
  struct Node {
    int64_t id;
    int64_t x_mm;
    int64_t y_mm;
  };
  struct Way {
    int64_t id;
    std::vector<int64_t> nodes;
    LineKind kind;
  };
  struct Lanelet {
    int64_t id;
    int64_t left_way;
    int64_t right_way;
    int speed_kmh;
    std::string subtype;
  };
  struct Area {
    int64_t id;
    int64_t outer_way;
    std::string subtype;
  };

  int64_t nodeAt(const Point& p) {
    // Snapping to the printed resolution makes local_x/local_y and lat/lon describe exactly the same point.
    const std::pair<int64_t, int64_t> key(std::llround(p.x() * 1000.0), std::llround(p.y() * 1000.0));
    const auto found = index_.find(key);
    if (found != index_.end()) return found->second;
    const int64_t id = kCaseStudyFirstNodeId + static_cast<int64_t>(nodes_.size());
    if (id >= kCaseStudyFirstWayId) throw Error("case study map: node ids overflow into the way id range");
    nodes_.push_back(Node{id, key.first, key.second});
    index_.emplace(key, id);
    return id;
  }

  static void addTag(pugi::xml_node parent, const char* key, const std::string& value) {
    pugi::xml_node tag = parent.append_child("tag");
    tag.append_attribute("k") = key;
    tag.append_attribute("v") = value.c_str();
  }

  static void addMember(pugi::xml_node relation, int64_t way, const char* role) {
    pugi::xml_node member = relation.append_child("member");
    member.append_attribute("type") = "way";
    member.append_attribute("ref") = std::to_string(way).c_str();
    member.append_attribute("role") = role;
  }

  static std::string formatFixed(double value, int decimals) {
    std::ostringstream out;
    out.imbue(std::locale::classic());  // never a decimal comma, whatever the process locale
    out << std::fixed << std::setprecision(decimals) << value;
    return out.str();
  }

  static std::string formatGeneral(double value) {
    std::ostringstream out;
    out.imbue(std::locale::classic());
    out << std::setprecision(12) << value;
    return out.str();
  }

  /// Exact decimal rendering of an integer number of millimetres, without a "-0.000".
  static std::string formatMillimetres(int64_t mm) {
    const int64_t magnitude = mm < 0 ? -mm : mm;
    std::ostringstream out;
    if (mm < 0) out << '-';
    out << magnitude / 1000 << '.' << std::setw(3) << std::setfill('0') << magnitude % 1000;
    return out.str();
  }

  std::vector<Node> nodes_;
  std::map<std::pair<int64_t, int64_t>, int64_t> index_;
  std::vector<Way> ways_;
  std::vector<Lanelet> lanelets_;
  std::vector<Area> areas_;
};

std::string buildTIntersection() {
  namespace ids = case_study::t_intersection;
  const double w = kCaseStudyLaneWidth;
  const double half = w / 2.0;
  const double road_end = 150.0;   // main road spans x in [-150, 150]
  const double junction = 12.0;    // junction segments span x in [-12, 12]
  const double stem_edge = -10.0;  // stem lanes end on y = -10
  const double stem_end = -120.0;
  const double split = -40.0;   // approach ends, right-turn lane and left-turn taper begin
  const double pocket = -25.0;  // taper done, the two turn lanes run side by side
  const double north = kHalfPi;
  const double south = -kHalfPi;
  const double east = 0.0;
  const double west = kPi;
  MapBuilder b;

  // Main road. Opposite directions get separate centre-line ways (same nodes, reversed) so that both bounds of every
  // lanelet run in its driving direction.
  b.lanelet(ids::kEastboundWest, straight({-road_end, 0}, {-junction, 0}), LineKind::Solid,
            straight({-road_end, -w}, {-junction, -w}), LineKind::Curb, kRoadSpeedKmh);
  b.lanelet(ids::kEastboundJunction, straight({-junction, 0}, {junction, 0}), LineKind::Virtual,
            straight({-junction, -w}, {junction, -w}), LineKind::Virtual, kRoadSpeedKmh);  // the stem opens here
  b.lanelet(ids::kEastboundEast, straight({junction, 0}, {road_end, 0}), LineKind::Solid,
            straight({junction, -w}, {road_end, -w}), LineKind::Curb, kRoadSpeedKmh);
  b.lanelet(ids::kWestboundEast, straight({road_end, 0}, {junction, 0}), LineKind::Solid,
            straight({road_end, w}, {junction, w}), LineKind::Curb, kRoadSpeedKmh);
  b.lanelet(ids::kWestboundJunction, straight({junction, 0}, {-junction, 0}), LineKind::Virtual,
            straight({junction, w}, {-junction, w}), LineKind::Curb, kRoadSpeedKmh);
  b.lanelet(ids::kWestboundWest, straight({-junction, 0}, {-road_end, 0}), LineKind::Solid,
            straight({-junction, w}, {-road_end, w}), LineKind::Curb, kRoadSpeedKmh);

  // Stem, northbound: one approach lane that splits into a right-turn lane (straight on) and a left-turn lane that
  // opens from the same edge and shifts one lane width west (the hatched median south of y = -40 becomes the pocket).
  b.lanelet(ids::kApproach, straight({half, stem_end}, {half, split}), LineKind::Solid,
            straight({half + w, stem_end}, {half + w, split}), LineKind::Curb, kRoadSpeedKmh);
  b.lanelet(ids::kRightTurnLaneEntry, straight({half, split}, {half, pocket}), LineKind::Virtual,
            straight({half + w, split}, {half + w, pocket}), LineKind::Curb, kRoadSpeedKmh);
  b.lanelet(ids::kLeftTurnTaper, transition({half, split}, north, {-half, pocket}, north), LineKind::Solid,
            transition({half + w, split}, north, {half, pocket}, north), LineKind::Virtual, kRoadSpeedKmh);
  const int64_t turn_lanes_separator = b.line(straight({half, pocket}, {half, stem_edge}), LineKind::Solid);
  b.lanelet(ids::kRightTurnLane, turn_lanes_separator,
            b.line(straight({half + w, pocket}, {half + w, stem_edge}), LineKind::Curb), kRoadSpeedKmh);
  b.lanelet(ids::kLeftTurnLane, b.line(straight({-half, pocket}, {-half, stem_edge}), LineKind::Solid),
            turn_lanes_separator, kRoadSpeedKmh);
  // Stem, southbound exit.
  b.lanelet(ids::kStemExit, straight({-half, stem_edge}, {-half, stem_end}), LineKind::Solid,
            straight({-half - w, stem_edge}, {-half - w, stem_end}), LineKind::Curb, kRoadSpeedKmh);

  // Junction connectors; the kerb corners join the stem kerbs (x = +-5.25) to the main road kerb (y = -3.5).
  b.lanelet(ids::kRightTurnConnector, transition({half, stem_edge}, north, {junction, 0}, east), LineKind::Virtual,
            transition({half + w, stem_edge}, north, {junction, -w}, east), LineKind::Curb, kSlowSpeedKmh);
  b.lanelet(ids::kLeftTurnConnector, transition({-half, stem_edge}, north, {-junction, 0}, west), LineKind::Virtual,
            transition({half, stem_edge}, north, {-junction, w}, west), LineKind::Virtual, kSlowSpeedKmh);
  b.lanelet(ids::kEastboundToStem, transition({-junction, 0}, east, {-half, stem_edge}, south), LineKind::Virtual,
            transition({-junction, -w}, east, {-half - w, stem_edge}, south), LineKind::Curb, kSlowSpeedKmh);
  b.lanelet(ids::kWestboundToStem, transition({junction, 0}, west, {-half, stem_edge}, south), LineKind::Virtual,
            transition({junction, w}, west, {-half - w, stem_edge}, south), LineKind::Virtual, kSlowSpeedKmh);
  return b.toXml();
}

std::string buildOvertaking() {
  namespace ids = case_study::overtaking;
  const double half = kCaseStudyLaneWidth / 2.0;
  const double outer = half + kCaseStudyLaneWidth;
  MapBuilder b;
  for (int i = 0; i < ids::kSegmentCount; ++i) {
    const double x0 = ids::kStartX + ids::kSegmentLength * i;
    const double x1 = x0 + ids::kSegmentLength;
    const int64_t right_kerb = b.line(straight({x0, -outer}, {x1, -outer}), LineKind::Curb);
    const int64_t right_dashes = b.line(straight({x0, -half}, {x1, -half}), LineKind::Dashed);
    const int64_t left_dashes = b.line(straight({x0, half}, {x1, half}), LineKind::Dashed);
    const int64_t left_kerb = b.line(straight({x0, outer}, {x1, outer}), LineKind::Curb);
    b.lanelet(ids::kRightLane[i], right_dashes, right_kerb, kRoadSpeedKmh);
    b.lanelet(ids::kMiddleLane[i], left_dashes, right_dashes, kRoadSpeedKmh);
    b.lanelet(ids::kLeftLane[i], left_kerb, left_dashes, kRoadSpeedKmh);
  }
  return b.toXml();
}

/// Angle of ring split k (radians), k in [0, 8]: arm i is spanned by [angle(2i), angle(2i+1)].
double ringSplitAngle(int k) {
  const int arm = k / 2;
  return arm * kHalfPi + (k % 2 == 0 ? -1.0 : 1.0) * case_study::roundabout::kSplitHalfAngle;
}

std::string buildRoundabout() {
  namespace ids = case_study::roundabout;
  const double w = kCaseStudyLaneWidth;
  MapBuilder b;

  // Ring, counter-clockwise: left is the centre. Where an arm opens (even segments) the outer kerb is virtual.
  for (int k = 0; k < ids::kRingSegmentCount; ++k) {
    const double a0 = ringSplitAngle(k);
    const double a1 = ringSplitAngle(k + 1);
    const int64_t dashes = b.line(arc(ids::kMiddleRadius, a0, a1), LineKind::Dashed);
    const int64_t outer = b.line(arc(ids::kOuterRadius, a0, a1), k % 2 == 0 ? LineKind::Virtual : LineKind::Curb);
    const int64_t island = b.line(arc(ids::kInnerRadius, a0, a1), LineKind::Curb);
    b.lanelet(ids::kOuterRing[k], dashes, outer, kSlowSpeedKmh);
    b.lanelet(ids::kInnerRing[k], island, dashes, kSlowSpeedKmh);
  }

  for (int i = 0; i < ids::kArmCount; ++i) {
    const double phi = i * kHalfPi;
    const Point u = direction(phi);            // outwards along the arm
    const Point n = direction(phi + kHalfPi);  // right of the inbound direction
    const auto at = [&](double r, double s) { return Point(r * u + s * n); };
    const double r0 = ids::kArmStartRadius;
    const double r1 = r0 + ids::kArmLength;
    b.lanelet(ids::kArmEntry[i], straight(at(r1, 0), at(r0, 0)), LineKind::Solid, straight(at(r1, w), at(r0, w)),
              LineKind::Curb, kRoadSpeedKmh);
    b.lanelet(ids::kArmExit[i], straight(at(r0, 0), at(r1, 0)), LineKind::Solid, straight(at(r0, -w), at(r1, -w)),
              LineKind::Curb, kRoadSpeedKmh);

    const double in = ringSplitAngle(2 * i + 1);
    b.lanelet(ids::kEntryConnector[i],
              transition(at(r0, 0), phi + kPi, ids::kMiddleRadius * direction(in), in + kHalfPi), LineKind::Virtual,
              transition(at(r0, w), phi + kPi, ids::kOuterRadius * direction(in), in + kHalfPi), LineKind::Curb,
              kSlowSpeedKmh);
    const double out = ringSplitAngle(2 * i);
    b.lanelet(ids::kExitConnector[i], transition(ids::kMiddleRadius * direction(out), out + kHalfPi, at(r0, 0), phi),
              LineKind::Virtual, transition(ids::kOuterRadius * direction(out), out + kHalfPi, at(r0, -w), phi),
              LineKind::Curb, kSlowSpeedKmh);
  }
  return b.toXml();
}

std::string buildUrbanCrossing() {
  namespace ids = case_study::urban_crossing;
  const double w = kCaseStudyLaneWidth;
  const double west = -100.0, east = 150.0;
  const double cross_x0 = 0.0, cross_x1 = 4.0;      // crosswalk
  const double split = 20.0;                        // lanelets split east of the crosswalk
  const double junction0 = 36.0, junction1 = 51.0;  // the side street's mouth
  const double side_w = 40.0, side_c = 43.5, side_e = 47.0, side_edge = -12.0, side_end = -80.0;
  const double cycle = -5.0;  // the cycle lane's outer (south) edge; inner edge y = -w
  const double cross_south = cycle, cross_north = w + 2.0;
  const double north = kHalfPi, south = -kHalfPi, eastward = 0.0;
  MapBuilder b;

  // Street. Eastbound right bounds are shared with the cycle lane's left bounds (the painted line between them);
  // the side street opens the kerb between junction0 and junction1.
  const int64_t edge_w = b.line(straight({west, -w}, {split, -w}), LineKind::Solid);
  const int64_t edge_m = b.line(straight({split, -w}, {junction0, -w}), LineKind::Solid);
  const int64_t edge_j = b.line(straight({junction0, -w}, {junction1, -w}), LineKind::Dashed);
  const int64_t edge_e = b.line(straight({junction1, -w}, {east, -w}), LineKind::Solid);
  b.lanelet(ids::kEastboundWest, b.line(straight({west, 0}, {split, 0}), LineKind::Solid), edge_w, kSlowSpeedKmh);
  b.lanelet(ids::kEastboundBeforeJunction, b.line(straight({split, 0}, {junction0, 0}), LineKind::Solid), edge_m,
            kSlowSpeedKmh);
  b.lanelet(ids::kEastboundJunction, b.line(straight({junction0, 0}, {junction1, 0}), LineKind::Dashed), edge_j,
            kSlowSpeedKmh);
  b.lanelet(ids::kEastboundEast, b.line(straight({junction1, 0}, {east, 0}), LineKind::Solid), edge_e, kSlowSpeedKmh);
  b.lanelet(ids::kWestboundEast, straight({east, 0}, {junction1, 0}), LineKind::Solid,
            straight({east, w}, {junction1, w}), LineKind::Curb, kSlowSpeedKmh);
  b.lanelet(ids::kWestboundJunction, straight({junction1, 0}, {junction0, 0}), LineKind::Dashed,
            straight({junction1, w}, {junction0, w}), LineKind::Curb, kSlowSpeedKmh);
  b.lanelet(ids::kWestboundBeforeCrossing, straight({junction0, 0}, {split, 0}), LineKind::Solid,
            straight({junction0, w}, {split, w}), LineKind::Curb, kSlowSpeedKmh);
  b.lanelet(ids::kWestboundWest, straight({split, 0}, {west, 0}), LineKind::Solid, straight({split, w}, {west, w}),
            LineKind::Curb, kSlowSpeedKmh);

  // Side street (southbound lane on its west half) and the two right turns, both across the cycle lane.
  b.lanelet(ids::kSideStreetSouthbound, straight({side_c, side_edge}, {side_c, side_end}), LineKind::Solid,
            straight({side_w, side_edge}, {side_w, side_end}), LineKind::Curb, kSlowSpeedKmh);
  b.lanelet(ids::kSideStreetNorthbound, straight({side_c, side_end}, {side_c, side_edge}), LineKind::Solid,
            straight({side_e, side_end}, {side_e, side_edge}), LineKind::Curb, kSlowSpeedKmh);
  b.lanelet(ids::kRightTurn, transition({junction0, 0}, eastward, {side_c, side_edge}, south), LineKind::Virtual,
            transition({junction0, -w}, eastward, {side_w, side_edge}, south), LineKind::Curb, kSlowSpeedKmh);
  b.lanelet(ids::kSideStreetRightTurn, transition({side_c, side_edge}, north, {junction1, 0}, eastward),
            LineKind::Virtual, transition({side_e, side_edge}, north, {junction1, -w}, eastward), LineKind::Curb,
            kSlowSpeedKmh);

  // Cycle lane (one way, eastbound), its outer edge a low kerb, painted (dashed) across the side street.
  b.lanelet(ids::kCycleWest, edge_w, b.line(straight({west, cycle}, {split, cycle}), LineKind::CurbLow), kSlowSpeedKmh,
            "bicycle_lane");
  b.lanelet(ids::kCycleBeforeJunction, edge_m, b.line(straight({split, cycle}, {junction0, cycle}), LineKind::CurbLow),
            kSlowSpeedKmh, "bicycle_lane");
  b.lanelet(ids::kCycleJunction, edge_j, b.line(straight({junction0, cycle}, {junction1, cycle}), LineKind::Dashed),
            kSlowSpeedKmh, "bicycle_lane");
  b.lanelet(ids::kCycleEast, edge_e, b.line(straight({junction1, cycle}, {east, cycle}), LineKind::CurbLow),
            kSlowSpeedKmh, "bicycle_lane");

  // Crosswalk south -> north (left bound west), with a walkway ramp at each end sharing its end nodes.
  b.lanelet(ids::kWalkwaySouth, straight({cross_x0, cross_south - 4.0}, {cross_x0, cross_south}), LineKind::CurbLow,
            straight({cross_x1, cross_south - 4.0}, {cross_x1, cross_south}), LineKind::CurbLow, kSlowSpeedKmh,
            "walkway");
  b.lanelet(ids::kCrosswalk, straight({cross_x0, cross_south}, {cross_x0, cross_north}), LineKind::PedestrianMarking,
            straight({cross_x1, cross_south}, {cross_x1, cross_north}), LineKind::PedestrianMarking, kSlowSpeedKmh,
            "crosswalk");
  b.lanelet(ids::kWalkwayNorth, straight({cross_x0, cross_north}, {cross_x0, cross_north + 4.0}), LineKind::CurbLow,
            straight({cross_x1, cross_north}, {cross_x1, cross_north + 4.0}), LineKind::CurbLow, kSlowSpeedKmh,
            "walkway");

  // Parking lay-by south of the cycle lane, ending 2 m before the crosswalk's west edge.
  b.area(ids::kLayBy,
         b.line({{-22.0, cycle}, {-2.0, cycle}, {-2.0, cycle - 2.5}, {-22.0, cycle - 2.5}, {-22.0, cycle}},
                LineKind::CurbLow),
         "parking");
  return b.toXml();
}

}  // namespace

std::vector<CaseStudy> allCaseStudies() {
  return {CaseStudy::TIntersection, CaseStudy::Overtaking, CaseStudy::Roundabout, CaseStudy::UrbanCrossing};
}

std::string caseStudyName(CaseStudy which) {
  switch (which) {
    case CaseStudy::TIntersection:
      return "t_intersection";
    case CaseStudy::Overtaking:
      return "overtaking";
    case CaseStudy::Roundabout:
      return "roundabout";
    case CaseStudy::UrbanCrossing:
      return "urban_crossing";
  }
  throw InvalidArgument("unknown case study " + std::to_string(static_cast<int>(which)));
}

std::string caseStudyFileName(CaseStudy which) { return caseStudyName(which) + ".osm"; }

std::string caseStudyMapXml(CaseStudy which) {
  switch (which) {
    case CaseStudy::TIntersection:
      return buildTIntersection();
    case CaseStudy::Overtaking:
      return buildOvertaking();
    case CaseStudy::Roundabout:
      return buildRoundabout();
    case CaseStudy::UrbanCrossing:
      return buildUrbanCrossing();
  }
  throw InvalidArgument("unknown case study " + std::to_string(static_cast<int>(which)));
}

CaseStudyDemo caseStudyDemo(CaseStudy which) {
  switch (which) {
    case CaseStudy::TIntersection:
      // 12 m before the stop line on the right-turn lane; route: right turn, give way to the eastbound lane.
      return {3.5, -22.0, kHalfPi, case_study::t_intersection::kRightTurnLane,
              case_study::t_intersection::kEastboundEast};
    case CaseStudy::Overtaking:
      return {0.0, 0.0, 0.0, case_study::overtaking::kMiddleLane[1], case_study::overtaking::kMiddleLane.back()};
    case CaseStudy::Roundabout: {
      // South arm entry lane, 40 m before the outer ring kerb; goal straight across (north exit) via the ring.
      const double lateral = kCaseStudyLaneWidth / 2.0;
      return {lateral, -(case_study::roundabout::kOuterRadius + 40.0), kHalfPi, case_study::roundabout::kArmEntry[3],
              case_study::roundabout::kArmExit[1]};
    }
    case CaseStudy::UrbanCrossing:
      // 60 m before the crosswalk on the eastbound street; route: straight over the crosswalk, right turn across
      // the cycle lane into the side street.
      return {-60.0, -kCaseStudyLaneWidth / 2.0, 0.0, case_study::urban_crossing::kEastboundWest,
              case_study::urban_crossing::kSideStreetSouthbound};
  }
  throw InvalidArgument("unknown case study " + std::to_string(static_cast<int>(which)));
}

void writeCaseStudyMaps(const std::string& directory) {
  namespace fs = std::filesystem;
  if (directory.empty()) throw InvalidArgument("writeCaseStudyMaps: empty output directory");
  std::error_code ec;
  fs::create_directories(directory, ec);
  if (ec || !fs::is_directory(directory, ec)) {
    throw Error("cannot create map directory '" + directory + "'" + (ec ? ": " + ec.message() : std::string()));
  }
  for (const CaseStudy which : allCaseStudies()) {
    const fs::path path = fs::path(directory) / caseStudyFileName(which);
    // Write next to the target and rename, so a concurrent reader never sees a half-written map.
    const fs::path temporary = path.string() + ".tmp";
    const std::string xml = caseStudyMapXml(which);
    {
      std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
      if (!out) throw Error("cannot open '" + temporary.string() + "' for writing");
      out << xml;
      out.close();
      if (!out) throw Error("failed writing '" + temporary.string() + "'");
    }
    fs::rename(temporary, path, ec);
    if (ec) {
      const std::string reason = ec.message();
      fs::remove(temporary, ec);
      throw Error("cannot write '" + path.string() + "': " + reason);
    }
  }
}

}  // namespace core
}  // namespace interaction_lane_grid
