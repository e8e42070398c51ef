// Lane map core: geometry, loader (good and bad input), lane graph relations, routing.

#include <cmath>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "interaction_lane_grid/core/case_study/case_study_maps.hpp"
#include "interaction_lane_grid/core/case_study/map_source.hpp"
#include "interaction_lane_grid/core/common/errors.hpp"
#include "interaction_lane_grid/core/map/lane_map.hpp"
#include "interaction_lane_grid/core/map/routing.hpp"

namespace core = interaction_lane_grid::core;
using core::LaneId;
using core::Point2;

namespace {

// ------------------------------------------------------------------ an OSM map written in code (local_x/local_y)
class OsmBuilder {
 public:
  int64_t node(double x, double y) {
    const int64_t id = next_node_++;
    nodes_ << "  <node id=\"" << id << "\" lat=\"0\" lon=\"0\"><tag k=\"local_x\" v=\"" << x
           << "\"/><tag k=\"local_y\" v=\"" << y << "\"/></node>\n";
    return id;
  }
  int64_t way(const std::vector<int64_t>& nodes, const std::string& type = "line_thin",
              const std::string& subtype = "solid", const std::string& extra_tags = "") {
    const int64_t id = next_way_++;
    ways_ << "  <way id=\"" << id << "\">";
    for (int64_t n : nodes) ways_ << "<nd ref=\"" << n << "\"/>";
    ways_ << "<tag k=\"type\" v=\"" << type << "\"/><tag k=\"subtype\" v=\"" << subtype << "\"/>" << extra_tags
          << "</way>\n";
    return id;
  }
  int64_t line(std::vector<Point2> pts, const std::string& type = "line_thin", const std::string& subtype = "solid") {
    std::vector<int64_t> ids;
    for (const auto& p : pts) ids.push_back(node(p.x(), p.y()));
    return way(ids, type, subtype);
  }
  void lanelet(int64_t id, int64_t left, int64_t right, const std::string& extra_tags = "",
               const std::string& subtype = "road") {
    rels_ << "  <relation id=\"" << id << "\"><member type=\"way\" ref=\"" << left
          << "\" role=\"left\"/><member type=\"way\" ref=\"" << right
          << "\" role=\"right\"/><tag k=\"type\" v=\"lanelet\"/><tag k=\"subtype\" v=\"" << subtype << "\"/>"
          << extra_tags << "</relation>\n";
  }
  void raw(const std::string& xml) { rels_ << xml << "\n"; }
  std::string xml() const {
    return "<?xml version=\"1.0\"?>\n<osm version=\"0.6\">\n" + nodes_.str() + ways_.str() + rels_.str() + "</osm>\n";
  }

 private:
  int64_t next_node_ = 1, next_way_ = 10000;
  std::ostringstream nodes_, ways_, rels_;
};

bool hasSuccessor(const core::LaneMap& m, LaneId a, LaneId b) {
  const auto& s = m.relations(a).successors;
  return std::find(s.begin(), s.end(), b) != s.end();
}

const core::Conflict* conflict(const core::LaneMap& m, LaneId a, LaneId b) {
  for (const auto& c : m.relations(a).conflicts)
    if (c.other == b) return &c;
  return nullptr;
}

// Every relation has its mirror: successor/predecessor, left/right, conflicts with the same type.
void expectSymmetric(const core::LaneMap& m) {
  for (const core::Lane& l : m.lanes()) {
    const auto& r = m.relations(l.id);
    for (LaneId s : r.successors) {
      const auto& p = m.relations(s).predecessors;
      EXPECT_NE(std::find(p.begin(), p.end(), l.id), p.end()) << l.id << " -> " << s;
    }
    for (LaneId s : r.predecessors) EXPECT_TRUE(hasSuccessor(m, s, l.id)) << s << " -> " << l.id;
    if (r.left) {
      ASSERT_TRUE(m.relations(r.left->id).right.has_value()) << l.id;
      EXPECT_EQ(m.relations(r.left->id).right->id, l.id);
    }
    if (r.right) {
      ASSERT_TRUE(m.relations(r.right->id).left.has_value()) << l.id;
      EXPECT_EQ(m.relations(r.right->id).left->id, l.id);
    }
    for (std::size_t k = 0; k < r.conflicts.size(); ++k) {
      const core::Conflict& c = r.conflicts[k];
      if (l.vru()) {
        // A VRU lane's conflict is stored on it alone and found from the vehicle lane through vruConflicts.
        EXPECT_TRUE(m.lane(c.other).vehicle) << l.id << " / " << c.other;
        const auto& refs = m.vruConflicts(c.other);
        EXPECT_TRUE(
            std::any_of(refs.begin(), refs.end(), [&](const auto& x) { return x.vru_lane == l.id && x.conflict == k; }))
            << l.id << " / " << c.other;
        continue;
      }
      const core::Conflict* back = conflict(m, c.other, l.id);
      ASSERT_NE(back, nullptr) << l.id << " / " << c.other;
      EXPECT_EQ(back->type, c.type);
      EXPECT_NEAR(back->area, c.area, 1e-6);
    }
  }
}

// A 3-lane junction fixture: lanes P -> A -> C straight along +x (y in [-1.75, 1.75]), a left lane L beside A
// sharing a dashed bound, a right lane R beside A sharing a solid bound, a lane M merging into C from the
// south-west, a lane D diverging from P's end, and a lane X crossing A at x = 25 from south to north.
std::string junctionXml() {
  OsmBuilder b;
  const double w = 1.75;
  // Shared points so connections are exact.
  const int64_t p0l = b.node(-50, w), p0r = b.node(-50, -w);
  const int64_t a0l = b.node(0, w), a0r = b.node(0, -w);
  const int64_t c0l = b.node(50, w), c0r = b.node(50, -w);
  const int64_t c1l = b.node(100, w), c1r = b.node(100, -w);
  b.lanelet(1, b.way({p0l, a0l}), b.way({p0r, a0r}));
  const int64_t a_left = b.way({a0l, c0l}, "line_thin", "dashed");
  const int64_t a_right = b.way({a0r, c0r}, "line_thin", "solid");
  b.lanelet(2, a_left, a_right);
  b.lanelet(3, b.way({c0l, c1l}), b.way({c0r, c1r}));
  // Left neighbour of A (lane change allowed through the dashed way), right neighbour (solid: forbidden).
  b.lanelet(4, b.line({{0, 3 * w}, {50, 3 * w}}), a_left);
  b.lanelet(5, a_right, b.line({{0, -3 * w}, {50, -3 * w}}));
  // M: from (0,-20) to the start edge of C, overlapping A near x = 50.
  b.lanelet(6, b.way({b.node(0, -20 + w), b.node(40, -1), c0l}), b.way({b.node(0, -20 - w), b.node(42, -4), c0r}));
  // D: starts on A's start edge, heads north-east away from A.
  b.lanelet(7, b.way({a0l, b.node(10, 4), b.node(40, 40 + w)}), b.way({a0r, b.node(12, 1), b.node(42, 40 - w)}));
  // X: crosses A at x = 25 from south to north.
  b.lanelet(8, b.line({{25 - w, -30}, {25 - w, 30}}), b.line({{25 + w, -30}, {25 + w, 30}}));
  return b.xml();
}

}  // namespace

// ------------------------------------------------------------------ geometry

TEST(Polyline, StationsProjectionAndResampling) {
  core::Polyline l({{0, 0}, {10, 0}, {10, 10}});
  EXPECT_DOUBLE_EQ(l.length(), 20.0);
  EXPECT_TRUE(l.pointAt(15.0).isApprox(Point2(10, 5)));
  EXPECT_NEAR(l.headingAt(15.0), M_PI / 2, 1e-12);
  const auto pr = l.project({5, 2});
  EXPECT_NEAR(pr.s, 5.0, 1e-12);
  EXPECT_NEAR(pr.lateral, 2.0, 1e-12);  // left of +x is positive
  EXPECT_NEAR(l.project({5, -3}).lateral, -3.0, 1e-12);
  // Resampling keeps the end points, puts every vertex on the original curve, and spaces them by <= step.
  const core::Polyline r = l.resampled(0.7);
  EXPECT_TRUE(r.front().isApprox(l.front()));
  EXPECT_TRUE(r.back().isApprox(l.back()));
  for (const auto& p : r.points()) EXPECT_LT(l.project(p).distance, 1e-9);
  for (std::size_t i = 1; i < r.size(); ++i) EXPECT_LE(r.stations()[i] - r.stations()[i - 1], 0.7 + 1e-9);
  EXPECT_NEAR(core::Polyline({{0, 0}, {20, 0}}).resampled(0.7).length(), 20.0, 1e-9);
  const auto sl = l.slice(5.0, 15.0);
  ASSERT_EQ(sl.size(), 3u);
  EXPECT_TRUE(sl[1].isApprox(Point2(10, 0)));
}

TEST(Polyline, RejectsBadInput) {
  EXPECT_THROW(core::Polyline({{0, 0}}), core::InvalidArgument);
  EXPECT_THROW(core::Polyline({{0, 0}, {NAN, 1}}), core::InvalidArgument);
  core::Polyline l({{0, 0}, {1, 0}});
  EXPECT_THROW(l.resampled(0.0), core::InvalidArgument);
  EXPECT_THROW(l.resampled(-1.0), core::InvalidArgument);
}

TEST(Lane, CenterlineWidthAndSlicesTileTheLane) {
  core::LaneBound left, right;
  // A curved lane of width 3.5: quarter annulus between radii 10 and 13.5, counter-clockwise.
  std::vector<Point2> lp, rp;
  for (int i = 0; i <= 45; ++i) {
    const double a = M_PI / 2 * i / 45.0;
    lp.emplace_back(10.0 * std::cos(a), 10.0 * std::sin(a));
    rp.emplace_back(13.5 * std::cos(a), 13.5 * std::sin(a));
  }
  left.line = core::Polyline(lp);
  right.line = core::Polyline(rp);
  const core::Lane lane = core::makeLane(7, left, right, 0.5);
  EXPECT_NEAR(lane.length(), 11.75 * M_PI / 2, 0.05);
  for (double w : lane.width) EXPECT_NEAR(w, 3.5, 1e-3);  // bounds are polygons, not circles
  for (std::size_t i = 1; i < lane.centerline.size(); ++i) {
    EXPECT_LE(lane.centerline.stations()[i] - lane.centerline.stations()[i - 1], 0.5 + 1e-9);
  }
  const double total = core::signedArea(lane.polygon);
  EXPECT_NEAR(total, (13.5 * 13.5 - 100.0) * M_PI / 4, 0.1);
  double sum = 0.0;
  for (double s = 0.0; s < lane.length(); s += 1.0) {
    const core::Ring2 cell = lane.slicePolygon(s, std::min(s + 1.0, lane.length()));
    const double a = core::signedArea(cell);
    EXPECT_GT(a, 0.0) << "cells are counter-clockwise";
    sum += a;
  }
  EXPECT_NEAR(sum, total, 1e-6 * total);
  EXPECT_THROW(lane.slicePolygon(3.0, 2.0), core::InvalidArgument);
}

// ------------------------------------------------------------------ lane graph on a map built in code

TEST(LaneGraph, JunctionRelationsAreExact) {
  const core::LaneMap m = core::loadLaneMapFromString(junctionXml());
  ASSERT_EQ(m.size(), 8u);
  EXPECT_EQ(m.report().projection_used, core::Projection::LocalXY);
  EXPECT_TRUE(hasSuccessor(m, 1, 2));
  EXPECT_TRUE(hasSuccessor(m, 2, 3));
  EXPECT_TRUE(hasSuccessor(m, 6, 3));
  EXPECT_TRUE(hasSuccessor(m, 1, 7));
  EXPECT_FALSE(hasSuccessor(m, 2, 1));
  EXPECT_EQ(m.relations(3).predecessors.size(), 2u);

  // Neighbours and lane-change permission from the shared ways' line types.
  ASSERT_TRUE(m.relations(2).left.has_value());
  EXPECT_EQ(m.relations(2).left->id, 4);
  EXPECT_TRUE(m.laneChangeAllowed(2, 4));
  EXPECT_TRUE(m.laneChangeAllowed(4, 2));
  ASSERT_TRUE(m.relations(2).right.has_value());
  EXPECT_EQ(m.relations(2).right->id, 5);
  EXPECT_FALSE(m.laneChangeAllowed(2, 5));
  EXPECT_FALSE(m.laneChangeAllowed(5, 2));

  const core::Conflict* merge = conflict(m, 6, 2);
  ASSERT_NE(merge, nullptr);
  EXPECT_EQ(merge->type, core::ConflictType::Merging);
  EXPECT_GT(merge->s_begin, 20.0);
  const core::Conflict* diverge = conflict(m, 7, 2);
  ASSERT_NE(diverge, nullptr);
  EXPECT_EQ(diverge->type, core::ConflictType::Diverging);
  EXPECT_LT(diverge->other_s_begin, 1e-6);
  const core::Conflict* cross = conflict(m, 8, 2);
  ASSERT_NE(cross, nullptr);
  EXPECT_EQ(cross->type, core::ConflictType::Crossing);
  EXPECT_NEAR(cross->area, 3.5 * 3.5, 0.01);
  EXPECT_NEAR(cross->other_s_begin, 25.0 - 1.75, 0.05);  // on lane 2
  EXPECT_NEAR(cross->other_s_end, 25.0 + 1.75, 0.05);
  EXPECT_NEAR(cross->s_begin, 30.0 - 1.75, 0.05);  // on lane 8, which starts at y = -30
  // Neighbours and successors touch but are not conflicts.
  EXPECT_EQ(conflict(m, 2, 4), nullptr);
  EXPECT_EQ(conflict(m, 2, 3), nullptr);
  expectSymmetric(m);
}

