// Checks the generated case-study Lanelet2 maps by parsing the XML back, independently of the generator's internals.

#include "interaction_lane_grid/core/case_study/case_study_maps.hpp"

#include <gtest/gtest.h>
#include <unistd.h>
#include <GeographicLib/LocalCartesian.hpp>
#include <pugixml.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <queue>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "interaction_lane_grid/core/common/errors.hpp"

namespace interaction_lane_grid {
namespace core {
// Readable parameter values in gtest failure messages (found by ADL).
void PrintTo(CaseStudy which, std::ostream* out) { *out << caseStudyName(which); }
}  // namespace core
}  // namespace interaction_lane_grid

namespace core = interaction_lane_grid::core;
namespace cs = interaction_lane_grid::core::case_study;

namespace {

struct Pt {
  double x;
  double y;
};

Pt operator-(const Pt& a, const Pt& b) { return {a.x - b.x, a.y - b.y}; }
double cross(const Pt& a, const Pt& b) { return a.x * b.y - a.y * b.x; }
double dot(const Pt& a, const Pt& b) { return a.x * b.x + a.y * b.y; }
double dist(const Pt& a, const Pt& b) { return std::hypot(a.x - b.x, a.y - b.y); }

struct ParsedNode {
  Pt local;
  double lat;
  double lon;
};
using Tags = std::map<std::string, std::string>;
struct ParsedWay {
  std::vector<int64_t> nodes;
  Tags tags;
};
struct ParsedLanelet {
  int64_t left = 0;
  int64_t right = 0;
  int left_count = 0;
  int right_count = 0;
  Tags tags;
};

/// The map read back from XML; `problems` lists structural errors (dangling references, duplicate ids...).
struct ParsedMap {
  std::string first_child;
  double origin_lat = 0.0;
  double origin_lon = 0.0;
  std::map<int64_t, ParsedNode> nodes;
  std::map<int64_t, ParsedWay> ways;
  std::map<int64_t, ParsedLanelet> lanelets;
  std::map<int64_t, std::map<std::string, std::string>> areas;  ///< multipolygon relations: their tags
  std::vector<std::string> problems;