TEST(LaneGraph, MatchPoseUsesHeading) {
  const core::LaneMap m = core::loadLaneMapFromString(junctionXml());
  auto fwd = m.matchPose({10, 0}, 0.0);
  ASSERT_TRUE(fwd.has_value());
  EXPECT_EQ(fwd->lane, 2);
  EXPECT_NEAR(fwd->s, 10.0, 0.05);
  EXPECT_FALSE(m.matchPose({10, 0}, M_PI).has_value()) << "driving against the lane";
  EXPECT_FALSE(m.matchPose({10, 30}, 0.0).has_value()) << "off the map";
  auto cross = m.matchPose({25, -20}, M_PI / 2);
  ASSERT_TRUE(cross.has_value());
  EXPECT_EQ(cross->lane, 8);
}

TEST(LaneGraph, LaneChangeTypesFollowLanelet2Rules) {
  core::LaneBound b;
  b.type = "line_thin";
  b.subtype = "dashed";
  EXPECT_EQ(core::laneChangeType(b), core::LaneChangeType::Both);
  b.subtype = "solid";
  EXPECT_EQ(core::laneChangeType(b), core::LaneChangeType::None);
  b.subtype = "dashed_solid";
  EXPECT_EQ(core::laneChangeType(b), core::LaneChangeType::ToRight);
  b.inverted = true;
  EXPECT_EQ(core::laneChangeType(b), core::LaneChangeType::ToLeft);
  b.inverted = false;
  b.lane_change = "yes";  // an explicit tag wins over the line type
  EXPECT_EQ(core::laneChangeType(b), core::LaneChangeType::Both);
  b.lane_change = "";
  b.subtype = "dashed";
  b.lane_change_left = "no";
  b.lane_change_right = "yes";
  EXPECT_EQ(core::laneChangeType(b), core::LaneChangeType::ToRight);
  b.type = "curbstone";
  b.lane_change_left = b.lane_change_right = "";
  EXPECT_EQ(core::laneChangeType(b), core::LaneChangeType::None);
}

// ------------------------------------------------------------------ loader: attributes and projections

TEST(Loader, TwoWayLaneletsGiveTwoLanesAndTagsAreRead) {
  OsmBuilder b;
  b.lanelet(11, b.line({{0, 2}, {30, 2}}), b.line({{0, -2}, {30, -2}}),
            "<tag k=\"one_way\" v=\"no\"/><tag k=\"speed_limit\" v=\"30 km/h\"/><tag k=\"location\" v=\"urban\"/>");
  b.lanelet(12, b.line({{0, 10}, {30, 10}}), b.line({{0, 8}, {30, 8}}), "<tag k=\"speed_limit\" v=\"20 mph\"/>");
  const core::LaneMap m = core::loadLaneMapFromString(b.xml());
  ASSERT_EQ(m.size(), 3u);
  const core::Lane* fwd = m.find(11);
  const core::Lane* back = m.find(-11);
  ASSERT_NE(fwd, nullptr);
  ASSERT_NE(back, nullptr);
  EXPECT_TRUE(back->reversed);
  EXPECT_EQ(back->lanelet_id, 11);
  EXPECT_NEAR(back->centerline.headingAt(1.0), M_PI, 1e-9);
  EXPECT_NEAR(*fwd->speed_limit_mps, 30.0 / 3.6, 1e-9);
  EXPECT_NEAR(*m.find(12)->speed_limit_mps, 20 * 0.44704, 1e-9);
  EXPECT_EQ(fwd->location, "urban");
  EXPECT_TRUE(m.matchPose({5, 0}, M_PI).has_value());
  EXPECT_EQ(m.matchPose({5, 0}, M_PI)->lane, -11);
}

TEST(Loader, ReversedRightBoundIsUsedInverted) {
  OsmBuilder b;
  b.lanelet(1, b.line({{0, 1.5}, {20, 1.5}}), b.line({{20, -1.5}, {0, -1.5}}));
  const core::LaneMap m = core::loadLaneMapFromString(b.xml());
  ASSERT_EQ(m.size(), 1u);
  EXPECT_TRUE(m.lane(1).right.inverted);
  EXPECT_NEAR(m.lane(1).length(), 20.0, 1e-6);
  EXPECT_NEAR(m.lane(1).width.front(), 3.0, 1e-6);
}

// Lanelet2 aligns both bounds geometrically: a left bound stored backwards is inverted, not the right one.
TEST(Loader, LeftBoundStoredBackwardsIsInvertedLikeLanelet2) {
  OsmBuilder b;
  const int64_t left = b.line({{20, 1.5}, {10, 1.5}, {0, 1.5}}, "line_thin", "solid");
  const int64_t right = b.line({{0, -1.5}, {10, -1.5}, {20, -1.5}}, "line_thin", "dashed");
  b.lanelet(1, left, right);
  // A successor stored the right way round: the lane must run +x to connect to it.
  b.lanelet(2, b.line({{20, 1.5}, {40, 1.5}}), b.line({{20, -1.5}, {40, -1.5}}));
  const core::LaneMap m = core::loadLaneMapFromString(b.xml());
  ASSERT_EQ(m.size(), 2u);
  EXPECT_TRUE(m.lane(1).left.inverted);
  EXPECT_FALSE(m.lane(1).right.inverted);
  EXPECT_NEAR(m.lane(1).centerline.headingAt(5.0), 0.0, 1e-9) << "driven +x, the right bound's direction";
  EXPECT_TRUE(hasSuccessor(m, 1, 2));
  EXPECT_TRUE(m.relations(2).predecessors == std::vector<LaneId>{1});
}

TEST(Loader, BothBoundsStoredBackwardsGiveTheLaneTheirDirection) {
  OsmBuilder b;
  // Left way at y = -1.5 and right way at y = +1.5, both stored -x: consistent as stored (driving -x, -y is on
  // the left), so neither is inverted and the lane runs -x.
  b.lanelet(1, b.line({{20, -1.5}, {0, -1.5}}), b.line({{20, 1.5}, {0, 1.5}}));
  // Left way at y = 8.5 and right way at y = 11.5, both stored +x, against the direction their sides imply:
  // Lanelet2 inverts both, and the lane runs -x.
  b.lanelet(2, b.line({{0, 8.5}, {20, 8.5}}), b.line({{0, 11.5}, {20, 11.5}}));
  const core::LaneMap m = core::loadLaneMapFromString(b.xml());
  ASSERT_EQ(m.size(), 2u);
  EXPECT_FALSE(m.lane(1).left.inverted);
  EXPECT_FALSE(m.lane(1).right.inverted);
  EXPECT_NEAR(std::abs(m.lane(1).centerline.headingAt(5.0)), M_PI, 1e-9);
  EXPECT_TRUE(m.lane(2).left.inverted);
  EXPECT_TRUE(m.lane(2).right.inverted);
  EXPECT_NEAR(std::abs(m.lane(2).centerline.headingAt(5.0)), M_PI, 1e-9);
  EXPECT_NEAR(m.lane(2).width.front(), 3.0, 1e-6);
  // A lane-change permission follows the way's own direction: dashed_solid (change from the way's left side to its
  // right only) seen from a lane that uses the way inverted swaps sides.
  core::LaneBound bound;
  bound.type = "line_thin";
  bound.subtype = "dashed_solid";
  bound.inverted = m.lane(2).left.inverted;
  EXPECT_EQ(core::laneChangeType(bound), core::LaneChangeType::ToLeft);
}

// participant:* tags are an exclusive list (Lanelet2's traffic rules): bicycle/pedestrian-only lanelets are no car
// lanes, whatever their subtype.
TEST(Loader, ParticipantTagsAreAnExclusiveList) {
  OsmBuilder b;
  b.lanelet(1, b.line({{0, 1.5}, {20, 1.5}}), b.line({{0, -1.5}, {20, -1.5}}),
            "<tag k=\"participant:bicycle\" v=\"yes\"/><tag k=\"participant:pedestrian\" v=\"yes\"/>");
  b.lanelet(2, b.line({{0, 6.5}, {20, 6.5}}), b.line({{0, 3.5}, {20, 3.5}}),
            "<tag k=\"participant:vehicle\" v=\"yes\"/><tag k=\"participant:bicycle\" v=\"yes\"/>");
  b.lanelet(3, b.line({{0, 11.5}, {20, 11.5}}), b.line({{0, 8.5}, {20, 8.5}}),
            "<tag k=\"participant:vehicle\" v=\"no\"/>");
  b.lanelet(4, b.line({{0, 16.5}, {20, 16.5}}), b.line({{0, 13.5}, {20, 13.5}}));
  // one_way:vehicle=no makes a two-way lane for cars (Lanelet2's override), one_way=maybe stays one way.
  b.lanelet(5, b.line({{0, 21.5}, {20, 21.5}}), b.line({{0, 18.5}, {20, 18.5}}),
            "<tag k=\"one_way:vehicle\" v=\"no\"/>");
  b.lanelet(6, b.line({{0, 26.5}, {20, 26.5}}), b.line({{0, 23.5}, {20, 23.5}}), "<tag k=\"one_way\" v=\"maybe\"/>");
  const core::LaneMap m = core::loadLaneMapFromString(b.xml());
  EXPECT_FALSE(m.lane(1).vehicle) << "bicycle and pedestrian only";
  EXPECT_TRUE(m.lane(2).vehicle);
  EXPECT_FALSE(m.lane(3).vehicle);
  EXPECT_TRUE(m.lane(4).vehicle) << "road without participant tags";
  EXPECT_NE(m.find(-5), nullptr);
  EXPECT_EQ(m.find(-6), nullptr);
  EXPECT_FALSE(m.matchPose({5, 0}, 0.0).has_value()) << "the bicycle lane is not matched for a car";
}

TEST(Loader, SpeedLimitFromElementThenTagThenLocationDefault) {
  OsmBuilder b;
  b.lanelet(1, b.line({{0, 1.5}, {20, 1.5}}), b.line({{0, -1.5}, {20, -1.5}}),
            "<tag k=\"speed_limit\" v=\"40\"/><member type=\"relation\" ref=\"900\" role=\"regulatory_element\"/>");
  b.lanelet(2, b.line({{0, 6.5}, {20, 6.5}}), b.line({{0, 3.5}, {20, 3.5}}), "<tag k=\"speed_limit\" v=\"40\"/>");
  b.lanelet(3, b.line({{0, 11.5}, {20, 11.5}}), b.line({{0, 8.5}, {20, 8.5}}), "<tag k=\"location\" v=\"nonurban\"/>");
  b.lanelet(4, b.line({{0, 16.5}, {20, 16.5}}), b.line({{0, 13.5}, {20, 13.5}}),
            "<member type=\"relation\" ref=\"901\" role=\"regulatory_element\"/><tag k=\"speed_limit\" v=\"fast\"/>");
  b.raw(
      "<relation id=\"900\"><tag k=\"type\" v=\"regulatory_element\"/><tag k=\"subtype\" v=\"speed_limit\"/>"
      "<tag k=\"sign_type\" v=\"de274-60\"/></relation>");
  b.raw(
      "<relation id=\"901\"><tag k=\"type\" v=\"regulatory_element\"/><tag k=\"subtype\" v=\"speed_limit\"/>"
      "<tag k=\"limit\" v=\"30 km/h\"/></relation>");
  const core::LaneMap m = core::loadLaneMapFromString(b.xml());
  EXPECT_NEAR(*m.lane(1).speed_limit_mps, 60 / 3.6, 1e-9);
  EXPECT_EQ(m.lane(1).speed_limit_source, "regulatory_element 900");
  EXPECT_NEAR(*m.lane(2).speed_limit_mps, 40 / 3.6, 1e-9) << "Autoware's tag, km/h";
  EXPECT_EQ(m.lane(2).speed_limit_source, "lanelet tag speed_limit");
  EXPECT_NEAR(*m.lane(3).speed_limit_mps, 100 / 3.6, 1e-9);
  EXPECT_NE(m.lane(3).speed_limit_source.find("nonurban road"), std::string::npos);
  EXPECT_NEAR(*m.lane(4).speed_limit_mps, 30 / 3.6, 1e-9);
  bool warned = false;
  for (const auto& i : m.report().issues) warned |= i.id == 4 && i.message.find("fast") != std::string::npos;
  EXPECT_TRUE(warned) << "an unreadable speed_limit tag is named";
}

// Two overlapping lanes metres apart in height (an overpass) do not conflict; at the same height they cross.
TEST(LaneGraph, OverpassIsNoConflict) {
  auto xml = [](double bridge_ele) {
    std::ostringstream o;
    o << "<osm>";
    int64_t id = 1;
    auto node = [&](double x, double y, double z) {
      o << "<node id=\"" << id << "\" lat=\"0\" lon=\"0\"><tag k=\"local_x\" v=\"" << x << "\"/><tag k=\"local_y\" v=\""
        << y << "\"/><tag k=\"ele\" v=\"" << z << "\"/></node>";
      return id++;
    };
    const int64_t a = node(0, 1.5, 0), b = node(40, 1.5, 0), c = node(0, -1.5, 0), d = node(40, -1.5, 0);
    const int64_t e = node(18.5, -20, bridge_ele), f = node(18.5, 20, bridge_ele), g = node(21.5, -20, bridge_ele),
                  h = node(21.5, 20, bridge_ele);
    o << "<way id=\"100\"><nd ref=\"" << a << "\"/><nd ref=\"" << b << "\"/></way>";
    o << "<way id=\"101\"><nd ref=\"" << c << "\"/><nd ref=\"" << d << "\"/></way>";
    o << "<way id=\"102\"><nd ref=\"" << e << "\"/><nd ref=\"" << f << "\"/></way>";
    o << "<way id=\"103\"><nd ref=\"" << g << "\"/><nd ref=\"" << h << "\"/></way>";
    o << "<relation id=\"1\"><member type=\"way\" ref=\"100\" role=\"left\"/><member type=\"way\" ref=\"101\" "
         "role=\"right\"/><tag k=\"type\" v=\"lanelet\"/></relation>";
    o << "<relation id=\"2\"><member type=\"way\" ref=\"102\" role=\"left\"/><member type=\"way\" ref=\"103\" "
         "role=\"right\"/><tag k=\"type\" v=\"lanelet\"/></relation></osm>";
    return o.str();
  };
  const core::LaneMap flat = core::loadLaneMapFromString(xml(0.5));
  ASSERT_NE(conflict(flat, 1, 2), nullptr);
  EXPECT_EQ(conflict(flat, 1, 2)->type, core::ConflictType::Crossing);
  const core::LaneMap bridge = core::loadLaneMapFromString(xml(6.0));
  EXPECT_EQ(conflict(bridge, 1, 2), nullptr) << "6 m above: an overpass";
  core::LaneMapOptions tall;
  tall.graph.conflict_max_height_difference = 10.0;
  EXPECT_NE(conflict(core::loadLaneMapFromString(xml(6.0), tall), 1, 2), nullptr);
}

TEST(Loader, LatLonProjectionAndOrigins) {
  const std::string xml =
      "<osm><geoReference lat=\"49.0\" lon=\"8.4\"/>"
      "<node id=\"1\" lat=\"49.0\" lon=\"8.4\"><tag k=\"ele\" v=\"112.5\"/></node>"
      "<node id=\"2\" lat=\"49.0\" lon=\"8.401\"/><node id=\"3\" lat=\"49.00003\" lon=\"8.4\"/>"
      "<node id=\"4\" lat=\"49.00003\" lon=\"8.401\"/>"
      "<way id=\"10\"><nd ref=\"3\"/><nd ref=\"4\"/></way><way id=\"11\"><nd ref=\"1\"/><nd ref=\"2\"/></way>"
      "<relation id=\"100\"><member type=\"way\" ref=\"10\" role=\"left\"/><member type=\"way\" ref=\"11\" "
      "role=\"right\"/><tag k=\"type\" v=\"lanelet\"/></relation></osm>";
  const core::LaneMap m = core::loadLaneMapFromString(xml);
  EXPECT_EQ(m.report().origin_source, "map geoReference");
  ASSERT_EQ(m.size(), 1u);
  const core::Lane& l = m.lane(100);
  EXPECT_NEAR(l.right.line.front().x(), 0.0, 1e-6);
  EXPECT_NEAR(l.right.line.back().x(), 73.0, 0.2);  // 0.001 deg of longitude at 49 deg north
  EXPECT_NEAR(l.left.line.front().y(), 3.34, 0.02);
  EXPECT_DOUBLE_EQ(l.right.z.front(), 112.5);

  core::LaneMapOptions opt;
  opt.origin = core::GeoOrigin{49.0, 8.401};
  const core::LaneMap shifted = core::loadLaneMapFromString(xml, opt);
  EXPECT_EQ(shifted.report().origin_source, "parameter");
  EXPECT_NEAR(shifted.lane(100).right.line.back().x(), 0.0, 1e-6);

  // Without a geoReference: the first node, rounded.
  std::string no_geo = xml;
  no_geo.erase(no_geo.find("<geoReference"), std::string("<geoReference lat=\"49.0\" lon=\"8.4\"/>").size());
  const core::LaneMap rounded = core::loadLaneMapFromString(no_geo);
  EXPECT_NE(rounded.report().origin_source.find("first node"), std::string::npos);
  EXPECT_DOUBLE_EQ(rounded.report().origin.lat, 49.0);
  EXPECT_DOUBLE_EQ(rounded.report().origin.lon, 8.4);
}

// UTM and MGRS frames (Autoware's convention). Reference values from the definition of UTM, not from the code: on
// a zone's central meridian at the equator the easting is the false easting 500 km and the northing 0; MGRS
// coordinates are those modulo the 100 km grid square.
TEST(Loader, UtmAndMgrsFrames) {
  auto mapAt = [](double lon) {
    std::ostringstream o;
    o.precision(12);
    o << "<osm><geoReference lat=\"0.0005\" lon=\"" << lon << "\"/>"
      << "<node id=\"1\" lat=\"0.0\" lon=\"" << lon << "\"/><node id=\"2\" lat=\"0.0\" lon=\"" << lon + 0.001
      << "\"/><node id=\"3\" lat=\"0.00003\" lon=\"" << lon << "\"/><node id=\"4\" lat=\"0.00003\" lon=\""
      << lon + 0.001 << "\"/>"
      << "<way id=\"10\"><nd ref=\"3\"/><nd ref=\"4\"/></way><way id=\"11\"><nd ref=\"1\"/><nd ref=\"2\"/></way>"
         "<relation id=\"100\"><member type=\"way\" ref=\"10\" role=\"left\"/><member type=\"way\" "
         "ref=\"11\" role=\"right\"/><tag k=\"type\" v=\"lanelet\"/></relation></osm>";
    return o.str();
  };
  const std::string xml = mapAt(9.0);
  core::LaneMapOptions utm;
  utm.frame = core::MapFrame::Utm;
  const core::LaneMap u = core::loadLaneMapFromString(xml, utm);
  EXPECT_EQ(u.report().frame_name, "UTM 32N");
  EXPECT_NEAR(u.lane(100).right.line.front().x(), 500000.0, 1e-3);
  EXPECT_NEAR(u.lane(100).right.line.front().y(), 0.0, 1e-3);
  EXPECT_NEAR(u.lane(100).right.line.back().x() - 500000.0, 111.3 * 0.9996, 0.2);  // 0.001 deg at the equator
  core::LaneMapOptions mgrs;
  mgrs.frame = core::MapFrame::Mgrs;
  const core::LaneMap g = core::loadLaneMapFromString(xml, mgrs);
  EXPECT_EQ(g.report().frame_name.rfind("MGRS 32N", 0), 0u) << g.report().frame_name;
  EXPECT_NEAR(g.lane(100).right.line.front().x(), 0.0, 1e-3);  // 500 km is a square's west edge
  EXPECT_NEAR(g.lane(100).right.line.front().y(), 0.0, 1e-3);
  core::LaneMapOptions zone;
  zone.frame = core::MapFrame::Utm;
  zone.utm_zone = 31;  // forced: 6.5 deg E (zone 32) is 3.5 deg east of zone 31's central meridian
  const core::LaneMap z = core::loadLaneMapFromString(mapAt(6.5), zone);
  EXPECT_EQ(z.report().frame_name, "UTM 31N");
  EXPECT_NEAR(z.lane(100).right.line.front().x(), 500000.0 + 3.5 * 111319.5 * 0.9996, 2000.0);
  zone.utm_zone = 61;
  EXPECT_THROW(core::loadLaneMapFromString(xml, zone), core::InvalidArgument);
}

TEST(Loader, LocalXyIsUsedWhenLatLonAreZeroAndCanBeForced) {
  OsmBuilder b;
  b.lanelet(1, b.line({{100, 1.5}, {120, 1.5}}), b.line({{100, -1.5}, {120, -1.5}}));
  const core::LaneMap m = core::loadLaneMapFromString(b.xml());
  EXPECT_EQ(m.report().projection_used, core::Projection::LocalXY);
  EXPECT_NEAR(m.lane(1).centerline.front().x(), 100.0, 1e-9);
  core::LaneMapOptions opt;
  opt.projection = core::Projection::LatLon;
  EXPECT_THROW(core::loadLaneMapFromString(b.xml(), opt), core::MapLoadError);
}

// ------------------------------------------------------------------ loader: bad input

TEST(LoaderBadInput, FatalErrorsThrowMapLoadError) {
  EXPECT_THROW(core::loadLaneMap("/nonexistent/dir/map.osm"), core::MapLoadError);
  EXPECT_THROW(core::loadLaneMapFromString("<osm><node id='1' lat='1'"), core::MapLoadError);
  EXPECT_THROW(core::loadLaneMapFromString("<notosm/>"), core::MapLoadError);
  EXPECT_THROW(core::loadLaneMapFromString("<osm></osm>"), core::MapLoadError) << "no coordinates at all";
  EXPECT_THROW(core::loadLaneMapFromString("<osm><node id='1'/><node id='2'/></osm>"), core::MapLoadError);
  EXPECT_THROW(core::loadMapSource("builtin:no_such_map"), core::MapLoadError);
  try {
    core::loadLaneMap("/nonexistent/dir/map.osm");
  } catch (const core::MapLoadError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/dir/map.osm"), std::string::npos);
  }
}