  std::vector<Pt> points(int64_t way) const {
    std::vector<Pt> out;
    for (const int64_t n : ways.at(way).nodes) out.push_back(nodes.at(n).local);
    return out;
  }
  std::vector<Pt> left(int64_t lanelet) const { return points(lanelets.at(lanelet).left); }
  std::vector<Pt> right(int64_t lanelet) const { return points(lanelets.at(lanelet).right); }
  /// Right bound forward then left bound backward: counter-clockwise when left really is on the left.
  std::vector<Pt> polygon(int64_t lanelet) const {
    std::vector<Pt> ring = right(lanelet);
    const std::vector<Pt> l = left(lanelet);
    ring.insert(ring.end(), l.rbegin(), l.rend());
    return ring;
  }
  /// Lanelet2 successor rule: both bounds continue through the same nodes.
  bool isSuccessor(int64_t from, int64_t to) const {
    const ParsedLanelet& a = lanelets.at(from);
    const ParsedLanelet& b = lanelets.at(to);
    return ways.at(a.left).nodes.back() == ways.at(b.left).nodes.front() &&
           ways.at(a.right).nodes.back() == ways.at(b.right).nodes.front();
  }
  std::set<int64_t> successors(int64_t from) const {
    std::set<int64_t> out;
    for (const auto& entry : lanelets) {
      if (isSuccessor(from, entry.first)) out.insert(entry.first);
    }
    return out;
  }
  std::set<int64_t> predecessors(int64_t to) const {
    std::set<int64_t> out;
    for (const auto& entry : lanelets) {
      if (isSuccessor(entry.first, to)) out.insert(entry.first);
    }
    return out;
  }
};

double number(const char* text) { return std::strtod(text, nullptr); }

int64_t integer(const char* text) { return std::strtoll(text, nullptr, 10); }

Tags readTags(const pugi::xml_node& element) {
  Tags tags;
  for (const pugi::xml_node tag : element.children("tag")) {
    tags[tag.attribute("k").value()] = tag.attribute("v").value();
  }
  return tags;
}

ParsedMap parse(const std::string& xml) {
  ParsedMap map;
  pugi::xml_document doc;
  const pugi::xml_parse_result result = doc.load_string(xml.c_str());
  if (!result) {
    map.problems.push_back(std::string("XML parse error: ") + result.description());
    return map;
  }
  const pugi::xml_node osm = doc.child("osm");
  if (!osm || std::string(osm.attribute("version").value()) != "0.6" ||
      std::string(osm.attribute("generator").value()) != "interaction_lane_grid") {
    map.problems.push_back("missing <osm version=0.6 generator=interaction_lane_grid>");
    return map;
  }
  const pugi::xml_node first = osm.first_child();
  map.first_child = first.name();
  map.origin_lat = number(first.attribute("lat").value());
  map.origin_lon = number(first.attribute("lon").value());

  std::set<int64_t> all_ids;
  const auto claim = [&](int64_t id, const char* kind) {
    if (!all_ids.insert(id).second) map.problems.push_back(std::string("duplicate id ") + std::to_string(id) + kind);
  };
  for (const pugi::xml_node node : osm.children("node")) {
    const int64_t id = integer(node.attribute("id").value());
    claim(id, " (node)");
    const Tags tags = readTags(node);
    if (!tags.count("local_x") || !tags.count("local_y") || tags.count("ele") == 0) {
      map.problems.push_back("node " + std::to_string(id) + " lacks ele/local_x/local_y");
      continue;
    }
    map.nodes[id] = ParsedNode{{number(tags.at("local_x").c_str()), number(tags.at("local_y").c_str())},
                               number(node.attribute("lat").value()),
                               number(node.attribute("lon").value())};
  }
  for (const pugi::xml_node way : osm.children("way")) {
    const int64_t id = integer(way.attribute("id").value());
    claim(id, " (way)");
    ParsedWay parsed;
    for (const pugi::xml_node nd : way.children("nd")) {
      const int64_t ref = integer(nd.attribute("ref").value());
      if (!map.nodes.count(ref)) map.problems.push_back("way " + std::to_string(id) + " references missing node");
      parsed.nodes.push_back(ref);
    }
    parsed.tags = readTags(way);
    map.ways[id] = parsed;
  }
  for (const pugi::xml_node relation : osm.children("relation")) {
    const int64_t id = integer(relation.attribute("id").value());
    claim(id, " (relation)");
    if (readTags(relation)["type"] == "multipolygon") {  // a Lanelet2 area (the urban crossing's lay-by)
      map.areas[id] = readTags(relation);
      continue;
    }
    ParsedLanelet lanelet;
    for (const pugi::xml_node member : relation.children("member")) {
      const int64_t ref = integer(member.attribute("ref").value());
      const std::string role = member.attribute("role").value();
      if (std::string(member.attribute("type").value()) != "way" || !map.ways.count(ref)) {
        map.problems.push_back("lanelet " + std::to_string(id) + " references a missing way");
        continue;
      }
      if (role == "left") {
        lanelet.left = ref;
        ++lanelet.left_count;
      } else if (role == "right") {
        lanelet.right = ref;
        ++lanelet.right_count;
      }
    }
    if (lanelet.left_count != 1 || lanelet.right_count != 1) {
      map.problems.push_back("lanelet " + std::to_string(id) + " needs exactly one left and one right bound");
      continue;
    }
    lanelet.tags = readTags(relation);
    map.lanelets[id] = lanelet;
  }
  return map;
}

/// Parsed once per process: the roundabout has a few thousand nodes.
const ParsedMap& parsedMap(core::CaseStudy which) {
  static std::map<core::CaseStudy, ParsedMap> cache;
  auto found = cache.find(which);
  if (found == cache.end()) found = cache.emplace(which, parse(core::caseStudyMapXml(which))).first;
  return found->second;
}

int orientation(const Pt& a, const Pt& b, const Pt& c) {
  const double v = cross(b - a, c - a);
  return v > 1e-12 ? 1 : (v < -1e-12 ? -1 : 0);
}

bool onSegment(const Pt& a, const Pt& b, const Pt& p) {
  return orientation(a, b, p) == 0 && std::min(a.x, b.x) - 1e-12 <= p.x && p.x <= std::max(a.x, b.x) + 1e-12 &&
         std::min(a.y, b.y) - 1e-12 <= p.y && p.y <= std::max(a.y, b.y) + 1e-12;
}

/// Closed segments [a, b] and [c, d] share at least one point.
bool segmentsIntersect(const Pt& a, const Pt& b, const Pt& c, const Pt& d) {
  const int o1 = orientation(a, b, c);
  const int o2 = orientation(a, b, d);
  const int o3 = orientation(c, d, a);
  const int o4 = orientation(c, d, b);
  if (o1 != o2 && o3 != o4) return true;
  return onSegment(a, b, c) || onSegment(a, b, d) || onSegment(c, d, a) || onSegment(c, d, b);
}

/// Empty when the closed ring is a simple polygon, else a description of the first self-contact.
std::string simplePolygonProblem(const std::vector<Pt>& ring) {
  const size_t n = ring.size();
  if (n < 3) return "fewer than 3 vertices";
  for (size_t i = 0; i < n; ++i) {
    if (dist(ring[i], ring[(i + 1) % n]) < 1e-6) return "repeated vertex " + std::to_string(i);
  }
  for (size_t i = 0; i < n; ++i) {
    const Pt& a = ring[i];
    const Pt& b = ring[(i + 1) % n];
    for (size_t j = i + 1; j < n; ++j) {
      const Pt& c = ring[j];
      const Pt& d = ring[(j + 1) % n];
      const bool adjacent = j == i + 1 || (i == 0 && j == n - 1);
      if (adjacent) {
        // Adjacent edges share one vertex; they must not fold back onto each other.
        const Pt& shared = j == i + 1 ? b : a;
        const Pt& other_i = j == i + 1 ? a : b;
        const Pt& other_j = j == i + 1 ? d : c;
        if (onSegment(shared, other_i, other_j) || onSegment(shared, other_j, other_i)) {
          return "edges " + std::to_string(i) + " and " + std::to_string(j) + " overlap";
        }
      } else if (segmentsIntersect(a, b, c, d)) {
        return "edges " + std::to_string(i) + " and " + std::to_string(j) + " intersect";
      }
    }
  }
  return "";
}

double signedArea(const std::vector<Pt>& ring) {
  double twice = 0.0;
  for (size_t i = 0; i < ring.size(); ++i) twice += cross(ring[i], ring[(i + 1) % ring.size()]);
  return twice / 2.0;
}

bool pointInPolygon(const std::vector<Pt>& ring, const Pt& p) {
  bool inside = false;
  for (size_t i = 0, j = ring.size() - 1; i < ring.size(); j = i++) {
    if ((ring[i].y > p.y) != (ring[j].y > p.y) &&
        p.x < (ring[j].x - ring[i].x) * (p.y - ring[i].y) / (ring[j].y - ring[i].y) + ring[i].x) {
      inside = !inside;
    }
  }
  return inside;
}

double distanceToSegment(const Pt& a, const Pt& b, const Pt& p) {
  const Pt ab = b - a;
  const double t = std::clamp(dot(p - a, ab) / dot(ab, ab), 0.0, 1.0);
  return dist(p, {a.x + t * ab.x, a.y + t * ab.y});
}

double distanceToRing(const std::vector<Pt>& ring, const Pt& p) {
  double best = 1e300;
  for (size_t i = 0; i < ring.size(); ++i) {
    best = std::min(best, distanceToSegment(ring[i], ring[(i + 1) % ring.size()], p));
  }
  return best;
}

/// Segments cross at a single interior point (touching ends, as at shared nodes, does not count).
bool segmentsCrossProperly(const Pt& a, const Pt& b, const Pt& c, const Pt& d) {
  return orientation(a, b, c) * orientation(a, b, d) < 0 && orientation(c, d, a) * orientation(c, d, b) < 0;
}

/// Some bound of lanelet a properly crosses some bound of lanelet b.
bool boundsCross(const ParsedMap& map, int64_t a, int64_t b) {
  for (const auto& pa : {map.left(a), map.right(a)}) {
    for (const auto& pb : {map.left(b), map.right(b)}) {
      for (size_t i = 0; i + 1 < pa.size(); ++i) {
        for (size_t j = 0; j + 1 < pb.size(); ++j) {
          if (segmentsCrossProperly(pa[i], pa[i + 1], pb[j], pb[j + 1])) return true;
        }
      }
    }
  }
  return false;
}

/// Largest distance between matching ends of two lanelet edges (left-left, right-right).
double edgeGap(const Pt& left_a, const Pt& right_a, const Pt& left_b, const Pt& right_b) {
  return std::max(dist(left_a, left_b), dist(right_a, right_b));
}
double endToStartGap(const ParsedMap& map, int64_t from, int64_t to) {
  return edgeGap(map.left(from).back(), map.right(from).back(), map.left(to).front(), map.right(to).front());
}

class EveryCaseStudy : public ::testing::TestWithParam<core::CaseStudy> {};

TEST_P(EveryCaseStudy, DocumentIsWellFormedAndReferencesResolve) {
  const ParsedMap& map = parsedMap(GetParam());
  for (const std::string& problem : map.problems) ADD_FAILURE() << problem;
  EXPECT_EQ(map.first_child, "geoReference");
  EXPECT_DOUBLE_EQ(map.origin_lat, core::kCaseStudyOriginLat);
  EXPECT_DOUBLE_EQ(map.origin_lon, core::kCaseStudyOriginLon);
  ASSERT_FALSE(map.nodes.empty());
  ASSERT_FALSE(map.lanelets.empty());
  for (const auto& [id, node] : map.nodes) {
    EXPECT_GE(id, core::kCaseStudyFirstNodeId);
    EXPECT_LT(id, core::kCaseStudyFirstWayId);
  }
  for (const auto& [id, way] : map.ways) {
    EXPECT_GE(id, core::kCaseStudyFirstWayId);
    EXPECT_GE(way.nodes.size(), 2u) << "way " << id;
    const std::string type = way.tags.count("type") ? way.tags.at("type") : "";
    const std::string subtype = way.tags.count("subtype") ? way.tags.at("subtype") : "";
    const bool known = type == "virtual" || (type == "line_thin" && (subtype == "dashed" || subtype == "solid")) ||
                       (type == "curbstone" && (subtype == "high" || subtype == "low")) ||
                       (type == "pedestrian_marking" && subtype.empty());
    EXPECT_TRUE(known) << "way " << id << " has type=" << type << " subtype=" << subtype;
  }
  for (const auto& [id, lanelet] : map.lanelets) {
    EXPECT_LT(id, core::kCaseStudyFirstNodeId);
    EXPECT_EQ(lanelet.tags.at("type"), "lanelet") << id;
    const std::string sub = lanelet.tags.at("subtype");
    EXPECT_EQ(lanelet.tags.at("location"), "urban") << id;
    if (sub != "road") {
      // VRU lanelets (urban crossing): Lanelet2's rules decide their directions; no speed limit.
      EXPECT_TRUE(sub == "crosswalk" || sub == "walkway" || sub == "bicycle_lane") << id << " subtype=" << sub;
      EXPECT_EQ(lanelet.tags.count("one_way"), 0u) << id;
      EXPECT_EQ(lanelet.tags.count("speed_limit"), 0u) << id;
      EXPECT_NE(lanelet.left, lanelet.right) << id;
      continue;
    }
    EXPECT_EQ(lanelet.tags.at("one_way"), "yes") << id;
    const std::string speed = lanelet.tags.at("speed_limit");
    EXPECT_TRUE(speed == "50" || speed == "30") << id << " speed_limit=" << speed;
    EXPECT_NE(lanelet.left, lanelet.right) << id;
  }
}

TEST_P(EveryCaseStudy, BoundsRunInTheDrivingDirection) {
  const ParsedMap& map = parsedMap(GetParam());
  for (const auto& entry : map.lanelets) {
    const std::vector<Pt> left = map.left(entry.first);
    const std::vector<Pt> right = map.right(entry.first);
    ASSERT_GE(left.size(), 2u) << entry.first;
    ASSERT_GE(right.size(), 2u) << entry.first;
    EXPECT_LT(dist(left.front(), right.front()), dist(left.back(), right.front())) << "lanelet " << entry.first;
    EXPECT_LT(dist(left.back(), right.back()), dist(left.front(), right.back())) << "lanelet " << entry.first;
  }
}

TEST_P(EveryCaseStudy, LaneletPolygonsAreSimpleCounterClockwiseAndNotDegenerate) {
  const ParsedMap& map = parsedMap(GetParam());
  for (const auto& entry : map.lanelets) {
    const std::vector<Pt> ring = map.polygon(entry.first);
    EXPECT_EQ(simplePolygonProblem(ring), "") << "lanelet " << entry.first;
    // Positive area also proves the left bound is on the left of the right bound.
    EXPECT_GT(signedArea(ring), 1.0) << "lanelet " << entry.first;
  }
}

TEST_P(EveryCaseStudy, LocalCoordinatesMatchLatLon) {
  const ParsedMap& map = parsedMap(GetParam());
  const GeographicLib::LocalCartesian projection(map.origin_lat, map.origin_lon, 0.0);
  for (const auto& [id, node] : map.nodes) {
    double x = 0.0;
    double y = 0.0;
    double z = 0.0;
    projection.Forward(node.lat, node.lon, 0.0, x, y, z);
    EXPECT_NEAR(x, node.local.x, 1e-3) << "node " << id;
    EXPECT_NEAR(y, node.local.y, 1e-3) << "node " << id;
  }
}

TEST_P(EveryCaseStudy, CurvesAreSampledAtMostEveryMetre) {
  const ParsedMap& map = parsedMap(GetParam());
  for (const auto& entry : map.ways) {
    const std::vector<Pt> pts = map.points(entry.first);
    if (entry.second.nodes.front() == entry.second.nodes.back()) continue;  // an area's outline (straight edges)
    double worst_offset = 0.0;  // distance of any point from the chord: zero for a straight bound
    for (const Pt& p : pts) worst_offset = std::max(worst_offset, distanceToSegment(pts.front(), pts.back(), p));
    const bool straight = worst_offset < 0.01;
    for (size_t i = 0; i + 1 < pts.size(); ++i) {
      EXPECT_LE(dist(pts[i], pts[i + 1]), straight ? 10.0 + 1e-6 : 1.0) << "way " << entry.first << " segment " << i;
    }
  }
}

TEST_P(EveryCaseStudy, DemoPoseLiesOnItsLaneletAndReachesTheGoal) {
  const core::CaseStudyDemo demo = core::caseStudyDemo(GetParam());
  const ParsedMap& map = parsedMap(GetParam());
  ASSERT_TRUE(map.lanelets.count(demo.start_lanelet_id));
  ASSERT_TRUE(map.lanelets.count(demo.goal_lanelet_id));
  const std::vector<Pt> ring = map.polygon(demo.start_lanelet_id);
  const Pt start{demo.x, demo.y};
  EXPECT_TRUE(pointInPolygon(ring, start) || distanceToRing(ring, start) < 0.01);
  // The heading must follow the lanelet: compare with the right bound segment nearest the start.
  const std::vector<Pt> right = map.right(demo.start_lanelet_id);
  size_t nearest = 0;
  for (size_t i = 0; i + 1 < right.size(); ++i) {
    const double candidate = distanceToSegment(right[i], right[i + 1], start);
    if (candidate < distanceToSegment(right[nearest], right[nearest + 1], start)) nearest = i;
  }
  const Pt along = right[nearest + 1] - right[nearest];
  EXPECT_GT(dot(along, {std::cos(demo.yaw), std::sin(demo.yaw)}) / std::hypot(along.x, along.y), 0.95);
  // Goal reachable by following successors only (no lane change).
  std::set<int64_t> seen{demo.start_lanelet_id};
  std::queue<int64_t> open;
  open.push(demo.start_lanelet_id);
  while (!open.empty()) {
    const int64_t current = open.front();
    open.pop();
    for (const int64_t next : map.successors(current)) {
      if (seen.insert(next).second) open.push(next);
    }
  }
  EXPECT_TRUE(seen.count(demo.goal_lanelet_id)) << "goal " << demo.goal_lanelet_id << " unreachable";
}

TEST_P(EveryCaseStudy, GenerationIsDeterministic) {
  EXPECT_EQ(core::caseStudyMapXml(GetParam()), core::caseStudyMapXml(GetParam()));
}

INSTANTIATE_TEST_SUITE_P(CaseStudyMaps, EveryCaseStudy,
                         ::testing::Values(core::CaseStudy::TIntersection, core::CaseStudy::Overtaking,
                                           core::CaseStudy::Roundabout, core::CaseStudy::UrbanCrossing),
                         [](const ::testing::TestParamInfo<core::CaseStudy>& info) {
                           return core::caseStudyName(info.param);
                         });

// The urban crossing's topology, which the VRU scenarios rely on (ids in case_study_maps.hpp).
TEST(UrbanCrossingMap, CrosswalkRampsCycleLaneAndRightTurn) {
  namespace u = cs::urban_crossing;
  const ParsedMap& map = parsedMap(core::CaseStudy::UrbanCrossing);
  for (const std::string& problem : map.problems) ADD_FAILURE() << problem;
  EXPECT_EQ(map.successors(u::kWalkwaySouth), std::set<int64_t>{u::kCrosswalk});
  EXPECT_EQ(map.successors(u::kCrosswalk), std::set<int64_t>{u::kWalkwayNorth});
  EXPECT_EQ(map.successors(u::kCycleWest), std::set<int64_t>{u::kCycleBeforeJunction});
  EXPECT_EQ(map.successors(u::kCycleBeforeJunction), std::set<int64_t>{u::kCycleJunction});
  EXPECT_EQ(map.successors(u::kCycleJunction), std::set<int64_t>{u::kCycleEast});
  EXPECT_EQ(map.successors(u::kEastboundWest), std::set<int64_t>{u::kEastboundBeforeJunction});
  EXPECT_EQ(map.successors(u::kEastboundBeforeJunction), (std::set<int64_t>{u::kEastboundJunction, u::kRightTurn}));
  EXPECT_EQ(map.successors(u::kRightTurn), std::set<int64_t>{u::kSideStreetSouthbound});
  EXPECT_EQ(map.successors(u::kSideStreetNorthbound), std::set<int64_t>{u::kSideStreetRightTurn});
  EXPECT_EQ(map.successors(u::kSideStreetRightTurn), std::set<int64_t>{u::kEastboundEast});
  EXPECT_EQ(map.lanelets.at(u::kCrosswalk).tags.at("subtype"), "crosswalk");
  EXPECT_EQ(map.lanelets.at(u::kCycleJunction).tags.at("subtype"), "bicycle_lane");
  // The crosswalk spans cycle lane and street; the right turn's bounds cross the cycle lane's across the mouth.
  EXPECT_TRUE(boundsCross(map, u::kCrosswalk, u::kEastboundWest));
  EXPECT_TRUE(boundsCross(map, u::kCrosswalk, u::kWestboundWest));
  EXPECT_TRUE(boundsCross(map, u::kRightTurn, u::kCycleJunction));
  // The lay-by is a parking area (a closed way), not a lanelet.
  ASSERT_EQ(map.areas.count(u::kLayBy), 1u);
  EXPECT_EQ(map.areas.at(u::kLayBy).at("subtype"), "parking");
  EXPECT_EQ(map.lanelets.count(u::kLayBy), 0u);
}

TEST(TIntersectionMap, ApproachEndsOnBothTurnLanes) {
  namespace t = cs::t_intersection;
  const ParsedMap& map = parsedMap(core::CaseStudy::TIntersection);
  EXPECT_LE(endToStartGap(map, t::kApproach, t::kRightTurnLaneEntry), 0.25);
  EXPECT_LE(endToStartGap(map, t::kApproach, t::kLeftTurnTaper), 0.25);
  EXPECT_EQ(map.successors(t::kApproach), (std::set<int64_t>{t::kRightTurnLaneEntry, t::kLeftTurnTaper}));
  EXPECT_EQ(map.successors(t::kRightTurnLaneEntry), std::set<int64_t>{t::kRightTurnLane});
  EXPECT_EQ(map.successors(t::kLeftTurnTaper), std::set<int64_t>{t::kLeftTurnLane});
  // The taper really moves one lane west.
  EXPECT_NEAR(map.right(t::kLeftTurnTaper).back().x - map.right(t::kLeftTurnTaper).front().x,
              -core::kCaseStudyLaneWidth, 1e-3);
}

TEST(TIntersectionMap, RightTurnMergesIntoTheEastboundLane) {
  namespace t = cs::t_intersection;
  const ParsedMap& map = parsedMap(core::CaseStudy::TIntersection);
  EXPECT_LE(endToStartGap(map, t::kRightTurnConnector, t::kEastboundEast), 0.25);
  EXPECT_LE(endToStartGap(map, t::kEastboundJunction, t::kEastboundEast), 0.25);
  EXPECT_EQ(map.predecessors(t::kEastboundEast), (std::set<int64_t>{t::kEastboundJunction, t::kRightTurnConnector}));
  EXPECT_EQ(map.successors(t::kRightTurnLane), std::set<int64_t>{t::kRightTurnConnector});
  EXPECT_NEAR(map.left(t::kEastboundEast).front().x, 12.0, 1e-3);
}

TEST(TIntersectionMap, ConnectorTopology) {
  namespace t = cs::t_intersection;
  const ParsedMap& map = parsedMap(core::CaseStudy::TIntersection);
  EXPECT_EQ(map.successors(t::kLeftTurnLane), std::set<int64_t>{t::kLeftTurnConnector});
  EXPECT_EQ(map.predecessors(t::kWestboundWest), (std::set<int64_t>{t::kWestboundJunction, t::kLeftTurnConnector}));
  EXPECT_EQ(map.successors(t::kEastboundWest), (std::set<int64_t>{t::kEastboundJunction, t::kEastboundToStem}));
  EXPECT_EQ(map.successors(t::kWestboundEast), (std::set<int64_t>{t::kWestboundJunction, t::kWestboundToStem}));
  EXPECT_EQ(map.predecessors(t::kStemExit), (std::set<int64_t>{t::kEastboundToStem, t::kWestboundToStem}));
  // Crossings: both left turns cut the eastbound junction lane; the right turns do not.
  EXPECT_TRUE(boundsCross(map, t::kLeftTurnConnector, t::kEastboundJunction));
  EXPECT_TRUE(boundsCross(map, t::kWestboundToStem, t::kEastboundJunction));
  EXPECT_FALSE(boundsCross(map, t::kRightTurnConnector, t::kWestboundJunction));
  for (const int64_t id : {t::kRightTurnConnector, t::kLeftTurnConnector, t::kEastboundToStem, t::kWestboundToStem}) {
    EXPECT_EQ(map.lanelets.at(id).tags.at("speed_limit"), "30") << id;
  }
  EXPECT_EQ(map.lanelets.size(), 16u);
}

TEST(TIntersectionMap, TurnLanesShareOneSolidWay) {
  namespace t = cs::t_intersection;
  const ParsedMap& map = parsedMap(core::CaseStudy::TIntersection);
  const int64_t shared = map.lanelets.at(t::kRightTurnLane).left;
  EXPECT_EQ(map.lanelets.at(t::kLeftTurnLane).right, shared);
  EXPECT_EQ(map.ways.at(shared).tags.at("type"), "line_thin");
  EXPECT_EQ(map.ways.at(shared).tags.at("subtype"), "solid");
  // Opposite directions never share a way (both bounds follow the driving direction).
  EXPECT_NE(map.lanelets.at(t::kEastboundWest).left, map.lanelets.at(t::kWestboundWest).left);
}

TEST(OvertakingMap, LanesShareDashedWays) {
  namespace o = cs::overtaking;
  const ParsedMap& map = parsedMap(core::CaseStudy::Overtaking);
  EXPECT_EQ(map.lanelets.size(), 15u);
  for (int i = 0; i < o::kSegmentCount; ++i) {
    const int64_t right_dashes = map.lanelets.at(o::kMiddleLane[i]).right;
    const int64_t left_dashes = map.lanelets.at(o::kMiddleLane[i]).left;
    EXPECT_EQ(map.lanelets.at(o::kRightLane[i]).left, right_dashes) << i;
    EXPECT_EQ(map.lanelets.at(o::kLeftLane[i]).right, left_dashes) << i;
    EXPECT_EQ(map.ways.at(right_dashes).tags.at("subtype"), "dashed");
    EXPECT_EQ(map.ways.at(left_dashes).tags.at("subtype"), "dashed");
    EXPECT_EQ(map.ways.at(map.lanelets.at(o::kRightLane[i]).right).tags.at("type"), "curbstone");
    EXPECT_EQ(map.ways.at(map.lanelets.at(o::kLeftLane[i]).left).tags.at("type"), "curbstone");
    EXPECT_NEAR(map.right(o::kMiddleLane[i]).back().x - map.right(o::kMiddleLane[i]).front().x, o::kSegmentLength,
                1e-3);
    if (i + 1 < o::kSegmentCount) {
      EXPECT_EQ(map.successors(o::kRightLane[i]), std::set<int64_t>{o::kRightLane[i + 1]});
      EXPECT_EQ(map.successors(o::kMiddleLane[i]), std::set<int64_t>{o::kMiddleLane[i + 1]});
      EXPECT_EQ(map.successors(o::kLeftLane[i]), std::set<int64_t>{o::kLeftLane[i + 1]});
    }
  }
}

TEST(RoundaboutMap, RingLanesShareDashedWaysAndFormACycle) {
  namespace r = cs::roundabout;
  const ParsedMap& map = parsedMap(core::CaseStudy::Roundabout);
  EXPECT_EQ(map.lanelets.size(), 32u);
  for (int k = 0; k < r::kRingSegmentCount; ++k) {
    const int64_t dashes = map.lanelets.at(r::kOuterRing[k]).left;
    EXPECT_EQ(map.lanelets.at(r::kInnerRing[k]).right, dashes) << k;
    EXPECT_EQ(map.ways.at(dashes).tags.at("subtype"), "dashed");
    const int next = (k + 1) % r::kRingSegmentCount;
    EXPECT_TRUE(map.isSuccessor(r::kOuterRing[k], r::kOuterRing[next])) << k;
    EXPECT_TRUE(map.isSuccessor(r::kInnerRing[k], r::kInnerRing[next])) << k;
    for (const Pt& p : map.left(r::kOuterRing[k])) EXPECT_NEAR(std::hypot(p.x, p.y), r::kMiddleRadius, 2e-3);
    for (const Pt& p : map.right(r::kOuterRing[k])) EXPECT_NEAR(std::hypot(p.x, p.y), r::kOuterRadius, 2e-3);
    for (const Pt& p : map.left(r::kInnerRing[k])) EXPECT_NEAR(std::hypot(p.x, p.y), r::kInnerRadius, 2e-3);
    // Counter-clockwise: the angle grows along the lanelet.
    const Pt a = map.right(r::kOuterRing[k]).front();
    const Pt b = map.right(r::kOuterRing[k])[1];
    EXPECT_GT(cross(a, b), 0.0) << k;
  }
}

TEST(RoundaboutMap, EntriesMergeAndExitsDiverge) {
  namespace r = cs::roundabout;
  const ParsedMap& map = parsedMap(core::CaseStudy::Roundabout);
  for (int i = 0; i < r::kArmCount; ++i) {
    const int64_t spanned = r::kOuterRing[2 * i];
    const int64_t after = r::kOuterRing[2 * i + 1];
    const int64_t before = r::kOuterRing[(2 * i + r::kRingSegmentCount - 1) % r::kRingSegmentCount];
    EXPECT_EQ(map.successors(r::kArmEntry[i]), std::set<int64_t>{r::kEntryConnector[i]}) << i;
    EXPECT_EQ(map.predecessors(after), (std::set<int64_t>{spanned, r::kEntryConnector[i]})) << i;
    EXPECT_EQ(map.successors(before), (std::set<int64_t>{spanned, r::kExitConnector[i]})) << i;
    EXPECT_EQ(map.successors(r::kExitConnector[i]), std::set<int64_t>{r::kArmExit[i]}) << i;
    // Right-hand traffic: the entry lane lies counter-clockwise of the exit lane (on the right when approaching).
    const Pt entry_start = map.right(r::kArmEntry[i]).back();
    const Pt exit_start = map.right(r::kArmExit[i]).front();
    EXPECT_GT(cross(exit_start, entry_start), 0.0) << i;
  }
}

class TempDir {
 public:
  TempDir() {
    std::string pattern = (std::filesystem::temp_directory_path() / "case_study_maps_XXXXXX").string();
    path_ = mkdtemp(pattern.data()) ? pattern : "";
  }
  ~TempDir() {
    std::error_code ec;
    if (!path_.empty()) std::filesystem::remove_all(path_, ec);
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

TEST(WriteCaseStudyMaps, WritesEveryMapIntoANewDirectory) {
  const TempDir temp;
  ASSERT_FALSE(temp.path().empty());
  const std::string directory = temp.path() + "/nested/maps";
  ASSERT_NO_THROW(core::writeCaseStudyMaps(directory));
  size_t files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(directory)) {
    ++files;
    EXPECT_EQ(entry.path().extension(), ".osm") << entry.path();
  }
  EXPECT_EQ(files, core::allCaseStudies().size());
  EXPECT_EQ(files, 4u) << "t_intersection, overtaking, roundabout, urban_crossing";
  for (const core::CaseStudy which : core::allCaseStudies()) {
    std::ifstream in(directory + "/" + core::caseStudyFileName(which), std::ios::binary);
    ASSERT_TRUE(in) << core::caseStudyFileName(which);
    std::stringstream content;
    content << in.rdbuf();
    EXPECT_EQ(content.str(), core::caseStudyMapXml(which));
  }
  // Overwriting existing files works too.
  EXPECT_NO_THROW(core::writeCaseStudyMaps(directory));
}

TEST(WriteCaseStudyMaps, UnwritablePathThrowsNamingThePath) {
  try {
    core::writeCaseStudyMaps("/proc/nonexistent/x");
    FAIL() << "expected core::Error";
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("/proc/nonexistent/x"), std::string::npos) << e.what();
  }
  EXPECT_THROW(core::writeCaseStudyMaps(""), core::InvalidArgument);
}

TEST(CaseStudyNames, FileNamesAndUnknownValues) {
  EXPECT_EQ(core::caseStudyFileName(core::CaseStudy::TIntersection), "t_intersection.osm");
  EXPECT_EQ(core::caseStudyFileName(core::CaseStudy::Overtaking), "overtaking.osm");
  EXPECT_EQ(core::caseStudyFileName(core::CaseStudy::Roundabout), "roundabout.osm");
  const auto bogus = static_cast<core::CaseStudy>(42);
  EXPECT_THROW(core::caseStudyMapXml(bogus), core::InvalidArgument);
  EXPECT_THROW(core::caseStudyDemo(bogus), core::InvalidArgument);
}

}  // namespace