TEST(LoaderBadInput, BadLaneletsAreSkippedAndNamedTheRestLoads) {
  OsmBuilder b;
  b.lanelet(1, b.line({{0, 1.5}, {20, 1.5}}), b.line({{0, -1.5}, {20, -1.5}}));  // good
  b.lanelet(2, 99999, b.line({{0, 5}, {20, 5}}));                                // missing way
  b.lanelet(3, b.way({b.node(0, 9)}), b.line({{0, 7}, {20, 7}}));                // bound with 1 point
  b.lanelet(4, b.way({b.node(0, 12), 424242}), b.line({{0, 10}, {20, 10}}));     // missing node
  b.lanelet(5, b.line({{0, 16}, {20, 13}}), b.line({{0, 13}, {20, 16}}));        // bow-tie
  b.lanelet(1, b.line({{0, 30}, {20, 30}}), b.line({{0, 27}, {20, 27}}));        // duplicate id
  b.raw(
      "<relation id=\"6\"><member type=\"way\" ref=\"10000\" role=\"left\"/><tag k=\"type\" "
      "v=\"lanelet\"/></relation>");
  b.raw(
      "<relation id=\"7\"><tag k=\"type\" v=\"regulatory_element\"/><tag k=\"subtype\" "
      "v=\"detection_area\"/></relation>");
  b.raw(
      "<relation id=\"8\"><tag k=\"type\" v=\"regulatory_element\"/><tag k=\"subtype\" "
      "v=\"detection_area\"/></relation>");
  b.raw(
      "<relation id=\"9\"><tag k=\"type\" v=\"regulatory_element\"/><tag k=\"subtype\" "
      "v=\"traffic_light\"/></relation>");
  const core::LaneMap m = core::loadLaneMapFromString(b.xml());
  ASSERT_EQ(m.size(), 1u);
  EXPECT_NE(m.find(1), nullptr);
  const core::LoadReport& r = m.report();
  EXPECT_EQ(r.lanelets_total, 7u);
  EXPECT_EQ(r.lanelets_loaded, 1u);
  EXPECT_EQ(std::set<int64_t>(r.lanelets_skipped.begin(), r.lanelets_skipped.end()),
            (std::set<int64_t>{1, 2, 3, 4, 5, 6}));
  auto message = [&r](int64_t id) {
    std::string all;
    for (const auto& i : r.issues)
      if (i.element == "lanelet" && i.id == id) all += i.message + "\n";
    return all;
  };
  EXPECT_NE(message(2).find("99999"), std::string::npos) << message(2);
  EXPECT_NE(message(3).find("fewer than 2"), std::string::npos) << message(3);
  EXPECT_NE(message(4).find("424242"), std::string::npos) << message(4);
  EXPECT_NE(message(5).find("not simple"), std::string::npos) << message(5);
  EXPECT_NE(message(1).find("duplicate"), std::string::npos) << message(1);
  EXPECT_NE(message(6).find("left"), std::string::npos) << message(6);
  int regelem_warnings = 0;
  for (const auto& i : r.issues) regelem_warnings += i.element == "regulatory_element" ? 1 : 0;
  EXPECT_EQ(regelem_warnings, 1) << "one warning per unknown regulatory element kind; traffic lights are known";
}

namespace {

// Two lanelets on eight nodes; node 6 (the right bound of lanelet 101) has latitude `bad_lat`.
std::string mapWithNode6Lat(const std::string& bad_lat) {
  std::ostringstream o;
  o << "<osm><geoReference lat=\"49.0\" lon=\"8.4\"/>";
  const double lats[] = {49.0, 49.0, 49.00003, 49.00003, 49.0001, 49.0001, 49.00013, 49.00013};
  const double lons[] = {8.4, 8.401, 8.4, 8.401, 8.4, 8.401, 8.4, 8.401};
  for (int i = 0; i < 8; ++i) {
    o << "<node id=\"" << i + 1 << "\" lat=\"" << (i == 5 ? bad_lat : std::to_string(lats[i])) << "\" lon=\"" << lons[i]
      << "\"/>";
  }
  o << "<way id=\"10\"><nd ref=\"3\"/><nd ref=\"4\"/></way><way id=\"11\"><nd ref=\"1\"/><nd ref=\"2\"/></way>"
       "<way id=\"12\"><nd ref=\"7\"/><nd ref=\"8\"/></way><way id=\"13\"><nd ref=\"5\"/><nd ref=\"6\"/></way>"
       "<relation id=\"100\"><member type=\"way\" ref=\"10\" role=\"left\"/><member type=\"way\" ref=\"11\" "
       "role=\"right\"/><tag k=\"type\" v=\"lanelet\"/></relation>"
       "<relation id=\"101\"><member type=\"way\" ref=\"12\" role=\"left\"/><member type=\"way\" ref=\"13\" "
       "role=\"right\"/><tag k=\"type\" v=\"lanelet\"/></relation></osm>";
  return o.str();
}

}  // namespace

// Numbers are parsed strictly, and a node far from the rest of the map is reported by id and skipped with what
// uses it, instead of making lanes thousands of kilometres long.
TEST(LoaderBadInput, MistypedCoordinatesAreNamedAndSkipped) {
  const auto map_with = mapWithNode6Lat;
  for (const std::string bad : {"12", "1,5", "12abc", "0", "-1", "nan", ""}) {
    SCOPED_TRACE("lat=\"" + bad + "\"");
    const core::LaneMap m = core::loadLaneMapFromString(map_with(bad));
    ASSERT_NE(m.find(100), nullptr) << "the good lanelet loads";
    EXPECT_EQ(m.find(101), nullptr) << "the lanelet using node 6 is skipped";
    bool node_named = false;
    for (const auto& i : m.report().issues)
      node_named |= i.element == "node" && i.id == 6 && i.severity == core::LoadIssue::Severity::Error;
    EXPECT_TRUE(node_named) << "node 6 is reported as an error";
    EXPECT_LT(m.lane(100).length(), 100.0);
    EXPECT_GT(m.report().count(core::LoadIssue::Severity::Error), 0u) << "not reported clean";
  }
}

// A digit changed in one latitude moves its node 55-111 km: within max_node_distance, but the way's step to its
// neighbour is far beyond max_way_segment, so the way and its lanelet are skipped, named with both nodes, instead of
// a lanelet a hundred kilometres long (resampled every 0.5 m: seconds and hundreds of MB; found by make fuzz).
TEST(LoaderBadInput, AWayStepLongerThanMaxWaySegmentIsNamedAndSkipped) {
  const auto map_with = mapWithNode6Lat;
  for (const std::string bad : {"50.0001", "49.5001", "49.0201"}) {  // 111 km, 55 km, 2.2 km off
    SCOPED_TRACE("lat=\"" + bad + "\"");
    const core::LaneMap m = core::loadLaneMapFromString(map_with(bad));
    ASSERT_NE(m.find(100), nullptr) << "the good lanelet loads";
    EXPECT_EQ(m.find(101), nullptr) << "the lanelet whose right bound jumps is skipped";
    bool named = false;
    for (const auto& i : m.report().issues) {
      named |= i.element == "lanelet" && i.id == 101 && i.message.find("nodes 5 and 6") != std::string::npos &&
               i.message.find("max_way_segment") != std::string::npos;
    }
    EXPECT_TRUE(named) << "lanelet 101 is reported with the way's two nodes and the limit";
  }
  // Within the limit the lanelet loads (a long straight step is legal): 0.0051 deg = 567 m.
  const core::LaneMap ok = core::loadLaneMapFromString(map_with("49.0052"));
  EXPECT_NE(ok.find(101), nullptr);
  core::LaneMapOptions strict;
  strict.max_way_segment = 100.0;  // the limit is an option
  EXPECT_EQ(core::loadLaneMapFromString(map_with("49.0052"), strict).find(101), nullptr);
}

TEST(LoaderBadInput, DirectoryDeviceAndOversizedFilesFailClearly) {
  try {
    core::loadLaneMap("/tmp");
    ADD_FAILURE() << "a directory loaded";
  } catch (const core::MapLoadError& e) {
    EXPECT_NE(std::string(e.what()).find("directory"), std::string::npos) << e.what();
  }
  core::LaneMapOptions small;
  small.max_file_bytes = 1 << 20;
  try {
    core::loadLaneMap("/dev/zero", small);  // would be read for ever without the bound
    ADD_FAILURE() << "/dev/zero loaded";
  } catch (const core::MapLoadError& e) {
    EXPECT_NE(std::string(e.what()).find("max_file_bytes"), std::string::npos) << e.what();
  }
  const std::string path = ::testing::TempDir() + "/ilg_big_map.osm";
  {
    std::ofstream out(path);
    out << "<osm>" << std::string(2 << 20, ' ') << "</osm>";
  }
  EXPECT_THROW(core::loadLaneMap(path, small), core::MapLoadError);
  std::remove(path.c_str());
}

// Lanelets on the same two ways are duplicates (reported, skipped), not crossing conflicts; many lanelets on one
// spot build in bounded time through the spatial index.
TEST(LoaderBadInput, DuplicateLaneletsAreReportedNotConflicts) {
  OsmBuilder b;
  const int64_t l = b.line({{0, 1.5}, {20, 1.5}}), r = b.line({{0, -1.5}, {20, -1.5}});
  for (int i = 0; i < 2000; ++i) b.lanelet(1 + i, l, r);
  const core::LaneMap m = core::loadLaneMapFromString(b.xml());
  ASSERT_EQ(m.size(), 1u);
  EXPECT_TRUE(m.relations(1).conflicts.empty());
  EXPECT_EQ(m.report().lanelets_skipped.size(), 1999u);
  bool named = false;
  for (const auto& i : m.report().issues) named |= i.id == 2 && i.message.find("duplicate") != std::string::npos;
  EXPECT_TRUE(named);
  // The same lanelet drawn twice with its own ways: the overlap is kept as a conflict and flagged as a duplicate.
  OsmBuilder c;
  c.lanelet(1, c.line({{0, 1.5}, {20, 1.5}}), c.line({{0, -1.5}, {20, -1.5}}));
  c.lanelet(2, c.line({{0, 1.5}, {20, 1.5}}), c.line({{0, -1.5}, {20, -1.5}}));
  const core::LaneMap twice = core::loadLaneMapFromString(c.xml());
  bool flagged = false;
  for (const auto& i : twice.report().issues) flagged |= i.message.find("same area") != std::string::npos;
  EXPECT_TRUE(flagged);
}

// right_of_way: the lane with the right_of_way role has priority over the yielding lane at their conflict, seen
// from either side; all_way_stop lanes are equal; traffic lights on both mark the conflict signalized.
TEST(LaneGraph, RightOfWayElementsGivePriority) {
  auto xml = [](const std::string& element) {
    OsmBuilder b;
    // Lane 1 along +x, lane 2 crossing it along +y, lane 3 crossing further on.
    b.lanelet(1, b.line({{0, 1.5}, {40, 1.5}}), b.line({{0, -1.5}, {40, -1.5}}),
              "<member type=\"relation\" ref=\"900\" role=\"regulatory_element\"/>");
    b.lanelet(2, b.line({{18.5, -20}, {18.5, 20}}), b.line({{21.5, -20}, {21.5, 20}}),
              "<member type=\"relation\" ref=\"900\" role=\"regulatory_element\"/>");
    b.lanelet(3, b.line({{33.5, -20}, {33.5, 20}}), b.line({{36.5, -20}, {36.5, 20}}));
    b.raw(element);
    return b.xml();
  };
  const core::LaneMap row = core::loadLaneMapFromString(
      xml("<relation id=\"900\"><tag k=\"type\" v=\"regulatory_element\"/><tag k=\"subtype\" v=\"right_of_way\"/>"
          "<member type=\"relation\" ref=\"1\" role=\"right_of_way\"/><member type=\"relation\" ref=\"2\" "
          "role=\"yield\"/></relation>"));
  ASSERT_NE(conflict(row, 1, 2), nullptr);
  EXPECT_EQ(conflict(row, 1, 2)->priority, core::ConflictPriority::ThisLane);
  EXPECT_EQ(conflict(row, 2, 1)->priority, core::ConflictPriority::OtherLane);
  ASSERT_NE(conflict(row, 1, 3), nullptr);
  EXPECT_EQ(conflict(row, 1, 3)->priority, core::ConflictPriority::Unknown) << "no element between 1 and 3";
  const core::LaneMap stop = core::loadLaneMapFromString(
      xml("<relation id=\"900\"><tag k=\"type\" v=\"regulatory_element\"/><tag k=\"subtype\" v=\"all_way_stop\"/>"
          "<member type=\"relation\" ref=\"1\" role=\"yield\"/><member type=\"relation\" ref=\"2\" "
          "role=\"yield\"/></relation>"));
  EXPECT_EQ(conflict(stop, 1, 2)->priority, core::ConflictPriority::Equal);
  EXPECT_EQ(conflict(stop, 2, 1)->priority, core::ConflictPriority::Equal);
  const core::LaneMap lights = core::loadLaneMapFromString(
      xml("<relation id=\"900\"><tag k=\"type\" v=\"regulatory_element\"/><tag k=\"subtype\" v=\"traffic_light\"/>"
          "</relation>"));
  EXPECT_TRUE(conflict(lights, 1, 2)->signalized);
  EXPECT_EQ(conflict(lights, 1, 2)->priority, core::ConflictPriority::Signalized);
  EXPECT_EQ(conflict(lights, 2, 1)->priority, core::ConflictPriority::Signalized);
  EXPECT_FALSE(conflict(lights, 1, 3)->signalized);
  EXPECT_EQ(conflict(lights, 1, 3)->priority, core::ConflictPriority::Unknown) << "lane 3 has no light";
  EXPECT_FALSE(conflict(lights, 1, 2)->priority_carried);
  // Lights go before signs: the same two lanes also in a right_of_way element are still signalized.
  const core::LaneMap both = core::loadLaneMapFromString(
      xml("<relation id=\"900\"><tag k=\"type\" v=\"regulatory_element\"/><tag k=\"subtype\" v=\"traffic_light\"/>"
          "</relation><relation id=\"901\"><tag k=\"type\" v=\"regulatory_element\"/><tag k=\"subtype\" "
          "v=\"right_of_way\"/><member type=\"relation\" ref=\"1\" role=\"right_of_way\"/><member "
          "type=\"relation\" ref=\"2\" role=\"yield\"/></relation>"));
  EXPECT_EQ(conflict(both, 1, 2)->priority, core::ConflictPriority::Signalized);
}

namespace {

// A junction whose elements name only the approach lanelets (ending at their stop lines): eastbound approach 1
// (x -40..0) continues as 11 through the junction (x 0..45, longer than the carry distance) and 12 beyond it
// (x 45..65); northbound approaches 2 (at x = 10) and 3 (at x = 55) end at y = -10 and continue as 21 and 31
// (y -10..10), crossing 11 and 12. relations: the regulatory elements (ids 900, 901).
std::string carriedJunctionXml(const std::string& relations, const std::string& member1, const std::string& member2,
                               const std::string& member3) {
  OsmBuilder b;
  const double w = 1.5;
  auto eastbound = [&](int64_t id, double x0, double x1, const std::string& extra) {
    b.lanelet(id, b.line({{x0, w}, {x1, w}}), b.line({{x0, -w}, {x1, -w}}), extra);
  };
  auto northbound = [&](int64_t id, double x, double y0, double y1, const std::string& extra) {
    b.lanelet(id, b.line({{x - w, y0}, {x - w, y1}}), b.line({{x + w, y0}, {x + w, y1}}), extra);
  };
  eastbound(1, -40, 0, member1);
  eastbound(11, 0, 45, "");
  eastbound(12, 45, 65, "");
  northbound(2, 10, -40, -10, member2);
  northbound(21, 10, -10, 10, "");
  northbound(3, 55, -40, -10, member3);
  northbound(31, 55, -10, 10, "");
  b.raw(relations);
  return b.xml();
}

std::string member(int64_t element) {
  return "<member type=\"relation\" ref=\"" + std::to_string(element) + "\" role=\"regulatory_element\"/>";
}

}  // namespace

// Right of way carried along: the elements name the approach lanelets; the conflicts are between their successors
// inside the junction, which inherit the approach lane's roles up to priority_carry_distance from its end.
TEST(LaneGraph, RightOfWayIsCarriedFromTheApproachToTheJunction) {
  const std::string rules =
      "<relation id=\"900\"><tag k=\"type\" v=\"regulatory_element\"/><tag k=\"subtype\" v=\"right_of_way\"/>"
      "<member type=\"relation\" ref=\"1\" role=\"right_of_way\"/><member type=\"relation\" ref=\"2\" "
      "role=\"yield\"/><member type=\"relation\" ref=\"3\" role=\"yield\"/></relation>";
  const std::string xml = carriedJunctionXml(rules, member(900), member(900), member(900));
  const core::LaneMap m = core::loadLaneMapFromString(xml);
  ASSERT_TRUE(hasSuccessor(m, 1, 11));
  ASSERT_TRUE(hasSuccessor(m, 2, 21));
  ASSERT_NE(conflict(m, 11, 21), nullptr);
  EXPECT_EQ(conflict(m, 11, 21)->priority, core::ConflictPriority::ThisLane) << "carried from 1 and 2";
  EXPECT_EQ(conflict(m, 21, 11)->priority, core::ConflictPriority::OtherLane);
  EXPECT_TRUE(conflict(m, 11, 21)->priority_carried);
  EXPECT_TRUE(conflict(m, 21, 11)->priority_carried);
  // 12 starts 45 m after the named lane 1 ends (beyond the 40 m default): it inherits nothing, 31 does.
  ASSERT_NE(conflict(m, 12, 31), nullptr);
  EXPECT_EQ(conflict(m, 12, 31)->priority, core::ConflictPriority::Unknown) << "beyond the carry distance";
  EXPECT_FALSE(conflict(m, 12, 31)->priority_carried);
  core::LaneMapOptions far;
  far.graph.priority_carry_distance = 50.0;
  EXPECT_EQ(conflict(core::loadLaneMapFromString(xml, far), 12, 31)->priority, core::ConflictPriority::ThisLane);
  core::LaneMapOptions off;
  off.graph.priority_carry_distance = 0.0;
  const core::LaneMap none = core::loadLaneMapFromString(xml, off);
  EXPECT_EQ(conflict(none, 11, 21)->priority, core::ConflictPriority::Unknown) << "carrying off";
  // An all-way stop naming the approaches is carried to both lanes inside the junction.
  const std::string stop_rule =
      "<relation id=\"901\"><tag k=\"type\" v=\"regulatory_element\"/><tag k=\"subtype\" v=\"all_way_stop\"/>"
      "</relation>";
  const core::LaneMap stop = core::loadLaneMapFromString(carriedJunctionXml(stop_rule, member(901), member(901), ""));
  EXPECT_EQ(conflict(stop, 11, 21)->priority, core::ConflictPriority::Equal) << "all-way stop carried to both";
  EXPECT_TRUE(conflict(stop, 11, 21)->priority_carried);
}

// A lane an element names keeps its own roles (nothing carried into it), and a lane whose predecessors disagree
// inherits nothing.
TEST(LaneGraph, CarriedRightOfWayStopsAtNamedLanesAndDisagreement) {
  OsmBuilder b;
  const double w = 1.5;
  // Approach 1 (right_of_way) -> 11 through the junction; approach 2 (yield) -> 21, which a traffic light names.
  b.lanelet(1, b.line({{-40, w}, {0, w}}), b.line({{-40, -w}, {0, -w}}), member(900));
  b.lanelet(11, b.line({{0, w}, {30, w}}), b.line({{0, -w}, {30, -w}}));
  b.lanelet(2, b.line({{10 - w, -40}, {10 - w, -10}}), b.line({{10 + w, -40}, {10 + w, -10}}), member(900));
  b.lanelet(21, b.line({{10 - w, -10}, {10 - w, 10}}), b.line({{10 + w, -10}, {10 + w, 10}}), member(902));
  // Approaches 4 (right_of_way) and 5 (yield) end on the same edge (a merge before the junction) -> 41 crossing
  // 11 at x = 25: 41 has two predecessors that disagree.
  const int64_t el = b.node(25 - w, -10), er = b.node(25 + w, -10);
  b.lanelet(4, b.way({b.node(25 - w, -40), el}), b.way({b.node(25 + w, -40), er}), member(900));
  b.lanelet(5, b.way({b.node(5, -35), el}), b.way({b.node(8, -36), er}), member(900));
  b.lanelet(41, b.way({el, b.node(25 - w, 10)}), b.way({er, b.node(25 + w, 10)}));
  b.raw(
      "<relation id=\"900\"><tag k=\"type\" v=\"regulatory_element\"/><tag k=\"subtype\" v=\"right_of_way\"/>"
      "<member type=\"relation\" ref=\"1\" role=\"right_of_way\"/><member type=\"relation\" ref=\"4\" "
      "role=\"right_of_way\"/><member type=\"relation\" ref=\"2\" role=\"yield\"/><member type=\"relation\" "
      "ref=\"5\" role=\"yield\"/></relation><relation id=\"902\"><tag k=\"type\" v=\"regulatory_element\"/>"
      "<tag k=\"subtype\" v=\"traffic_light\"/></relation>");
  const core::LaneMap m = core::loadLaneMapFromString(b.xml());
  ASSERT_TRUE(hasSuccessor(m, 4, 41) && hasSuccessor(m, 5, 41));
  ASSERT_NE(conflict(m, 11, 21), nullptr);
  EXPECT_EQ(conflict(m, 11, 21)->priority, core::ConflictPriority::Unknown) << "21 is named (light): not carried";
  ASSERT_NE(conflict(m, 11, 41), nullptr);
  EXPECT_EQ(conflict(m, 11, 41)->priority, core::ConflictPriority::Unknown) << "41's predecessors disagree";
}

// Traffic lights at the stop lines: the lanes inside the junction inherit them, their conflict is signalized.
TEST(LaneGraph, TrafficLightsAreCarriedIntoTheJunctionAndSignalized) {
  const std::string lights =
      "<relation id=\"900\"><tag k=\"type\" v=\"regulatory_element\"/><tag k=\"subtype\" v=\"traffic_light\"/>"
      "</relation>";
  const core::LaneMap m = core::loadLaneMapFromString(carriedJunctionXml(lights, member(900), member(900), ""));
  ASSERT_NE(conflict(m, 11, 21), nullptr);
  EXPECT_EQ(conflict(m, 11, 21)->priority, core::ConflictPriority::Signalized);
  EXPECT_TRUE(conflict(m, 11, 21)->signalized);
  EXPECT_TRUE(conflict(m, 11, 21)->priority_carried);
  EXPECT_EQ(conflict(m, 12, 31)->priority, core::ConflictPriority::Unknown) << "approach 3 has no light";
  EXPECT_STREQ(core::toString(core::ConflictPriority::Signalized), "signalized");
}

// Opposite-direction relations: a two-way lanelet's two lanes are each other's reverse; lanes sharing their left
// way in opposite directions are oncoming neighbours, with the permission to cross into the other.
TEST(LaneGraph, OncomingAndReverseLanes) {
  OsmBuilder b;
  const int64_t centre = b.line({{0, 0}, {40, 0}}, "line_thin", "dashed");
  b.lanelet(1, centre, b.line({{0, -3}, {40, -3}}));  // eastbound, left bound the centre line
  b.lanelet(2, centre, b.line({{40, 3}, {0, 3}}));    // westbound: its left bound is the centre line inverted
  b.lanelet(3, b.line({{0, 10}, {40, 10}}), b.line({{0, 7}, {40, 7}}), "<tag k=\"one_way\" v=\"no\"/>");
  const core::LaneMap m = core::loadLaneMapFromString(b.xml());
  ASSERT_NE(m.find(2), nullptr);
  EXPECT_TRUE(m.lane(2).left.inverted);
  EXPECT_NEAR(std::abs(m.lane(2).centerline.headingAt(5.0)), M_PI, 1e-9);
  ASSERT_TRUE(m.relations(1).oncoming_left.has_value());
  EXPECT_EQ(m.relations(1).oncoming_left->id, 2);
  EXPECT_TRUE(m.relations(1).oncoming_left->lane_change_allowed) << "dashed centre line";
  ASSERT_TRUE(m.relations(2).oncoming_left.has_value());
  EXPECT_EQ(m.relations(2).oncoming_left->id, 1);
  EXPECT_FALSE(m.relations(1).left.has_value()) << "not a same-direction neighbour";
  EXPECT_EQ(m.relations(3).reverse, std::optional<LaneId>(-3));
  EXPECT_EQ(m.relations(-3).reverse, std::optional<LaneId>(3));
  EXPECT_EQ(conflict(m, 3, -3), nullptr) << "related as reverse lanes, not a conflict";
}

// ------------------------------------------------------------------ routing

TEST(Routing, ShortestRouteWithLaneChangesAndFailures) {
  const core::LaneMap m = core::loadLaneMapFromString(junctionXml());
  core::RouteFailure why;
  auto r = core::planRoute(m, 1, 3, {}, 10.0, &why);
  ASSERT_TRUE(r.has_value()) << why.reason;
  EXPECT_EQ(r->laneIds(), (std::vector<LaneId>{1, 2, 3}));
  EXPECT_NEAR(r->length, 40.0 + 50.0 + 50.0, 0.1);
  EXPECT_EQ(r->lane_changes, 0);
  auto to_left = core::planRoute(m, 2, 4);
  ASSERT_TRUE(to_left.has_value());
  EXPECT_EQ(to_left->steps.back().via, core::Transition::ChangeLeft);
  EXPECT_EQ(to_left->lane_changes, 1);
  EXPECT_FALSE(core::planRoute(m, 2, 5, {}, 0.0, &why).has_value()) << "solid line";
  EXPECT_NE(why.reason.find("no route"), std::string::npos);
  EXPECT_FALSE(core::planRoute(m, 3, 1, {}, 0.0, &why).has_value()) << "goal behind";
  EXPECT_FALSE(core::planRoute(m, 12345, 1, {}, 0.0, &why).has_value());
  EXPECT_NE(why.reason.find("12345"), std::string::npos);
  core::RoutingOptions negative;
  negative.lane_change_penalty = -1.0;  // a negative cycle: Dijkstra would never end
  EXPECT_THROW(core::planRoute(m, 2, 4, negative), core::InvalidArgument);
  negative.lane_change_penalty = std::nan("");
  EXPECT_THROW(core::planRoute(m, 2, 4, negative), core::InvalidArgument);
  // A route handed over as lane ids: checked for connectivity, the first break named.
  core::RouteFailure gap;
  const auto given = core::routeFromLanes(m, {1, 2, 4}, {}, 0.0, &gap);
  ASSERT_TRUE(given.has_value()) << gap.reason;
  EXPECT_EQ(given->steps[1].via, core::Transition::Follow);
  EXPECT_EQ(given->steps[2].via, core::Transition::ChangeLeft);
  EXPECT_EQ(given->lane_changes, 1);
  EXPECT_FALSE(core::routeFromLanes(m, {1, 3}, {}, 0.0, &gap).has_value());
  EXPECT_NE(gap.reason.find("between lane 1 and lane 3"), std::string::npos) << gap.reason;
  EXPECT_FALSE(core::routeFromLanes(m, {2, 5}, {}, 0.0, &gap).has_value()) << "solid line: no lane change";
  EXPECT_FALSE(core::routeFromLanes(m, {1, 777}, {}, 0.0, &gap).has_value());
  EXPECT_NE(gap.reason.find("777"), std::string::npos) << gap.reason;
  EXPECT_FALSE(core::routeFromLanes(m, {}, {}, 0.0, &gap).has_value());
  const auto planned = core::planRoute(m, 1, 4);
  ASSERT_TRUE(planned.has_value());
  const auto same = core::routeFromLanes(m, planned->laneIds());
  ASSERT_TRUE(same.has_value());
  EXPECT_NEAR(same->cost, planned->cost, 1e-9);
  EXPECT_NEAR(same->length, planned->length, 1e-9);
  auto single = core::planRoute(m, 2, 2);
  ASSERT_TRUE(single.has_value());
  EXPECT_EQ(single->steps.size(), 1u);
  EXPECT_EQ(core::locateOnRoute(m, *r, {60, 0}, 0.0).value_or(99), 2u);
  core::Route followed = *r;
  ASSERT_TRUE(core::advanceRoute(m, followed, {60, 0}, 0.0));
  EXPECT_EQ(followed.laneIds(), (std::vector<LaneId>{3}));
  EXPECT_EQ(followed.steps.front().via, core::Transition::Start);
  EXPECT_NEAR(followed.start_s, 10.0, 0.05);
  EXPECT_FALSE(core::advanceRoute(m, followed, {25, 20}, M_PI / 2)) << "off the route";
  EXPECT_EQ(followed.laneIds(), (std::vector<LaneId>{3})) << "left unchanged";
  EXPECT_FALSE(core::locateOnRoute(m, *r, {25, 20}, M_PI / 2).has_value());
}

namespace {

// A two-lane two-way road in three 100 m segments: eastbound E1 (x 0..100), E3 (200..300) at y in [-3.5, 0],
// westbound W1 (100..0), W2 (200..100), W3 (300..200) at y in [0, 3.5]. The eastbound lane of the middle segment
// is closed (not in the map). Each centre line is shared (the eastbound lane's left bound, the westbound lane's
// left bound inverted) and has the subtype given.
std::string twoWayRoadXml(const std::string& centre1, const std::string& centre3) {
  OsmBuilder b;
  const int64_t c1 = b.line({{0, 0}, {50, 0}, {100, 0}}, "line_thin", centre1);
  const int64_t c2 = b.line({{100, 0}, {150, 0}, {200, 0}}, "line_thin", "solid");
  const int64_t c3 = b.line({{200, 0}, {250, 0}, {300, 0}}, "line_thin", centre3);
  b.lanelet(1, c1, b.line({{0, -3.5}, {100, -3.5}}, "curbstone", "high"));
  b.lanelet(3, c3, b.line({{200, -3.5}, {300, -3.5}}, "curbstone", "high"));
  b.lanelet(101, c1, b.line({{100, 3.5}, {0, 3.5}}, "curbstone", "high"));
  b.lanelet(102, c2, b.line({{200, 3.5}, {100, 3.5}}, "curbstone", "high"));
  b.lanelet(103, c3, b.line({{300, 3.5}, {200, 3.5}}, "curbstone", "high"));
  return b.xml();
}

}  // namespace

// Routing through the oncoming lane: a lane change against traffic (its own penalty, off by default) where the
// centre line permits it, the oncoming lanes driven against their direction (onto their predecessors), and back.
TEST(Routing, OncomingLaneIsUsedOnlyWithItsPenaltyAndWhereTheLinePermits) {
  const core::LaneMap m = core::loadLaneMapFromString(twoWayRoadXml("dashed", "dashed"));
  ASSERT_TRUE(m.relations(1).oncoming_left.has_value());
  ASSERT_TRUE(hasSuccessor(m, 103, 102) && hasSuccessor(m, 102, 101));
  core::RouteFailure why;
  EXPECT_FALSE(core::planRoute(m, 1, 3, {}, 0.0, &why).has_value()) << "oncoming lanes are off by default";
  core::RoutingOptions overtake;
  overtake.oncoming_lane_change_penalty = 100.0;
  const auto r = core::planRoute(m, 1, 3, overtake, 20.0, &why);
  ASSERT_TRUE(r.has_value()) << why.reason;
  EXPECT_EQ(r->laneIds(), (std::vector<LaneId>{1, 101, 102, 103, 3}));
  const std::vector<core::Transition> via{core::Transition::Start, core::Transition::ChangeOncoming,
                                          core::Transition::FollowOncoming, core::Transition::FollowOncoming,
                                          core::Transition::ReturnFromOncoming};
  for (std::size_t i = 0; i < via.size(); ++i) EXPECT_EQ(r->steps[i].via, via[i]) << "step " << i;
  EXPECT_EQ(r->lane_changes, 2);
  // Cost: the oncoming penalty, W1 and W2 driven, the return's penalty (W3 is left at once).
  EXPECT_NEAR(r->cost, 100.0 + 100.0 + 100.0 + 30.0, 0.5);
  EXPECT_TRUE(core::drivenAgainst(r->steps[1].via) && core::drivenAgainst(r->steps[3].via));
  EXPECT_FALSE(core::drivenAgainst(r->steps[4].via));
  EXPECT_TRUE(core::isLaneChange(core::Transition::ReturnFromOncoming));
  EXPECT_STREQ(core::toString(core::Transition::ChangeOncoming), "change_oncoming");
  // The same route handed over as lane ids; a break inside the oncoming stretch is named.
  const auto given = core::routeFromLanes(m, {1, 101, 102, 103, 3}, overtake, 20.0, &why);
  ASSERT_TRUE(given.has_value()) << why.reason;
  EXPECT_NEAR(given->cost, r->cost, 1e-6);
  EXPECT_EQ(given->steps[2].via, core::Transition::FollowOncoming);
  EXPECT_FALSE(core::routeFromLanes(m, {1, 101, 3}, overtake, 0.0, &why).has_value());
  EXPECT_NE(why.reason.find("against traffic"), std::string::npos) << why.reason;
  // Following the route on the oncoming lane: the ego heads east on a westbound lane.
  EXPECT_EQ(core::locateOnRoute(m, *r, {50, 1.75}, 0.0).value_or(99), 1u);
  EXPECT_FALSE(core::locateOnRoute(m, *r, {50, 1.75}, M_PI).has_value()) << "with traffic: not this route";
  core::Route followed = *r;
  ASSERT_TRUE(core::advanceRoute(m, followed, {150, 1.75}, 0.0));
  EXPECT_EQ(followed.laneIds(), (std::vector<LaneId>{102, 103, 3}));
  EXPECT_EQ(followed.steps.front().via, core::Transition::FollowOncoming) << "still driven against traffic";
  core::RoutingOptions bad = overtake;
  bad.oncoming_lane_change_penalty = -5.0;
  EXPECT_THROW(core::planRoute(m, 1, 3, bad), core::InvalidArgument);
  // A solid centre line where the overtaking would start, or where it would end: no crossing, no route.
  for (const auto& lines : {std::make_pair("solid", "dashed"), std::make_pair("dashed", "solid")}) {
    const core::LaneMap solid = core::loadLaneMapFromString(twoWayRoadXml(lines.first, lines.second));
    EXPECT_FALSE(core::planRoute(solid, 1, 3, overtake).has_value()) << lines.first << "/" << lines.second;
    EXPECT_FALSE(core::routeFromLanes(solid, {1, 101, 102, 103, 3}, overtake).has_value());
  }
  // One-sided lines: dashed_solid lets the lane on the way's left (the westbound one) cross, not the eastbound.
  const core::LaneMap one_sided = core::loadLaneMapFromString(twoWayRoadXml("dashed_solid", "dashed"));
  EXPECT_FALSE(one_sided.relations(1).oncoming_left->lane_change_allowed);
  EXPECT_TRUE(one_sided.relations(101).oncoming_left->lane_change_allowed);
  EXPECT_FALSE(core::planRoute(one_sided, 1, 3, overtake).has_value());
}

// ------------------------------------------------------------------ the generated case-study maps

TEST(CaseStudyMaps, TIntersectionRelations) {
  namespace t = core::case_study::t_intersection;
  const core::LaneMap m = core::loadMapSource("builtin:t_intersection");
  EXPECT_TRUE(m.report().issues.empty());
  EXPECT_TRUE(hasSuccessor(m, t::kRightTurnLane, t::kRightTurnConnector));
  EXPECT_TRUE(hasSuccessor(m, t::kRightTurnConnector, t::kEastboundEast));
  EXPECT_TRUE(hasSuccessor(m, t::kApproach, t::kRightTurnLaneEntry));
  EXPECT_TRUE(hasSuccessor(m, t::kApproach, t::kLeftTurnTaper));
  // Solid line between the two turn lanes: neighbours, no lane change.
  ASSERT_TRUE(m.relations(t::kRightTurnLane).left.has_value());
  EXPECT_EQ(m.relations(t::kRightTurnLane).left->id, t::kLeftTurnLane);
  EXPECT_FALSE(m.laneChangeAllowed(t::kRightTurnLane, t::kLeftTurnLane));
  const core::Conflict* merge = conflict(m, t::kRightTurnConnector, t::kEastboundJunction);
  ASSERT_NE(merge, nullptr);
  EXPECT_EQ(merge->type, core::ConflictType::Merging);
  const core::Conflict* cross = conflict(m, t::kLeftTurnConnector, t::kEastboundJunction);
  ASSERT_NE(cross, nullptr);
  EXPECT_EQ(cross->type, core::ConflictType::Crossing);
  const core::Conflict* div = conflict(m, t::kEastboundToStem, t::kEastboundJunction);
  ASSERT_NE(div, nullptr);
  EXPECT_EQ(div->type, core::ConflictType::Diverging);
  EXPECT_EQ(conflict(m, t::kRightTurnConnector, t::kLeftTurnConnector), nullptr);
  const auto demo = core::caseStudyDemo(core::CaseStudy::TIntersection);
  const auto start = m.matchPose({demo.x, demo.y}, demo.yaw);
  ASSERT_TRUE(start.has_value());
  EXPECT_EQ(start->lane, demo.start_lanelet_id);
  auto r = core::planRoute(m, start->lane, demo.goal_lanelet_id, {}, start->s);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->laneIds(), (std::vector<LaneId>{t::kRightTurnLane, t::kRightTurnConnector, t::kEastboundEast}));
  expectSymmetric(m);
}

TEST(CaseStudyMaps, OvertakingAndRoundabout) {
  namespace o = core::case_study::overtaking;
  namespace ra = core::case_study::roundabout;
  const core::LaneMap ov = core::loadMapSource("builtin:overtaking");
  for (int i = 0; i < o::kSegmentCount; ++i) {
    EXPECT_TRUE(ov.laneChangeAllowed(o::kMiddleLane[i], o::kLeftLane[i]));
    EXPECT_TRUE(ov.laneChangeAllowed(o::kMiddleLane[i], o::kRightLane[i]));
    EXPECT_FALSE(ov.relations(o::kLeftLane[i]).left.has_value());
    if (i + 1 < o::kSegmentCount) {
      EXPECT_TRUE(hasSuccessor(ov, o::kMiddleLane[i], o::kMiddleLane[i + 1]));
    }
  }
  auto r = core::planRoute(ov, o::kRightLane[0], o::kLeftLane[4]);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->lane_changes, 2);
  expectSymmetric(ov);

  const core::LaneMap rb = core::loadMapSource("builtin:roundabout");
  for (int i = 0; i < ra::kArmCount; ++i) {
    int merges = 0;
    for (const auto& c : rb.relations(ra::kEntryConnector[i]).conflicts) {
      merges += c.type == core::ConflictType::Merging ? 1 : 0;
      EXPECT_NE(c.type, core::ConflictType::Crossing);
    }
    EXPECT_EQ(merges, 1) << "entry " << ra::kEntryConnector[i] << " merges into the outer ring";
  }
  for (int i = 0; i < ra::kRingSegmentCount; ++i) {
    EXPECT_TRUE(rb.laneChangeAllowed(ra::kOuterRing[i], ra::kInnerRing[i]));
  }
  const auto demo = core::caseStudyDemo(core::CaseStudy::Roundabout);
  auto rr = core::planRoute(rb, demo.start_lanelet_id, demo.goal_lanelet_id);
  ASSERT_TRUE(rr.has_value());
  EXPECT_GE(rr->steps.size(), 5u);
  expectSymmetric(rb);
}

// ------------------------------------------------------------------ the real maps in ../shared/data/maps

namespace {
std::string sharedMaps() {
#ifdef ILG_SHARED_DATA_DIR
  return std::string(ILG_SHARED_DATA_DIR) + "/maps";
#else
  return "../shared/data/maps";
#endif
}

std::set<int64_t> laneletIdsInFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  std::set<int64_t> ids;
  // A relation's id attribute, then (within the same relation) the lanelet type tag.
  const std::regex rel(R"(<relation\s+id=['"](-?\d+)['"][^>]*>([\s\S]*?)</relation>)");
  const std::regex lanelet_tag(R"(k=['"]type['"]\s+v=['"]lanelet['"])");
  for (auto it = std::sregex_iterator(text.begin(), text.end(), rel); it != std::sregex_iterator(); ++it) {
    if (std::regex_search((*it)[2].str(), lanelet_tag)) ids.insert(std::stoll((*it)[1].str()));
  }
  return ids;
}
}  // namespace

class RealMaps : public ::testing::TestWithParam<std::string> {};

TEST_P(RealMaps, EveryLaneletAccountedForGeometryFiniteRelationsSymmetric) {
  const std::string path = sharedMaps() + "/" + GetParam();
  if (!std::ifstream(path).good()) GTEST_SKIP() << "shared data not present: " << path;
  const core::LaneMap m = core::loadLaneMap(path);
  const std::set<int64_t> in_file = laneletIdsInFile(path);
  ASSERT_FALSE(in_file.empty());
  std::set<int64_t> seen(m.report().lanelets_skipped.begin(), m.report().lanelets_skipped.end());
  for (const core::Lane& l : m.lanes()) seen.insert(l.lanelet_id);
  EXPECT_EQ(seen, in_file) << "every lanelet is loaded or reported";
  EXPECT_EQ(m.report().lanelets_total, in_file.size());
  for (const core::Lane& l : m.lanes()) {
    EXPECT_GT(l.length(), 0.0) << l.id;
    for (const auto& p : l.centerline.points()) ASSERT_TRUE(p.allFinite()) << l.id;
    for (double w : l.width) ASSERT_TRUE(std::isfinite(w)) << l.id;
    for (double z : l.left.z) ASSERT_TRUE(std::isfinite(z)) << l.id;
  }
  expectSymmetric(m);
  // Plenty of vehicle lanes are connected: the graph is not empty.
  std::size_t linked = 0;
  for (const core::Lane& l : m.lanes()) linked += m.relations(l.id).successors.empty() ? 0 : 1;
  EXPECT_GT(linked, m.size() / 3);
  std::printf("[ info ] %s: %zu lanelets, %zu lanes, %zu skipped, %zu issues, %zu lanes with successors\n",
              GetParam().c_str(), in_file.size(), m.size(), m.report().lanelets_skipped.size(),
              m.report().issues.size(), linked);
}

INSTANTIATE_TEST_SUITE_P(SharedData, RealMaps,
                         ::testing::Values("lanelet2_mapping_example_karlsruhe.osm", "kashiwanoha_lanelet2_map.osm",
                                           "ss2v2_four_track_highway_lanelet2_map.osm",
                                           "autoware_core_vm03_right_hand_intersection.osm"),
                         [](const auto& info) {
                           std::string n = info.param.substr(0, info.param.find('.'));
                           for (char& c : n)
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           return n;
                         });

TEST(RealMapsRouting, KarlsruheRoutesExist) {
  const std::string path = sharedMaps() + "/lanelet2_mapping_example_karlsruhe.osm";
  if (!std::ifstream(path).good()) GTEST_SKIP() << "shared data not present: " << path;
  const core::LaneMap m = core::loadLaneMap(path);
  std::vector<LaneId> vehicle;
  for (const auto& l : m.lanes())
    if (l.vehicle) vehicle.push_back(l.id);
  int found = 0, tried = 0;
  for (std::size_t i = 0; i < vehicle.size(); i += 7) {
    for (std::size_t j = 3; j < vehicle.size(); j += 11) {
      ++tried;
      auto r = core::planRoute(m, vehicle[i], vehicle[j]);
      if (!r) continue;
      ++found;
      // A route is connected: each step follows or changes lane from the previous one.
      for (std::size_t k = 1; k < r->steps.size(); ++k) {
        const auto& rel = m.relations(r->steps[k - 1].lane);
        const LaneId cur = r->steps[k].lane;
        const bool ok = r->steps[k].via == core::Transition::Follow
                            ? std::find(rel.successors.begin(), rel.successors.end(), cur) != rel.successors.end()
                            : m.laneChangeAllowed(r->steps[k - 1].lane, cur);
        ASSERT_TRUE(ok) << "step " << k << " of route " << vehicle[i] << " -> " << vehicle[j];
      }
    }
  }
  // Which of these pairs connect is checked pair by pair against Lanelet2's own routing graph in
  // lanelet2_agreement_test; here, only that routes are found and every one is connected.
  EXPECT_GT(found, 50) << "of " << tried;
  std::printf("[ info ] Karlsruhe: %d of %d lane pairs connect\n", found, tried);
}

// ------------------------------------------------------------------ vulnerable road users' lanes (issue 17)

namespace {

// A street (eastbound 1: y in [-3.5, 0], westbound 2: y in [0, 3.5], x 0 -> 40) with, written in code:
// a crosswalk 10 (x in [18, 22], y -5 -> 5) fed by a walkway ramp 11 (y -9 -> -5, sharing the crosswalk's start
// nodes) and one 12 off it (y 5 -> 9); a cycle lane 20 (bicycle_lane, y in [-5, -3.5], x 0 -> 40) continued by 21
// (x 40 -> 60); a right turn 3 from the eastbound lane's end across the cycle lane's continuation 21 (into a side
// street to the south, x in [44, 47.5]); a crosswalk 13 tagged one_way=yes (x in [30, 34]); participant-tagged
// lanelets 30-33 north of the street (y 20..40, not touching it).
struct VruFixture {
  std::string xml;
  std::string xml_without_vru;  // the same street without any VRU lanelet
};

VruFixture vruXml() {
  VruFixture f;
  for (int with_vru = 0; with_vru < 2; ++with_vru) {
    OsmBuilder b;
    const int64_t c0 = b.node(0, 0), c40 = b.node(40, 0), s0 = b.node(0, -3.5), s40 = b.node(40, -3.5);
    const int64_t n0 = b.node(0, 3.5), n40 = b.node(40, 3.5);
    const int64_t centre_e = b.way({c0, c40}), centre_w = b.way({c40, c0});
    const int64_t south = b.way({s0, s40});
    b.lanelet(1, centre_e, south);
    b.lanelet(2, centre_w, b.way({n40, n0}, "curbstone", "high"));
    // The right turn: from the eastbound lane's end edge (40, 0)/(40, -3.5) down to y = -12 at x in [44, 47.5].
    std::vector<int64_t> tl{c40}, tr{s40};
    for (int k = 1; k <= 8; ++k) {
      const double a = M_PI / 2 * k / 8;  // quarter ellipses around the corner
      tl.push_back(b.node(40 + 7.5 * std::sin(a), -12 + 12 * std::cos(a)));
      tr.push_back(b.node(40 + 4.0 * std::sin(a), -12 + 8.5 * std::cos(a)));
    }
    b.lanelet(3, b.way(tl, "virtual", ""), b.way(tr, "curbstone", "high"));
    if (with_vru) {
      const int64_t k0 = b.node(0, -5), k40 = b.node(40, -5), k60 = b.node(60, -5), s60 = b.node(60, -3.5);
      b.lanelet(20, south, b.way({k0, k40}, "curbstone", "low"), "", "bicycle_lane");
      b.lanelet(21, b.way({s40, s60}, "line_thin", "dashed"), b.way({k40, k60}, "line_thin", "dashed"), "",
                "bicycle_lane");
      const int64_t a = b.node(18, -5), bb = b.node(22, -5), c = b.node(18, 5), d = b.node(22, 5);
      b.lanelet(10, b.way({a, c}, "pedestrian_marking", ""), b.way({bb, d}, "pedestrian_marking", ""), "", "crosswalk");
      b.lanelet(11, b.way({b.node(18, -9), a}, "curbstone", "low"), b.way({b.node(22, -9), bb}, "curbstone", "low"), "",
                "walkway");
      b.lanelet(12, b.way({c, b.node(18, 9)}, "curbstone", "low"), b.way({d, b.node(22, 9)}, "curbstone", "low"), "",
                "walkway");
      b.lanelet(13, b.line({{30, -3.5}, {30, 3.5}}, "pedestrian_marking", ""),
                b.line({{34, -3.5}, {34, 3.5}}, "pedestrian_marking", ""), "<tag k=\"one_way\" v=\"yes\"/>",
                "crosswalk");
      // Participant tags override the subtype (Lanelet2): a road for pedestrians only, one for bicycles only, a
      // shared walkway, and a cycle lane that may be ridden both ways.
      b.lanelet(30, b.line({{0, 23}, {20, 23}}), b.line({{0, 20}, {20, 20}}),
                "<tag k=\"participant:pedestrian\" v=\"yes\"/>");
      b.lanelet(31, b.line({{0, 28}, {20, 28}}), b.line({{0, 25}, {20, 25}}),
                "<tag k=\"participant:bicycle\" v=\"yes\"/>");
      b.lanelet(32, b.line({{0, 33}, {20, 33}}), b.line({{0, 30}, {20, 30}}), "", "shared_walkway");
      b.lanelet(33, b.line({{0, 38}, {20, 38}}), b.line({{0, 35}, {20, 35}}), "<tag k=\"one_way\" v=\"no\"/>",
                "bicycle_lane");
    }
    (with_vru ? f.xml : f.xml_without_vru) = b.xml();
  }
  return f;
}

}  // namespace

TEST(VruLanes, ParticipantsAsLanelet2ReadsThem) {
  const core::LaneMap m = core::loadLaneMapFromString(vruXml().xml);
  using core::kParticipantBicycle;
  using core::kParticipantPedestrian;
  using core::kParticipantVehicle;
  EXPECT_EQ(m.lane(1).participants, kParticipantVehicle);
  EXPECT_TRUE(m.lane(1).vehicle);
  EXPECT_FALSE(m.lane(1).vru());
  // A crosswalk and a walkway are walked both ways (the reverse lane -id); a cycle lane is ridden one way.
  for (LaneId id : {10, -10, 11, -11, 12, -12}) {
    ASSERT_NE(m.find(id), nullptr) << id;
    EXPECT_EQ(m.lane(id).participants, kParticipantPedestrian) << id;
    EXPECT_TRUE(m.lane(id).vru()) << id;
    EXPECT_FALSE(m.lane(id).vehicle) << id;
    EXPECT_FALSE(m.lane(id).one_way) << id;
    EXPECT_EQ(m.relations(id).reverse, -id) << id;
  }
  EXPECT_EQ(m.lane(20).participants, kParticipantBicycle);
  EXPECT_TRUE(m.lane(20).one_way);
  EXPECT_EQ(m.find(-20), nullptr) << "a cycle lane is one way unless tagged";
  EXPECT_FALSE(m.relations(20).reverse.has_value());
  // A crosswalk tagged one_way=yes (Autoware writes it on every lanelet) is still crossed from both kerbs.
  ASSERT_NE(m.find(-13), nullptr);
  EXPECT_EQ(m.lane(-13).participants, kParticipantPedestrian);
  // participant:pedestrian=yes on a road: pedestrians only (both ways); participant:bicycle=yes: bicycles, one way.
  EXPECT_EQ(m.lane(30).participants, kParticipantPedestrian);
  EXPECT_FALSE(m.lane(30).vehicle);
  ASSERT_NE(m.find(-30), nullptr);
  EXPECT_EQ(m.lane(31).participants, kParticipantBicycle);
  EXPECT_EQ(m.find(-31), nullptr);
  // A shared walkway: pedestrians and bicycles forward, pedestrians only against the bounds.
  EXPECT_EQ(m.lane(32).participants, kParticipantPedestrian | kParticipantBicycle);
  EXPECT_EQ(m.lane(-32).participants, kParticipantPedestrian);
  EXPECT_EQ(m.lane(32).subtype, core::LaneSubtype::SharedWalkway);
  // one_way=no on a cycle lane: ridden both ways.
  ASSERT_NE(m.find(-33), nullptr);
  EXPECT_EQ(m.lane(-33).participants, kParticipantBicycle);
  EXPECT_EQ(core::participantsName(kParticipantPedestrian | kParticipantBicycle), "pedestrian+bicycle");
  EXPECT_EQ(core::participantsName(kParticipantVehicle), "vehicle");
  EXPECT_EQ(core::participantsName(0), "");
  // VRU lanes are never matched for the car.
  EXPECT_EQ(m.lanesContaining({20, -4.2}), std::vector<LaneId>{});
  expectSymmetric(m);
}

TEST(VruLanes, GraphAmongVruLanesOfTheSameKind) {
  const core::LaneMap m = core::loadLaneMapFromString(vruXml().xml);
  // Ramp -> crosswalk -> ramp, and back the other way.
  EXPECT_EQ(m.relations(11).successors, std::vector<LaneId>{10});
  EXPECT_EQ(m.relations(10).successors, std::vector<LaneId>{12});
  EXPECT_EQ(m.relations(10).predecessors, std::vector<LaneId>{11});
  EXPECT_EQ(m.relations(-12).successors, std::vector<LaneId>{-10});
  EXPECT_EQ(m.relations(-10).successors, std::vector<LaneId>{-11});
  EXPECT_EQ(m.relations(20).successors, std::vector<LaneId>{21});
  // Never across kinds: the crosswalk is no successor of the cycle lane, no vehicle lane is in the VRU graph.
  for (const core::Lane& l : m.lanes()) {
    for (LaneId s : m.relations(l.id).successors) {
      EXPECT_EQ(l.vru(), m.lane(s).vru()) << l.id << " -> " << s;
      if (l.vru()) {
        EXPECT_NE(l.participants & m.lane(s).participants & core::kParticipantsVru, 0) << l.id;
      }
    }
  }
  // The cycle lane touches the street (shared bound): no conflict, no neighbour.
  EXPECT_EQ(conflict(m, 20, 1), nullptr);
  EXPECT_FALSE(m.relations(20).left.has_value());
}

TEST(VruLanes, ConflictsWithVehicleLanesRecordBothStationIntervals) {
  const core::LaneMap m = core::loadLaneMapFromString(vruXml().xml);
  // The crosswalk (y -5 -> 5) over the eastbound lane (y in [-3.5, 0]) at x in [18, 22].
  const core::Conflict* c = conflict(m, 10, 1);
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(c->type, core::ConflictType::Crossing);
  EXPECT_NEAR(c->area, 4.0 * 3.5, 1e-6);
  EXPECT_NEAR(c->s_begin, 1.5, 1e-6);  // on the crosswalk
  EXPECT_NEAR(c->s_end, 5.0, 1e-6);
  EXPECT_NEAR(c->other_s_begin, 18.0, 1e-6);  // on the street
  EXPECT_NEAR(c->other_s_end, 22.0, 1e-6);
  // Walked south, the same space is 5 .. 8.5 m along the crosswalk.
  const core::Conflict* back = conflict(m, -10, 1);
  ASSERT_NE(back, nullptr);
  EXPECT_NEAR(back->s_begin, 5.0, 1e-6);
  EXPECT_NEAR(back->s_end, 8.5, 1e-6);
  // ... and the westbound lane (x 40 -> 0: stations 18 .. 22 as well).
  const core::Conflict* w = conflict(m, 10, 2);
  ASSERT_NE(w, nullptr);
  EXPECT_NEAR(w->s_begin, 5.0, 1e-6);
  EXPECT_NEAR(w->s_end, 8.5, 1e-6);
  EXPECT_NEAR(w->other_s_begin, 18.0, 1e-6);
  // Stored on the VRU lane only; found from the vehicle lane.
  EXPECT_EQ(conflict(m, 1, 10), nullptr);
  std::set<LaneId> from_street;
  for (const auto& r : m.vruConflicts(1)) {
    from_street.insert(r.vru_lane);
    EXPECT_EQ(m.relations(r.vru_lane).conflicts.at(r.conflict).other, 1);
  }
  EXPECT_EQ(from_street, (std::set<LaneId>{10, -10, 13, -13}));
  // The right turn crosses the cycle lane's continuation (the right hook); the cycle lane beside the street is not
  // crossed by it (they only touch at the end edge).
  const core::Conflict* hook = conflict(m, 21, 3);
  ASSERT_NE(hook, nullptr);
  EXPECT_EQ(hook->type, core::ConflictType::Crossing);
  EXPECT_NEAR(hook->s_begin, 0.0, 0.3);
  EXPECT_GT(hook->area, 2.0);
  EXPECT_EQ(conflict(m, 20, 3), nullptr);
  EXPECT_TRUE(m.vruConflicts(2).size() == 4u) << "crosswalks 10 and 13, both directions";
  EXPECT_TRUE(m.vruConflicts(12345).empty());
}

// Adding VRU lanelets changes nothing of the vehicle graph.
TEST(VruLanes, VehicleGraphIsUnchanged) {
  const VruFixture f = vruXml();
  const core::LaneMap with = core::loadLaneMapFromString(f.xml),
                      without = core::loadLaneMapFromString(f.xml_without_vru);
  std::size_t vehicle = 0;
  for (const core::Lane& l : without.lanes()) {
    ASSERT_NE(with.find(l.id), nullptr) << l.id;
    ++vehicle;
    const auto &a = with.relations(l.id), &b = without.relations(l.id);
    EXPECT_EQ(a.successors, b.successors) << l.id;
    EXPECT_EQ(a.predecessors, b.predecessors) << l.id;
    EXPECT_EQ(a.left.has_value(), b.left.has_value()) << l.id;
    EXPECT_EQ(a.right.has_value(), b.right.has_value()) << l.id;
    EXPECT_EQ(a.reverse, b.reverse) << l.id;
    ASSERT_EQ(a.conflicts.size(), b.conflicts.size()) << l.id;
    for (std::size_t k = 0; k < a.conflicts.size(); ++k) {
      EXPECT_EQ(a.conflicts[k].other, b.conflicts[k].other) << l.id;
      EXPECT_EQ(a.conflicts[k].type, b.conflicts[k].type) << l.id;
      EXPECT_DOUBLE_EQ(a.conflicts[k].area, b.conflicts[k].area) << l.id;
    }
  }
  EXPECT_EQ(vehicle, 3u);
  std::size_t with_vehicle = 0;
  for (const core::Lane& l : with.lanes()) with_vehicle += l.vehicle ? 1 : 0;
  EXPECT_EQ(with_vehicle, vehicle);
}

TEST(VruLanes, BadInput) {
  // A crosswalk with one bound is skipped with an error naming it, the rest loads.
  OsmBuilder b;
  b.lanelet(1, b.line({{0, 0}, {40, 0}}), b.line({{0, -3.5}, {40, -3.5}}));
  b.raw(
      "  <relation id=\"77\"><member type=\"way\" ref=\"10000\" role=\"left\"/><tag k=\"type\" v=\"lanelet\"/>"
      "<tag k=\"subtype\" v=\"crosswalk\"/></relation>");
  const core::LaneMap m = core::loadLaneMapFromString(b.xml());
  EXPECT_NE(m.find(1), nullptr);
  EXPECT_EQ(m.find(77), nullptr);
  EXPECT_EQ(m.find(-77), nullptr);
  ASSERT_EQ(m.report().lanelets_skipped, std::vector<int64_t>{77});
  // Duplicate lane ids (a VRU lane and its reverse made twice in code) are refused.
  core::Lane x = core::makeLane(
      5,
      [] {
        core::LaneBound l;
        l.line = core::Polyline({{0, 2}, {10, 2}});
        return l;
      }(),
      [] {
        core::LaneBound r;
        r.line = core::Polyline({{0, 0}, {10, 0}});
        return r;
      }());
  x.vehicle = false;
  x.participants = core::kParticipantPedestrian;
  EXPECT_THROW(core::LaneMap({x, x}, core::LoadReport{}), core::InvalidArgument);
  // Restored with relations of the wrong size.
  EXPECT_THROW(core::LaneMap({x}, std::vector<core::LaneRelations>(2), core::LoadReport{}), core::InvalidArgument);
  // A VRU conflict naming an unknown vehicle lane (a message from elsewhere) is not indexed, not a crash.
  core::LaneRelations r;
  r.conflicts.push_back(core::Conflict{999, core::ConflictType::Crossing, 1.0, 0, 1, 0, 1});
  const core::LaneMap restored({x}, {r}, core::LoadReport{});
  EXPECT_TRUE(restored.vruConflicts(999).empty());
}

TEST(VruLanes, UrbanCrossingCaseStudy) {
  namespace u = core::case_study::urban_crossing;
  const core::LaneMap m = core::loadMapSource("builtin:urban_crossing");
  EXPECT_TRUE(m.report().lanelets_skipped.empty());
  EXPECT_EQ(m.lane(u::kCrosswalk).participants, core::kParticipantPedestrian);
  EXPECT_NE(m.find(-u::kCrosswalk), nullptr);
  EXPECT_EQ(m.lane(u::kCycleJunction).participants, core::kParticipantBicycle);
  EXPECT_EQ(m.relations(u::kWalkwaySouth).successors, std::vector<LaneId>{u::kCrosswalk});
  EXPECT_EQ(m.relations(u::kCrosswalk).successors, std::vector<LaneId>{u::kWalkwayNorth});
  EXPECT_EQ(m.relations(u::kCycleBeforeJunction).successors, std::vector<LaneId>{u::kCycleJunction});
  ASSERT_NE(conflict(m, u::kCrosswalk, u::kEastboundWest), nullptr);
  ASSERT_NE(conflict(m, u::kCrosswalk, u::kWestboundWest), nullptr);
  const core::Conflict* hook = conflict(m, u::kCycleJunction, u::kRightTurn);
  ASSERT_NE(hook, nullptr);
  EXPECT_EQ(hook->type, core::ConflictType::Crossing);
  EXPECT_NE(conflict(m, u::kCycleJunction, u::kSideStreetRightTurn), nullptr);
  EXPECT_EQ(m.find(u::kLayBy), nullptr) << "the lay-by is an area";
  expectSymmetric(m);
}

// A cycle lane that ends where the road lane beside it continues (cyclists join the road): it merges with that
// road lane, which shares the successor; typed MERGING through the bounds' ends although the graphs are apart.
TEST(VruLanes, CycleLaneJoiningTheRoadMerges) {
  OsmBuilder b;
  const int64_t c30 = b.node(30, 0), s30 = b.node(30, -3.5);
  b.lanelet(50, b.way({b.node(0, 0), c30}), b.way({b.node(0, -3.5), s30}));
  b.lanelet(51, b.way({c30, b.node(60, 0)}), b.way({s30, b.node(60, -3.5)}));
  // The cycle lane tapers from y in [-5, -3.5] at x = 0 onto the road's full width at x = 30.
  b.lanelet(52, b.way({b.node(0, -3.5), c30}, "line_thin", "dashed"), b.way({b.node(0, -5), s30}, "curbstone", "low"),
            "", "bicycle_lane");
  const core::LaneMap m = core::loadLaneMapFromString(b.xml());
  EXPECT_TRUE(m.lane(52).vru());
  EXPECT_TRUE(m.relations(52).successors.empty()) << "no road lane in the cycle lane's graph";
  EXPECT_EQ(m.relations(50).successors, std::vector<LaneId>{51});
  EXPECT_EQ(m.relations(51).predecessors, std::vector<LaneId>{50}) << "the vehicle graph is the vehicles' alone";
  const core::Conflict* c = conflict(m, 52, 50);
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(c->type, core::ConflictType::Merging);
  EXPECT_NEAR(c->area, 0.5 * 30 * 3.5, 1e-6);
  EXPECT_EQ(conflict(m, 52, 51), nullptr) << "consecutive: they only touch";
  expectSymmetric(m);
}
